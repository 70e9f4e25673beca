# The install tree (cmake/SinscalInstall.cmake) exercised from a temporary prefix: "install: prefix"
# installs the build (the fixture), then the executable runs with the shipped data by short names
# (by absolute path, and by its bare name from PATH in the README's worked example)
# and a C++ consumer builds against the CMake package (a cmake configure and build: [slow]).
set(sinscal_test_prefix ${CMAKE_CURRENT_BINARY_DIR}/installed)
foreach(mode prefix cli readme consumer)
  add_test(NAME "install: ${mode}"
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${sinscal_test_prefix}
      -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/${mode} -DMODE=${mode} "-DGENERATOR=${CMAKE_GENERATOR}"
      -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_installed.cmake)
endforeach()
set_tests_properties("install: prefix" PROPERTIES TIMEOUT 120 LABELS install FIXTURES_SETUP sinscal_prefix)
set_tests_properties("install: cli" PROPERTIES TIMEOUT 300 LABELS install FIXTURES_REQUIRED sinscal_prefix)
# The README's worked example run verbatim with the installed sinscal on PATH.
set_tests_properties("install: readme" PROPERTIES TIMEOUT 600 LABELS install FIXTURES_REQUIRED sinscal_prefix)
set_tests_properties("install: consumer" PROPERTIES TIMEOUT 300 LABELS "install;slow" FIXTURES_REQUIRED sinscal_prefix)

# The Debian package (cmake/SinscalPackage.cmake), checked with dpkg-deb (cpack's own install: [slow]),
# and the README's worked example run with its files.
find_program(SINSCAL_DPKG_DEB dpkg-deb)
if(SINSCAL_PYTHON_MODULE)
  set(SINSCAL_PACKAGE_EXPECTED_DEPENDS "python3-numpy")
  set(SINSCAL_PACKAGE_EXPECTED_FILES "./usr/${SINSCAL_PYTHON_INSTALL_DIR}/sinscal/__init__.py")
endif()
if(SINSCAL_DPKG_DEB)
  add_test(NAME "install: debian package"
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/deb
      -DDPKG_DEB=${SINSCAL_DPKG_DEB} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} "-DEXPECTED_DEPENDS=${SINSCAL_PACKAGE_EXPECTED_DEPENDS}"
      "-DEXPECTED_FILES=${SINSCAL_PACKAGE_EXPECTED_FILES}" -P ${CMAKE_CURRENT_SOURCE_DIR}/check_package.cmake)
  set_tests_properties("install: debian package" PROPERTIES TIMEOUT 300 LABELS "install;slow")
else()
  message(STATUS "dpkg-deb not found: the Debian package test is skipped")
endif()
