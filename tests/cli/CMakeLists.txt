sinscal_add_test_folder(cli LIBS sinscal_io sinscal_interop sinscal_observability sinscal_design)

# Monte Carlo consistency of a run without a reference at large installation errors (issue 27): 20
# seeds of the tactical hand session (data/sequences/hand_session.json, 37 positions) calibrated with
# data/configs/tactical_grade.json, errors and covariance in the accelerometer frame
# (scripts/monte_carlo_nees_no_reference.py): NEES per dof below the upper edge of the 95 % band of a
# consistent filter for 20 x 21 dof ([0.865, 1.135]), every group's RMS error/sigma below the upper edge
# of its own 95 % band (--check-groups: the gyro biases' [0.821, 1.178] for 60 values), every run
# converged. Measured 1.063, gyro biases 1.145 (every pass from the configured prior,
# SelfAlignmentAtRest::original_prior_every_pass); with the tightened prior 1.089 and gyro biases 1.272
# (fails --check-groups); with the null direction at zero errors 1.43, 7 of 20 converged. ~12 s.
set(kTacticalHandSessionMaxNeesPerDof 1.135)  # the 95 % band's upper edge for 20 x 21 dof (above)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(hand_mc ${CMAKE_CURRENT_BINARY_DIR}/hand_session_tactical_mc)
  add_test(NAME "cli: Monte Carlo NEES, tactical hand session without a reference"
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/monte_carlo_nees_no_reference.py $<TARGET_FILE:sinscal> 20
      --sequence ${PROJECT_SOURCE_DIR}/data/sequences/hand_session.json
      --imu ${PROJECT_SOURCE_DIR}/data/imus/tactical_grade.json
      --config ${PROJECT_SOURCE_DIR}/data/configs/tactical_grade.json --terms none --work ${hand_mc}
      --max-nees-per-dof ${kTacticalHandSessionMaxNeesPerDof} --check-groups --require-converged)
  set_tests_properties("cli: Monte Carlo NEES, tactical hand session without a reference" PROPERTIES TIMEOUT 300)
endif()
