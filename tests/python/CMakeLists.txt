# The Python module (python/) tested with python3 -m pytest against the build tree and against the
# installed prefix of tests/install (the fixture sinscal_prefix), each compared with the executable
# from the same place.
if(NOT SINSCAL_PYTHON_MODULE)
  return()
endif()
set(pytest_file ${CMAKE_CURRENT_SOURCE_DIR}/test_sinscal.py)
set(pytest_args -m pytest -q -s -p no:cacheprovider ${pytest_file})
add_test(NAME "python: build tree" COMMAND ${SINSCAL_PYTHON_EXECUTABLE} ${pytest_args})
set_tests_properties("python: build tree" PROPERTIES TIMEOUT 300 LABELS python
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SINSCAL_EXE=$<TARGET_FILE:sinscal>")
set(prefix ${PROJECT_BINARY_DIR}/tests/install/installed)
add_test(NAME "python: installed prefix" COMMAND ${SINSCAL_PYTHON_EXECUTABLE} ${pytest_args}
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties("python: installed prefix" PROPERTIES TIMEOUT 300 LABELS "python;install"
  FIXTURES_REQUIRED sinscal_prefix
  ENVIRONMENT "PYTHONPATH=${prefix}/${SINSCAL_PYTHON_INSTALL_DIR};SINSCAL_EXE=${prefix}/bin/sinscal;SINSCAL_EXPECT_MODULE_UNDER=${prefix}")
