// Coning: the attitude algorithm against an analytic coning trajectory with exact increments.
//
// Classic coning about the body x axis (Savage 1998 sect. 7.1.1.1; Ignagni 1996), relative to the
// non-rotating frame n(0) (the navigation frame at t = 0):
//   q_n0_b(t) = q_mount * [cos(a/2), 0, sin(a/2) cos(W t), sin(a/2) sin(W t)]
//   omega_ib_b(t) = (-2 W sin^2(a/2), -W sin(a) sin(W t), W sin(a) cos(W t))      (2 q* q_dot)
// so the increments have the closed form dtheta = integral of omega_ib_b. The navigation frame of
// a fixed site turns with the Earth: C_n(t)_n(0) = exp(-[omega_ie_n x] t). The specific force of the
// body at rest over the Earth, f_ib_b = C_b_n(t) (-g_n), is integrated by 4-point Gauss-Legendre.
//
// With amplitudes A = B = W sin(a) of the two oscillating rates and lambda = W dt, the error drift
// along the cone axis of an update at every sample is (derivation in strapdown.hpp's references):
//   uncompensated:                         W sin^2(a) lambda^2 / 12
//   one-plus-previous (1/12) compensation: W sin^2(a) lambda^4 / 60
// i.e. second and fourth order in the step, an improvement of 5 / lambda^2.
#include <catch2/catch.hpp>
#include <array>
#include <cmath>

#include "sinscal/mechanization/strapdown.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {

using sinscal::units::kPi;
using sinscal::units::kDeg;

struct ConingTrajectory {
  double half_angle = 1.0 * kDeg;           // a [rad]
  double frequency = 2.0 * kPi * 1.0;       // W [rad/s]
  Quaternion q_mount = Quaternion(Eigen::AngleAxisd(0.4, Vector3(1.0, -2.0, 0.5).normalized()));
  Geodetic site{45.75 * kDeg, 126.63 * kDeg, 0.0};
  EarthTerms earth = earth_terms({}, site, Vector3::Zero());

  Quaternion q_n_b(double t) const {
    const double s = std::sin(0.5 * half_angle);
    const Quaternion cone(std::cos(0.5 * half_angle), 0.0, s * std::cos(frequency * t), s * std::sin(frequency * t));
    return quat_exp(-earth.omega_ie_n * t) * q_mount * cone;
  }
  /// Exact integral of omega_ib_b over (t1, t2].
  Vector3 dtheta(double t1, double t2) const {
    const double s = std::sin(0.5 * half_angle);
    const double sin_a = std::sin(half_angle);
    return Vector3(-2.0 * frequency * s * s * (t2 - t1),
                   sin_a * (std::cos(frequency * t2) - std::cos(frequency * t1)),
                   sin_a * (std::sin(frequency * t2) - std::sin(frequency * t1)));
  }
  /// Integral of f_ib_b = C_b_n(t) (-g_n) over (t1, t2], 4-point Gauss-Legendre (error ~ (W dt)^8).
  Vector3 dv(double t1, double t2) const {
    static constexpr std::array<double, 4> kNodes = {-0.8611363115940526, -0.3399810435848563,
                                                     0.3399810435848563, 0.8611363115940526};
    static constexpr std::array<double, 4> kWeights = {0.3478548451374538, 0.6521451548625461,
                                                       0.6521451548625461, 0.3478548451374538};
    const double mid = 0.5 * (t1 + t2);
    const double half = 0.5 * (t2 - t1);
    Vector3 sum = Vector3::Zero();
    for (std::size_t i = 0; i < kNodes.size(); ++i) {
      sum += kWeights[i] * (q_n_b(mid + half * kNodes[i]).conjugate() * (-earth.g_n));
    }
    return sum * half;
  }
};

/// Attitude error vector log(C_est C_true^T) at time t.
Vector3 attitude_error(const Strapdown& ins, const ConingTrajectory& cone, double t) {
  return quat_log(ins.state().q_n_b * cone.q_n_b(t).conjugate());
}

