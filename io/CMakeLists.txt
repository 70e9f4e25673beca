# The edge: files, JSON, CSV, unit strings, atomic outputs. Depends on the math libraries.
sinscal_add_library(sinscal_io PUBLIC_DEPS sinscal_mechanization sinscal_simulator sinscal_filter
  sinscal_observability sinscal_design sinscal_noise nlohmann_json::nlohmann_json)
# fast_float (header-only) converts the CSV numbers (include/sinscal/io/detail/csv_number.hpp).
target_link_libraries(sinscal_io PRIVATE $<BUILD_INTERFACE:FastFloat::fast_float>)
