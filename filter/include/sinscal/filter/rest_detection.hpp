// Static/moving detection from the IMU data alone (issue 9: runs without a reference attitude).
//
// For each sample k the mean rate and specific force over a window centred on k (half-width h =
// round(window / 2 / dt) samples, clipped at the ends of the data) are
//   omega_bar = sum dtheta / sum dt,   f_bar = sum dv / sum dt    [rad/s], [m/s^2]
// and the sample is at rest when both
//   | |omega_bar| - Omega_ie |  <= gyro_threshold    and   | |f_bar| - g |  <= accel_threshold.
// (A rotation at a constant rate about an axis through the IMU leaves |f| unchanged: the gyro test
// finds it; the accelerometer test finds translations and the table's accelerations.) Runs of rest
// samples lasting at least min_rest_duration are the rest intervals [t_begin, t_end] (the time stamps
// of the first and last rest samples).
//
// Accuracy: a turn that starts instantly at rate w is seen by a window once w * (part of the window
// inside the turn) / window exceeds gyro_threshold, so each detected rest interval ends (and the next
// one begins) within window/2 + 1 sample of the true dwell boundary, on the inside: detection is
// conservative (a velocity observation never falls into a turn). Noise: the window mean of a gyro
// with angle random walk N has sigma N / sqrt(window); the default threshold 0.1 deg/s is 36 sigma of
// a tactical-grade 0.1 deg/sqrt(h) gyro over 0.2 s and far above the Earth rate (0.004 deg/s) and any
// navigation- or tactical-grade bias; 0.01 g is 20 sigma of a 50 ug/sqrt(Hz) accelerometer over
// 0.2 s and above the few-mg bias/scale-factor error of a tactical-grade triad.
#pragma once

#include <vector>

#include "sinscal/filter/calibrator.hpp"

namespace sinscal {

// RestDetectionConfig and RestInterval are declared in calibrator.hpp (CalibrationConfig holds one).

/// The rest intervals of the data (one pass over `imu`, which is rewound before and after).
/// `gravity` is the local gravity magnitude [m/s^2]. Throws std::invalid_argument on a bad config
/// or fewer than two samples.
std::vector<RestInterval> detect_rest_intervals(ImuSource& imu, double gravity, const RestDetectionConfig& config);

/// True if t lies in one of the (sorted, disjoint) intervals; `hint` speeds up increasing t.
bool inside_rest(const std::vector<RestInterval>& intervals, double t, std::size_t& hint);

}  // namespace sinscal
