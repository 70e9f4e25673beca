// The optional model terms (imu_extra_errors.hpp, docs/formats.md "Optional model terms"):
// compensate_sample inverts the model equations to first order, checked against the equations
// themselves for a constant input over a sample; and the terms map between IMU axes and b with
// the physics (even and odd terms, the cross-coupling's two axes).
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "sinscal/mechanization/imu_axes.hpp"
#include "sinscal/mechanization/imu_extra_errors.hpp"

using namespace sinscal;

namespace {
constexpr double kG = 9.80665;
constexpr double kDeg = 3.14159265358979323846 / 180.0;
// compensate_sample is first order in each term: what is left is second order, (a + c |u|)^2 |u|
// on the gyro (< 1e-7 rad/s for 100 ppm at 1 rad/s, bounded here by 1e-8 relative of |u| plus
// its square terms) and K^2 |u|^5-like terms on the accelerometer; these bounds are 10 times the
// products of the terms' sizes below.
constexpr double kGyroSecondOrder = 1e-7;    // relative to |omega|
constexpr double kAccelSecondOrder = 1e-7;   // relative to |f|
// Products and sums of O(1) numbers with signed-permutation entries: a few ulp.
constexpr double kRoundOff = 1e-15;

ImuExtraErrors nonlinear_terms(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  ImuExtraErrors e;
  for (int i = 0; i < 3; ++i) {
    e.gyro_scale_factor_asymmetry(i) = 50e-6 * n(rng);
    e.gyro_rate_scale_factor(i) = 0.5e-6 / kDeg * n(rng);
    e.accel_cubic_scale_factor(i) = 30e-6 / (kG * kG) * n(rng);
    for (int j = 0; j < 3; ++j) e.accel_cross_coupling(i, j) = i == j ? 0.0 : 30e-6 / kG * n(rng);
  }
  return e;
}
}  // namespace

TEST_CASE("optional model terms: compensate_sample inverts the model equations", "[imu_extra][nonlinear]") {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> n(0.0, 1.0);
  const double dt = 0.01;
  for (int trial = 0; trial < 20; ++trial) {
    TriadErrors gyro;
    TriadErrors accel;
    gyro.bias = Vector3(n(rng), n(rng), n(rng)) * 0.01 * kDeg / 3600.0;
    gyro.scale_factor_error = Vector3(n(rng), n(rng), n(rng)) * 30e-6;
    gyro.installation << 0, 1e-4 * n(rng), 1e-4 * n(rng), 1e-4 * n(rng), 0, 1e-4 * n(rng), 1e-4 * n(rng), 1e-4 * n(rng), 0;
    accel.bias = Vector3(n(rng), n(rng), n(rng)) * 50e-6 * kG;
    accel.scale_factor_error = Vector3(n(rng), n(rng), n(rng)) * 30e-6;
    accel.installation << 0, 1e-4 * n(rng), 1e-4 * n(rng), 1e-4 * n(rng), 0, 1e-4 * n(rng), 1e-4 * n(rng), 1e-4 * n(rng), 0;
    const ImuExtraErrors extra = nonlinear_terms(rng);
    // A constant input over the sample (both signs of every axis among the trials): rates up to
    // ~1 rad/s, specific force ~g in any direction.
    const Vector3 omega = Vector3(n(rng), n(rng), n(rng)) * 0.5;
    const Vector3 f = Vector3(n(rng), n(rng), n(rng)).normalized() * kG;
    // The model equations (docs/formats.md "Optional model terms") in increments: u constant over dt.
    const Vector3 u_g = (Matrix3::Identity() + gyro.installation).inverse() * omega;
    const Vector3 u_a = (Matrix3::Identity() + accel.installation).inverse() * f;
    Vector3 w;
    Vector3 a;
    for (int i = 0; i < 3; ++i) {
      const double m = std::abs(u_g(i));
      w(i) = (1.0 + gyro.scale_factor_error(i)) * u_g(i) + extra.gyro_scale_factor_asymmetry(i) * m +
             extra.gyro_rate_scale_factor(i) * u_g(i) * m + gyro.bias(i);
      a(i) = (1.0 + accel.scale_factor_error(i)) * u_a(i) + extra.accel_cubic_scale_factor(i) * std::pow(u_a(i), 3) +
             accel.bias(i);
      for (int j = 0; j < 3; ++j) {
        if (j != i) a(i) += extra.accel_cross_coupling(i, j) * u_a(i) * u_a(j);
      }
    }
    SampleWindow window;
    window.dt = dt;
    window.span = 2.0 * dt;
    window.dtheta = window.dtheta_prev = window.dtheta_next = w * dt;
    window.dv = window.dv_prev = window.dv_next = a * dt;
    const CompensatedSample s = compensate_sample(gyro, accel, extra, window);
    INFO("trial " << trial << " omega " << omega.transpose() << " recovered " << (s.dtheta_b / dt).transpose());
    CHECK((s.dtheta_b / dt - omega).norm() < kGyroSecondOrder * omega.norm());
    CHECK((s.dv_b / dt - f).norm() < kAccelSecondOrder * f.norm());
    // Without the compensation of the new terms the error is first order: the check above can fail.
    const CompensatedSample plain = compensate_sample(gyro, accel, ImuExtraErrors{}, window);
    CHECK((plain.dtheta_b / dt - omega).norm() > 10.0 * kGyroSecondOrder * omega.norm());
  }
}

