# Installation layout (cmake --install build --prefix P):
#   P/bin/sinscal
#   P/share/sinscal/{sequences,imus,configs,params,tables}/   the shipped data (short names, cli/shipped_files.hpp)
#   P/share/doc/sinscal/                                README.md and docs/
#   P/include/sinscal/, P/lib/libsinscal_*.a            the libraries (cmake/SinscalLibrary.cmake)
#   P/lib/cmake/sinscal/                                the CMake package: find_package(sinscal)
include(CMakePackageConfigHelpers)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/sequences ${PROJECT_SOURCE_DIR}/data/imus
  ${PROJECT_SOURCE_DIR}/data/configs ${PROJECT_SOURCE_DIR}/data/params ${PROJECT_SOURCE_DIR}/data/tables
  DESTINATION ${CMAKE_INSTALL_DATADIR}/sinscal)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")

set(sinscal_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/sinscal)
install(EXPORT sinscalTargets NAMESPACE sinscal:: DESTINATION ${sinscal_cmake_dir} COMPONENT development)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/sinscalConfig.cmake.in
  ${PROJECT_BINARY_DIR}/sinscalConfig.cmake INSTALL_DESTINATION ${sinscal_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/sinscalConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/sinscalConfig.cmake ${PROJECT_BINARY_DIR}/sinscalConfigVersion.cmake
  DESTINATION ${sinscal_cmake_dir} COMPONENT development)

# The man page (docs/man/sinscal.1.in, roff), with the project version.
configure_file(${PROJECT_SOURCE_DIR}/docs/man/sinscal.1.in ${PROJECT_BINARY_DIR}/sinscal.1 @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/sinscal.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
