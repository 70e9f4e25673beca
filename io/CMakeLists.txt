# The edge: files, JSON, CSV, unit strings, atomic outputs. Depends on the math libraries.
sinscal_add_library(sinscal_io PUBLIC_DEPS sinscal_mechanization sinscal_simulator sinscal_filter
  sinscal_observability nlohmann_json::nlohmann_json)
# fast_float (header-only) is behind the CSV number parser (include/sinscal/io/detail/fast_decimal.hpp).
target_link_libraries(sinscal_io PRIVATE FastFloat::fast_float)
# Worker threads parse large CSV files ahead of the reader (io/src/csv_blocks.cpp).
find_package(Threads REQUIRED)
target_link_libraries(sinscal_io PRIVATE Threads::Threads)
target_link_libraries(sinscal_io PUBLIC sinscal_design)
