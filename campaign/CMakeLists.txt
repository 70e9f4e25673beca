# A calibration campaign: several calibrations of one IMU at several temperatures fitted as a
# temperature model with run-to-run repeatability. Pure maths, no I/O.
sinscal_add_library(sinscal_campaign PUBLIC_DEPS Eigen3::Eigen Boost::boost)
