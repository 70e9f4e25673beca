// PSINS's 19-position demo (demos/test_system_calibration_19pos.m with attrottt.m's smoothing) in
// code: the sequence of data/sequences/psins19.json and the IMU of data/imus/psins_demo.json
// (tests/io/test_psins19_files.cpp checks that the shipped files hold the same).
#pragma once

#include <utility>
#include <vector>

#include "calibration_scenario.hpp"

namespace sinscal::test {

inline constexpr double kPsinsRampAccel = 20.0 * kDeg;  // [rad/s^2] the trapezoid of attrottt's smoothing
inline constexpr double kPsinsRate = 10.0 * kDeg;       // [rad/s]

/// 18 turns of 90 deg about body axes at 10 deg/s from PSINS att0 = [1, -91, -91] deg, latitude 34
/// deg, 100 Hz; dwells 69.75 s, 89.5 s, then 39.5 s, and 19.75 s at the end (PSINS's 70, 90, 40
/// and 20 s less the half second the trapezoid adds to each turn). `ramp_accel` other than the
/// default keeps the dwells (a slower ramp makes the run longer).
inline TurntableSequence psins19_sequence(double ramp_accel = kPsinsRampAccel) {
  TurntableSequence seq;
  seq.site = Geodetic{34.0 * kDeg, 0.0, 0.0};
  seq.rate_hz = 100.0;
  seq.q_n_b0 = Quaternion(0.4868156733091834, -0.504419714256614, -0.504267415212307, -0.504267415212307);
  const RotationAxis X = RotationAxis::x;
  const RotationAxis Y = RotationAxis::y;
  const RotationAxis Z = RotationAxis::z;
  const std::vector<std::pair<RotationAxis, double>> turns = {
      {Y, 90},  {Y, 90},  {Y, 90},  {Y, -90}, {Y, -90}, {Y, -90}, {Z, 90},  {X, 90},  {X, 90},
      {X, 90},  {X, -90}, {X, -90}, {X, -90}, {Z, 90},  {Z, 90},  {Z, -90}, {Z, -90}, {Z, -90}};
  seq.steps.push_back(TurntableStep::dwell(69.75));
  for (std::size_t k = 0; k < turns.size(); ++k) {
    seq.steps.push_back(
        TurntableStep::rotate(turns[k].first, RotationFrame::body, turns[k].second * kDeg, kPsinsRate, ramp_accel));
    seq.steps.push_back(TurntableStep::dwell(k == 0 ? 89.5 : k + 1 == turns.size() ? 19.75 : 39.5));
  }
  return seq;
}

/// PSINS imuclbt.m's default error terms in the SPEC model (data/imus/psins_demo.json), no noise.
inline ImuSpec psins_demo_spec() {
  ImuSpec spec;
  const double ug_per_g2 = kMicroG / (9.80665 * 9.80665);
  spec.gyro.fixed.bias = -Vector3(0.1, 0.2, 0.3) * kDegPerHour;
  spec.gyro.fixed.scale_factor_error = -Vector3(10, 20, 30) * kPpm;
  spec.gyro.fixed.installation << 0, -10, -20, -30, 0, -40, -50, -60, 0;
  spec.gyro.fixed.installation *= kArcsec;
  spec.accelerometer.fixed.bias = -Vector3(10, 20, 30) * kMicroG;
  spec.accelerometer.fixed.scale_factor_error = -Vector3(10, 20, 30) * kPpm;
  spec.accelerometer.fixed.installation << 0, 0, 0, -10, 0, 0, -20, -30, 0;
  spec.accelerometer.fixed.installation *= kArcsec;
  spec.extra.accel_lever_arm.col(1) = Vector3(0.04, 0.05, 0.06);
  spec.extra.accel_lever_arm.col(2) = Vector3(0.01, 0.02, 0.03);
  spec.extra.accel_quadratic_scale_factor = -Vector3(10, 20, 30) * ug_per_g2;
  spec.extra.time_offset = 1e-3;
  return spec;
}

}  // namespace sinscal::test