TEST_CASE("optional model terms: they map between IMU axes and b with the physics", "[imu_axes][nonlinear]") {
  std::mt19937_64 rng(23);
  std::normal_distribution<double> n(0.0, 1.0);
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms) {
    for (int signs = 0; signs < 8; ++signs) {
      Matrix3 T = Matrix3::Zero();  // C_b_imu, a signed permutation
      for (int i = 0; i < 3; ++i) T(p[i], i) = (signs >> i) & 1 ? -1.0 : 1.0;
      if (!is_proper_signed_permutation(T)) continue;
      const ImuExtraErrors b = nonlinear_terms(rng);
      const ImuExtraErrors imu = imu_extra_in_imu_axes(b, T);
      const Vector3 u_b(n(rng), n(rng), n(rng));
      const Vector3 u_imu = T.transpose() * u_b;
      // What each sensor adds, computed in either axes and rotated into b.
      const auto gyro_terms = [](const ImuExtraErrors& e, const Vector3& u) {
        Vector3 out;
        for (int i = 0; i < 3; ++i) {
          out(i) = e.gyro_scale_factor_asymmetry(i) * std::abs(u(i)) + e.gyro_rate_scale_factor(i) * u(i) * std::abs(u(i));
        }
        return out;
      };
      const auto accel_terms = [](const ImuExtraErrors& e, const Vector3& u) {
        Vector3 out;
        for (int i = 0; i < 3; ++i) {
          out(i) = e.accel_cubic_scale_factor(i) * u(i) * u(i) * u(i);
          for (int j = 0; j < 3; ++j) out(i) += e.accel_cross_coupling(i, j) * u(i) * u(j);
        }
        return out;
      };
      const Vector3 g_b = gyro_terms(b, u_b);
      const Vector3 a_b = accel_terms(b, u_b);
      CHECK((T * gyro_terms(imu, u_imu) - g_b).norm() <= 10 * kRoundOff * (1.0 + g_b.norm()));
      CHECK((T * accel_terms(imu, u_imu) - a_b).norm() <= 10 * kRoundOff * (1.0 + a_b.norm()));
      CHECK(imu.accel_cross_coupling.diagonal().isZero(0.0));
      const ImuExtraErrors back = imu_extra_in_body_axes(imu, T);
      CHECK(back.gyro_scale_factor_asymmetry == b.gyro_scale_factor_asymmetry);
      CHECK(back.gyro_rate_scale_factor == b.gyro_rate_scale_factor);
      CHECK(back.accel_cubic_scale_factor == b.accel_cubic_scale_factor);
      CHECK(back.accel_cross_coupling == b.accel_cross_coupling);
    }
  }
}
