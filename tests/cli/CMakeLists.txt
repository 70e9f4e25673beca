sinscal_add_test_folder(cli LIBS sinscal_io sinscal_interop sinscal_observability sinscal_design)

# Monte Carlo consistency of a run without a reference at large installation errors (issue 27): 4 seeds
# of a tactical hand session (data/sequences/hand_session.json, 12 positions) calibrated with
# data/configs/tactical_grade.json, NEES per dof in the accelerometer frame
# (scripts/monte_carlo_nees_no_reference.py), every run converged. Bound 1.30: the upper edge of the
# 95 % band of a consistent filter for 4 x 21 dof ([0.70, 1.30]); measured 1.12 (20 full sessions
# 1.09, all converged). The constrained reset with the additive null direction measured 1.33 here
# (20 sessions 1.43, 7 of 20 converged), the additive hold of the common misalignment 12.7. ~10 s.
set(kTacticalHandSessionMaxNeesPerDof 1.30)  # the 95 % band's upper edge for 4 x 21 dof (above)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(hand_mc ${CMAKE_CURRENT_BINARY_DIR}/hand_session_tactical_mc)
  file(WRITE ${hand_mc}.json "{\"site\": {\"latitude_deg\": 45.41, \"longitude_deg\": 11.88, \"height_m\": 12.0}, \"rate_hz\": 100, \"hand_session\": {\"first_rest_s\": 50, \"positions\": 12, \"seed\": 1}}\n")
  add_test(NAME "cli: Monte Carlo NEES, tactical hand session without a reference"
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/monte_carlo_nees_no_reference.py $<TARGET_FILE:sinscal> 4
      --sequence ${hand_mc}.json --imu ${PROJECT_SOURCE_DIR}/data/imus/tactical_grade.json
      --config ${PROJECT_SOURCE_DIR}/data/configs/tactical_grade.json --terms none --work ${hand_mc}
      --max-nees-per-dof ${kTacticalHandSessionMaxNeesPerDof} --require-converged)
  set_tests_properties("cli: Monte Carlo NEES, tactical hand session without a reference" PROPERTIES TIMEOUT 300)
endif()
