# The edge: files, JSON, CSV, unit strings, atomic outputs. Depends on the math libraries whose types
# it reads and writes (mechanization, simulator: the IMU spec; filter: the calibration config and result).
sinscal_add_library(sinscal_io PUBLIC_DEPS sinscal_mechanization sinscal_simulator sinscal_filter
  nlohmann_json::nlohmann_json)
# fast_float (header-only) converts the CSV numbers (include/sinscal/io/detail/csv_number.hpp).
target_link_libraries(sinscal_io PRIVATE $<BUILD_INTERFACE:FastFloat::fast_float>)
