sinscal_add_test_folder(interop LIBS sinscal_interop sinscal_simulator sinscal_filter)

# The OpenVINS export read by OpenVINS's own parser, OpenCV's cv::FileStorage (opencv/). Debian's
# libopencv-core-dev has the library and headers but no CMake package file, hence find_path/find_library.
find_path(SINSCAL_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
find_library(SINSCAL_OPENCV_CORE_LIBRARY opencv_core)
if(SINSCAL_OPENCV_INCLUDE_DIR AND SINSCAL_OPENCV_CORE_LIBRARY)
  target_sources(tests_interop PRIVATE opencv/test_export_openvins_reader.cpp)
  target_include_directories(tests_interop SYSTEM PRIVATE ${SINSCAL_OPENCV_INCLUDE_DIR})
  target_link_libraries(tests_interop PRIVATE ${SINSCAL_OPENCV_CORE_LIBRARY})
else()
  message(STATUS "OpenCV core not found: the OpenVINS reader test (tests/interop/opencv) is not built "
                 "(apt-get install libopencv-core-dev)")
endif()

# The Kalibr export read by Kalibr's own parser, PyYAML (scripts/quickstart.sh installs python3-yaml
# and python3-numpy; a missing module fails the test, it does not skip it), run by SINSCAL_TEST_PYTHON
# (tests/CMakeLists.txt: Debian's python3, not an earlier one on PATH that may lack them).
add_test(NAME "interop: Kalibr export read by PyYAML into Kalibr's measurement equation"
  COMMAND ${SINSCAL_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_export_kalibr_pyyaml.py $<TARGET_FILE:sinscal>)
set_tests_properties("interop: Kalibr export read by PyYAML into Kalibr's measurement equation" PROPERTIES TIMEOUT 120)

# Bags written by ROS's own rosbag (scripts/quickstart.sh installs python3-rosbag and
# python3-sensor-msgs) read by `sinscal import rosbag`.
add_test(NAME "interop: ROS bags written by rosbag read by sinscal import rosbag"
  COMMAND ${SINSCAL_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_import_rosbag_rosbag.py $<TARGET_FILE:sinscal>)
set_tests_properties("interop: ROS bags written by rosbag read by sinscal import rosbag" PROPERTIES TIMEOUT 120)
