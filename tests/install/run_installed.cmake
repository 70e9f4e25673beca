# cmake -DBUILD_DIR=... -DPREFIX=... -DWORK_DIR=... -DMODE=prefix|cli|readme|consumer [-DSOURCE_DIR=...] -P run_installed.cmake
#   prefix:   cmake --install BUILD_DIR --prefix PREFIX (the fixture of the other modes);
# the other modes exercise PREFIX from WORK_DIR/run, a folder outside both trees, with nothing copied
# from the source tree:
#   cli:      PREFIX/bin/sinscal simulate short (a shipped sequence by its short name) and calibrate it
#             with a shipped config by its short name; the data must come from PREFIX/share/sinscal;
#   readme:   the README's worked example (its first sh block after "## A worked example"), verbatim,
#             by bash with PREFIX/bin first on PATH, so `sinscal` is called by its bare name as a user
#             does (the shipped files are then found from /proc/self/exe, cli/shipped_files.cpp);
#   consumer: configure and build tests/install/consumer against PREFIX alone (find_package(sinscal)).
cmake_minimum_required(VERSION 3.20)

foreach(var BUILD_DIR PREFIX WORK_DIR MODE)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_installed.cmake: -D${var}= is required")
  endif()
endforeach()

function(run_checked)
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY ${WORK_DIR}/run RESULT_VARIABLE status
    OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    string(REPLACE ";" " " command "${ARGN}")
    message(FATAL_ERROR "${command}\nexit ${status}\nstdout:\n${out}\nstderr:\n${err}")
  endif()
  set(last_stdout "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${PREFIX})
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR}/run)

if(MODE STREQUAL "prefix")
  file(REMOVE_RECURSE ${prefix})
  run_checked(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
elseif(MODE STREQUAL "cli")
  set(sinscal ${prefix}/bin/sinscal)
  run_checked(${sinscal} --version)
  file(STRINGS ${BUILD_DIR}/CMakeCache.txt version_line REGEX "^CMAKE_PROJECT_VERSION:")
  string(REGEX REPLACE ".*=" "" version "${version_line}")
  if(NOT last_stdout STREQUAL "sinscal ${version}\n")
    message(FATAL_ERROR "sinscal --version printed '${last_stdout}', expected 'sinscal ${version}'")
  endif()
  run_checked(${sinscal} simulate short --imu navigation_grade --out sim --seed 1 --quiet)
  file(READ ${WORK_DIR}/run/sim/truth.json truth)
  string(JSON sequence GET "${truth}" simulation sequence)
  file(REAL_PATH ${prefix}/share/sinscal/sequences/short.json expected_sequence)
  file(REAL_PATH ${sequence} found_sequence)
  if(NOT found_sequence STREQUAL expected_sequence)
    message(FATAL_ERROR "the short name 'short' was read from ${sequence}, expected ${expected_sequence}")
  endif()
  run_checked(${sinscal} calibrate sim/run.json --config navigation_grade --out result.json --quiet)
  file(READ ${WORK_DIR}/run/result.json result)
  string(JSON sigma_type TYPE "${result}" sigma gyro bias)
  string(JSON states LENGTH "${result}" covariance states)
  # The full model's layout: 6 navigation states + 2 triads x (3 bias + 3 scale factor + 6 installation).
  if(NOT sigma_type STREQUAL "ARRAY" OR NOT states EQUAL 30)
    message(FATAL_ERROR "result.json: expected sigma.gyro.bias and 30 covariance states, got ${states}")
  endif()
  # A name that is neither a file nor a shipped file is reported by the name given, exit 1.
  execute_process(COMMAND ${sinscal} simulate no_such_sequence --imu navigation_grade --out sim2
    WORKING_DIRECTORY ${WORK_DIR}/run RESULT_VARIABLE status ERROR_VARIABLE err)
  if(NOT status EQUAL 1 OR NOT err MATCHES "no_such_sequence")
    message(FATAL_ERROR "unknown short name: exit ${status}, stderr '${err}' (expected 1 naming it)")
  endif()
elseif(MODE STREQUAL "readme")
  if(NOT DEFINED SOURCE_DIR)
    message(FATAL_ERROR "run_installed.cmake: -DSOURCE_DIR= is required for MODE readme")
  endif()
  file(READ ${SOURCE_DIR}/README.md readme)
  string(FIND "${readme}" "## A worked example" section)
  if(section EQUAL -1)
    message(FATAL_ERROR "README.md: no section '## A worked example'")
  endif()
  string(SUBSTRING "${readme}" ${section} -1 readme)
  set(fence "```")
  string(FIND "${readme}" "${fence}sh\n" begin)
  if(begin EQUAL -1)
    message(FATAL_ERROR "README.md: no sh block in the worked example")
  endif()
  math(EXPR begin "${begin} + 6")
  string(SUBSTRING "${readme}" ${begin} -1 readme)
  string(FIND "${readme}" "${fence}" end)
  string(SUBSTRING "${readme}" 0 ${end} example)
  file(WRITE ${WORK_DIR}/run/worked_example.sh "set -eu\n${example}")
  find_program(bash bash REQUIRED)
  run_checked(${CMAKE_COMMAND} -E env "PATH=${prefix}/bin:$ENV{PATH}" ${bash} ${WORK_DIR}/run/worked_example.sh)
  # What the steps write (the README's comments name them).
  foreach(output run/run.json result.json history.csv noise.json kalibr/imu.yaml kalibr/results-imu.yaml
          compensated)
    if(NOT EXISTS ${WORK_DIR}/run/${output})
      message(FATAL_ERROR "the README's worked example did not write ${output}")
    endif()
  endforeach()
  if(NOT last_stdout MATCHES "sinscal observability")
    message(FATAL_ERROR "the worked example's observability step printed no report:\n${last_stdout}")
  endif()
elseif(MODE STREQUAL "consumer")
  get_filename_component(consumer_source ${CMAKE_CURRENT_LIST_DIR}/consumer ABSOLUTE)
  run_checked(${CMAKE_COMMAND} -S ${consumer_source} -B ${WORK_DIR}/consumer_build -G ${GENERATOR}
    -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
  run_checked(${CMAKE_COMMAND} --build ${WORK_DIR}/consumer_build)
  run_checked(${WORK_DIR}/consumer_build/consumer ${prefix}/share/sinscal/sequences/short.json)
  # short.json: 264 s at 100 Hz.
  if(NOT last_stdout STREQUAL "samples 26400 duration_s 264\n")
    message(FATAL_ERROR "consumer printed '${last_stdout}', expected 'samples 26400 duration_s 264'")
  endif()
else()
  message(FATAL_ERROR "run_installed.cmake: unknown MODE ${MODE}")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
