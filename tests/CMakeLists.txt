# One test target per source folder; tests mirror the sources. Registered with CTest test by test.
include(Catch)

add_library(sinscal_catch_main OBJECT catch_main.cpp)
target_link_libraries(sinscal_catch_main PUBLIC Catch2::Catch2)

# The public real recordings (never in the repository; a test reading them skips, and CTest reports it
# as skipped, when the folder is absent, as in a user's clone).
set(SINSCAL_REAL_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/real" CACHE PATH
    "Folder of the real recordings (../shared/data/real beside the source tree)")
# Debian's python3 (numpy, scipy: scripts/quickstart.sh), not an earlier one on PATH that may lack them.
if(SINSCAL_PYTHON_EXECUTABLE)
  set(SINSCAL_TEST_PYTHON ${SINSCAL_PYTHON_EXECUTABLE})
elseif(EXISTS /usr/bin/python3)
  set(SINSCAL_TEST_PYTHON /usr/bin/python3)
else()
  set(SINSCAL_TEST_PYTHON python3)
endif()

# sinscal_add_test_folder(NAME LIBS ...): one test executable from every test_*.cpp of the folder.
function(sinscal_add_test_folder name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  add_executable(tests_${name} ${sources} $<TARGET_OBJECTS:sinscal_catch_main>)
  target_link_libraries(tests_${name} PRIVATE Catch2::Catch2 sinscal_options ${ARG_LIBS})
  target_include_directories(tests_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(tests_${name} PRIVATE
    SINSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SINSCAL_REAL_DATA_DIR="${SINSCAL_REAL_DATA_DIR}"
    SINSCAL_TEST_PYTHON="${SINSCAL_TEST_PYTHON}"
    SINSCAL_EXE="$<TARGET_FILE:sinscal>")
  add_dependencies(tests_${name} sinscal)
  # --warn NoTests: a test whose name CTest cannot pass back to Catch (a ";" splits it) fails
  # instead of passing with "No tests ran". A test that WARNs "... is absent: skipped" (Catch2 v2 has
  # no SKIP) is reported by CTest as skipped, not passed.
  catch_discover_tests(tests_${name} TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests
    PROPERTIES TIMEOUT 600 SKIP_REGULAR_EXPRESSION "is absent: skipped")
endfunction()

add_subdirectory(mechanization)
add_subdirectory(simulator)
add_subdirectory(filter)
add_subdirectory(observability)
add_subdirectory(noise)
add_subdirectory(design)
add_subdirectory(campaign)
add_subdirectory(io)
add_subdirectory(interop)
add_subdirectory(runs)
add_subdirectory(cli)
add_subdirectory(report)
add_subdirectory(notebooks)
add_subdirectory(install)
add_subdirectory(python)
add_subdirectory(lint)
