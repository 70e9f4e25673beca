sinscal_add_test_folder(cli LIBS sinscal_io sinscal_interop sinscal_observability sinscal_design)

# Monte Carlo consistency of a run without a reference at large installation errors (issue 27): 4 seeds
# of a tactical hand session (data/sequences/hand_session.json, 12 positions) calibrated with
# data/configs/tactical_grade.json, NEES per dof in the accelerometer frame
# (scripts/monte_carlo_nees_no_reference.py). Bound 3: the 95 % band of 4 x 21 dof is [0.70, 1.30]
# and 20 full sessions measure 1.43 (gyro biases the largest part, open); the additive hold of the
# common misalignment before measured 12.7, the first-order frame map 22 on MEMS sessions. ~10 s.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(hand_mc ${CMAKE_CURRENT_BINARY_DIR}/hand_session_tactical_mc)
  file(WRITE ${hand_mc}.json "{\"site\": {\"latitude_deg\": 45.41, \"longitude_deg\": 11.88, \"height_m\": 12.0}, \"rate_hz\": 100, \"hand_session\": {\"first_rest_s\": 50, \"positions\": 12, \"seed\": 1}}\n")
  add_test(NAME "cli: Monte Carlo NEES, tactical hand session without a reference"
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/monte_carlo_nees_no_reference.py $<TARGET_FILE:sinscal> 4
      --sequence ${hand_mc}.json --imu ${PROJECT_SOURCE_DIR}/data/imus/tactical_grade.json
      --config ${PROJECT_SOURCE_DIR}/data/configs/tactical_grade.json --terms none --work ${hand_mc}
      --max-nees-per-dof 3)
  set_tests_properties("cli: Monte Carlo NEES, tactical hand session without a reference" PROPERTIES TIMEOUT 300)
endif()
