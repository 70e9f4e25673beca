# The sinscal executable: argument parsing (CLI11), human-readable output, exit statuses.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sinscal ${cli_sources})
target_include_directories(sinscal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sinscal PRIVATE sinscal_runs sinscal_report sinscal_interop CLI11::CLI11 sinscal_options)
# Short names of shipped files (shipped_files.cpp): the binary's own location finds the installed
# share/sinscal; the binary where the build wrote it also finds the source tree's data/.
target_compile_definitions(sinscal PRIVATE SINSCAL_VERSION="${PROJECT_VERSION}"
  SINSCAL_BUILD_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}" SINSCAL_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(sinscal PRIVATE ${CMAKE_DL_LIBS})
install(TARGETS sinscal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
