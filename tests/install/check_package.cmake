# cmake -DBUILD_DIR=... -DWORK_DIR=... -DDPKG_DEB=... [-DSOURCE_DIR=...] -P check_package.cmake
# Builds the Debian package of BUILD_DIR (cpack -G DEB, as `cpack -G DEB` in the build folder does) into
# WORK_DIR and checks it with dpkg-deb: the runtime dependencies found by dpkg-shlibdeps and the files
# a user needs (the executable, the shipped data, the docs, the CMake package).
cmake_minimum_required(VERSION 3.20)
foreach(var BUILD_DIR WORK_DIR DPKG_DEB)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_package.cmake: -D${var}= is required")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
execute_process(COMMAND ${CMAKE_CPACK_COMMAND} -G DEB --config ${BUILD_DIR}/CPackConfig.cmake -B ${WORK_DIR}
  WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "cpack -G DEB failed (${status}):\n${out}\n${err}")
endif()
file(GLOB packages ${WORK_DIR}/sinscal_*.deb)
list(LENGTH packages count)
if(NOT count EQUAL 1)
  message(FATAL_ERROR "expected one sinscal_*.deb in ${WORK_DIR}, found ${count}")
endif()
execute_process(COMMAND ${DPKG_DEB} -f ${packages} Package Depends OUTPUT_VARIABLE control RESULT_VARIABLE status)
execute_process(COMMAND ${DPKG_DEB} -c ${packages} OUTPUT_VARIABLE contents)
message(STATUS "dpkg-deb -f: ${control}")
foreach(dependency "Package: sinscal" "libc6" "libstdc[+][+]6" ${EXPECTED_DEPENDS})
  if(NOT control MATCHES "${dependency}")
    message(FATAL_ERROR "the package's control fields lack '${dependency}':\n${control}")
  endif()
endforeach()
foreach(file ./usr/bin/sinscal ./usr/share/sinscal/sequences/imupos19.json ./usr/share/sinscal/imus/navigation_grade.json
    ./usr/share/doc/sinscal/README.md ./usr/lib/cmake/sinscal/sinscalConfig.cmake ${EXPECTED_FILES})
  string(REGEX REPLACE "([.+])" "[\\1]" pattern "${file}")
  if(NOT contents MATCHES " ${pattern}\n")
    message(FATAL_ERROR "the package lacks ${file}:\n${contents}")
  endif()
endforeach()
# The README's worked example from the package's files: extracted (dpkg-deb -x, as dpkg would unpack
# them under /), its usr/bin first on PATH (run_installed.cmake's readme mode).
if(DEFINED SOURCE_DIR)
  execute_process(COMMAND ${DPKG_DEB} -x ${packages} ${WORK_DIR}/root RESULT_VARIABLE status)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "dpkg-deb -x ${packages} failed (${status})")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${BUILD_DIR} -DPREFIX=${WORK_DIR}/root/usr
      -DSOURCE_DIR=${SOURCE_DIR} -DWORK_DIR=${WORK_DIR}/readme -DMODE=readme
      -P ${CMAKE_CURRENT_LIST_DIR}/run_installed.cmake RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "the README's worked example with the Debian package's files failed (${status}):\n${out}\n${err}")
  endif()
  message(STATUS "the README's worked example ran with the package's usr/bin/sinscal on PATH")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
