# The sinscal executable: argument parsing (CLI11), human-readable output, exit statuses.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sinscal ${cli_sources})
target_include_directories(sinscal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sinscal PRIVATE sinscal_io CLI11::CLI11 sinscal_options)
target_compile_definitions(sinscal PRIVATE SINSCAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")  # design defaults
