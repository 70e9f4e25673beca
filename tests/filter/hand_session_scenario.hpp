// Simulated hand sessions for the tests of the multi-position fit and the rest detection: rests at
// random attitudes joined by constant body-rate turns (exact increments), MEMS-sized errors (gyro
// scale factors 25-30 % off the nominal, as imu_tk's start of 1/6258 rad/s per count is on its xsens
// session; biases of degrees per second), optional white noise.
#pragma once

#include <random>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal::test {

inline constexpr double kHandGravity = 9.81;     // [m/s^2]
inline constexpr double kHandDt = 0.01;          // 100 Hz [s]
inline constexpr int kHandRestSamples = 300;     // 3 s rests
inline constexpr int kHandMotionSamples = 150;   // 1.5 s turns
inline constexpr int kHandPositions = 24;
inline constexpr double kHandLatitude = 0.8;     // [rad]

inline TriadErrors mems_gyro_truth() {
  TriadErrors e;
  e.bias = Vector3(0.052, -0.031, 0.044);  // ~3 deg/s
  e.scale_factor_error = Vector3(0.30, -0.25, 0.28);
  e.installation << 0, 0.012, -0.020, 0.015, 0, 0.008, -0.011, 0.018, 0;
  return e;
}

inline TriadErrors mems_accel_truth() {
  TriadErrors e;
  e.bias = Vector3(0.31, -0.22, 0.27);
  e.scale_factor_error = Vector3(0.05, -0.03, 0.04);
  // the accelerometer frame: upper entries zero (multi_position_fit.hpp)
  e.installation << 0, 0, 0, 0.010, 0, 0, -0.007, 0.013, 0;
  return e;
}

struct HandSession {
  std::vector<ImuSample> samples;
  std::vector<RestInterval> rests;  // the exact rests: first and last rest sample
};

struct HandSessionOptions {
  bool vertical_earth_rate_only = false;  // rest rates: only Earth rate's vertical component
  unsigned seed = 1;
  double gyro_arw = 0.0;   // [rad/sqrt(s)]
  double accel_vrw = 0.0;  // [m/s/sqrt(s)]
};

/// Rests at random attitudes joined by constant body-rate turns of 1-2.5 rad about random axes.
inline HandSession simulate_hand_session(const TriadErrors& gyro, const TriadErrors& accel, const HandSessionOptions& o) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double dt = kHandDt;
  const Vector3 omega_ie_n =
      o.vertical_earth_rate_only
          ? Vector3(0.0, 0.0, wgs84::kEarthRate * std::sin(kHandLatitude))
          : Vector3(0.0, wgs84::kEarthRate * std::cos(kHandLatitude), wgs84::kEarthRate * std::sin(kHandLatitude));
  const Vector3 f_n(0.0, 0.0, kHandGravity);  // ENU: specific force at rest points up
  const auto noise = [&](double density) {
    Vector3 w;
    for (int a = 0; a < 3; ++a) w(a) = normal(rng) * density * std::sqrt(dt);
    return w;
  };
  const auto sample = [](double t, const Vector3& dtheta, const Vector3& dv) {
    ImuSample x;
    x.t = t;
    x.dtheta = dtheta;
    x.dv = dv;
    return x;
  };
  HandSession s;
  double t = 0.0;
  s.samples.push_back(sample(t, Vector3::Zero(), Vector3::Zero()));
  Matrix3 C_n_b = Matrix3::Identity();
  for (int p = 0; p < kHandPositions; ++p) {
    if (p > 0) {
      Vector3 axis;
      for (int a = 0; a < 3; ++a) axis(a) = normal(rng);
      const Vector3 phi = axis.normalized() * (1.0 + 0.75 * std::abs(normal(rng)));
      const Vector3 dtheta_b = phi / kHandMotionSamples;
      for (int k = 0; k < kHandMotionSamples; ++k) {
        t += dt;
        C_n_b = C_n_b * exp_so3(dtheta_b);
        // the turn's specific force: gravity only (a hand turn about the IMU's centre)
        const Vector3 dv_b = C_n_b.transpose() * f_n * dt;
        const Vector3 gyro_noise = noise(o.gyro_arw);
        const Vector3 accel_noise = noise(o.accel_vrw);
        s.samples.push_back(sample(t, measure_increment(gyro, dtheta_b, dt) + gyro_noise,
                                   measure_increment(accel, dv_b, dt) + accel_noise));
      }
    }
    const Vector3 omega_b = C_n_b.transpose() * omega_ie_n;
    const Vector3 f_b = C_n_b.transpose() * f_n;
    RestInterval rest;
    rest.t_begin = t + dt;
    for (int k = 0; k < kHandRestSamples; ++k) {
      t += dt;
      const Vector3 gyro_noise = noise(o.gyro_arw);
      const Vector3 accel_noise = noise(o.accel_vrw);
      s.samples.push_back(sample(t, measure_increment(gyro, omega_b * dt, dt) + gyro_noise,
                                 measure_increment(accel, f_b * dt, dt) + accel_noise));
    }
    rest.t_end = t;
    s.rests.push_back(rest);
  }
  return s;
}

}  // namespace sinscal::test