/// Attitude error growth between `start` and `start + duration` (whole numbers of cone periods, so
/// that the wobble of the cone is at the same phase): the accumulated coning drift. The very first
/// step has no previous sample and so no coning correction, a one-off error of sin^2(a) lambda^3 / 12
/// that the difference removes.
double coning_drift(const ConingTrajectory& cone, double rate_hz, double start, double duration,
                    bool compensate) {
  StrapdownConfig config;
  config.position_mode = PositionMode::fixed;
  config.coning_sculling = compensate;
  NavState initial;
  initial.q_n_b = cone.q_n_b(0.0);
  initial.position = cone.site;
  Strapdown ins(config, initial);
  const double dt = 1.0 / rate_hz;
  const int start_steps = static_cast<int>(std::lround(start * rate_hz));
  const int steps = start_steps + static_cast<int>(std::lround(duration * rate_hz));
  Vector3 error_at_start = Vector3::Zero();
  for (int k = 1; k <= steps; ++k) {
    const double t1 = (k - 1) * dt;
    const double t2 = k * dt;
    ins.step(cone.dtheta(t1, t2), cone.dv(t1, t2), dt);
    if (k == start_steps) {
      error_at_start = attitude_error(ins, cone, t2);
    }
  }
  return (attitude_error(ins, cone, steps * dt) - error_at_start).norm();
}

}  // namespace

TEST_CASE("the increments of the coning trajectory are the integral of its body rate", "[strapdown][coning]") {
  // Independent check of the closed form: omega_ib_b = 2 vec(q_i_b* q_i_b_dot), by central
  // differences of the attitude (n(0) treated as inertial, Earth rotation removed).
  constexpr double kDifferenceTolerance = 1e-9;   // central difference with h = 1e-5: O(W^3 h^2)
  const ConingTrajectory cone;
  const double t = 0.37;
  const double h = 1e-5;
  const Quaternion q_minus = quat_exp(cone.earth.omega_ie_n * (t - h)) * cone.q_n_b(t - h);
  const Quaternion q_plus = quat_exp(cone.earth.omega_ie_n * (t + h)) * cone.q_n_b(t + h);
  const Vector3 omega_numeric = quat_log(q_minus.conjugate() * q_plus) / (2.0 * h);
  const Vector3 omega_closed = cone.dtheta(t - h, t + h) / (2.0 * h);
  CHECK((omega_numeric - omega_closed).norm() < kDifferenceTolerance * cone.frequency);
}

TEST_CASE("coning compensation beats the uncompensated attitude by the expected order", "[strapdown][coning]") {
  // Orders: halving the step divides the uncompensated error by 4 (second order) and
  // the compensated one by 16 (fourth order). The closed-form coefficients are the leading terms
  // in lambda (next terms O(lambda^2) ~ 0.4 % at 100 Hz) for a small cone angle (a = 1 deg).
  constexpr double kRatioTolerance = 0.01;        // relative, on the step-halving ratios
  constexpr double kCoefficientTolerance = 0.01;  // relative, on the closed-form drift coefficients
  constexpr double kDuration = 60.0;              // [s], 60 cone periods
  const ConingTrajectory cone;
  const double W = cone.frequency;
  const double sin2 = std::pow(std::sin(cone.half_angle), 2);

  constexpr double kStart = 5.0;                  // [s], 5 cone periods
  const double uncompensated_100 = coning_drift(cone, 100.0, kStart, kDuration, false);
  const double uncompensated_200 = coning_drift(cone, 200.0, kStart, kDuration, false);
  const double compensated_100 = coning_drift(cone, 100.0, kStart, kDuration, true);
  const double compensated_200 = coning_drift(cone, 200.0, kStart, kDuration, true);
  const double lambda = W / 100.0;

  INFO("uncompensated " << uncompensated_100 << " / " << uncompensated_200 << " rad, compensated "
                        << compensated_100 << " / " << compensated_200 << " rad");
  CHECK(uncompensated_100 / uncompensated_200 == Approx(4.0).epsilon(kRatioTolerance));
  CHECK(compensated_100 / compensated_200 == Approx(16.0).epsilon(kRatioTolerance));
  CHECK(uncompensated_100 == Approx(W * sin2 * lambda * lambda / 12.0 * kDuration).epsilon(kCoefficientTolerance));
  CHECK(compensated_100 == Approx(W * sin2 * std::pow(lambda, 4) / 60.0 * kDuration).epsilon(kCoefficientTolerance));
  CHECK(uncompensated_100 / compensated_100 == Approx(5.0 / (lambda * lambda)).epsilon(kCoefficientTolerance));
}
