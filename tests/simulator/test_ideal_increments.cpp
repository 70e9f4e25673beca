// The ideal increments against closed forms and an independent quadrature.
#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/ideal_increments.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kDeg;
// The requirement: a 1e-9 rad error per sample at 100 Hz is already a 0.02 deg/h fake
// bias; the increments must be good to 1e-12 rad and 1e-11 m/s per sample.
constexpr double kRequiredAngle = 1e-12;     // [rad]
constexpr double kRequiredVelocity = 1e-11;  // [m/s]
// What the integrator actually delivers against the closed forms: round-off of sums of O(0.1)
// quantities (a few 1e-17) plus the closed forms' own round-off; 1e-15 / 1e-14 shows the margin.
constexpr double kAchievedAngle = 1e-15;     // [rad]
constexpr double kAchievedVelocity = 1e-14;  // [m/s]

TurntableSequence sequence_with(std::vector<TurntableStep> steps, const Quaternion& q0) {
  TurntableSequence q;
  q.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  q.rate_hz = 100.0;
  q.q_n_b0 = q0;
  q.steps = std::move(steps);
  return q;
}

// Closed-form integral of exp(-theta(t) [u x]) dt over [a, b = a + h] for theta = w t (h passed
// separately: b - a in floating point is not h late in a segment):
//   (b - a) I - (cos wa - cos wb)/w [u x] + ((b - a) - (sin wb - sin wa)/w) [u x]^2,
// the differences of sines and cosines written as products to avoid cancellation.
Matrix3 rodrigues_integral(const Vector3& u, double w, double a, double h) {
  const double mid = w * (a + 0.5 * h);
  const double half = 0.5 * w * h;
  const double cos_diff = 2.0 * std::sin(mid) * std::sin(half);   // cos wa - cos wb
  // h - (sin wb - sin wa) / w = h (1 - cos(mid) sinc(half)) = h (1 - cos mid) + h cos(mid) (1 - sinc(half))
  const double one_minus_sinc = half * half / 6.0 * (1.0 - half * half / 20.0 * (1.0 - half * half / 42.0));
  const double quadratic = h * (2.0 * std::sin(0.5 * mid) * std::sin(0.5 * mid)) + h * std::cos(mid) * one_minus_sinc;
  const Matrix3 U = skew(u);
  return h * Matrix3::Identity() - (cos_diff / w) * U + quadratic * U * U;
}

struct Errors {
  double angle = 0.0;
  double velocity = 0.0;
};
}  // namespace

TEST_CASE("dwell increments equal C_b_n omega_ie_n dt and -C_b_n g_n dt", "[ideal]") {
  const Quaternion q0(Eigen::AngleAxisd(2.0, Vector3(1, -3, 2).normalized()));
  // A long dwell: samples late in the run test the exactness of the time grid.
  const TurntableTrajectory trajectory(sequence_with({TurntableStep::dwell(3000.0)}, q0));
  const IdealIncrementIntegrator integrator(trajectory);
  const Matrix3 C_b_n = q0.toRotationMatrix().transpose();
  const Vector3 dtheta = C_b_n * trajectory.earth().omega_ie_n * 0.01;
  const Vector3 dv = -(C_b_n * trajectory.earth().g_n) * 0.01;
  Errors worst;
  for (const std::size_t k : {std::size_t{1}, std::size_t{2}, std::size_t{12345}, std::size_t{299999}, std::size_t{300000}}) {
    const IdealIncrement inc = integrator.sample(k);
    worst.angle = std::max(worst.angle, (inc.dtheta_b - dtheta).cwiseAbs().maxCoeff());
    worst.velocity = std::max(worst.velocity, (inc.dv_b - dv).cwiseAbs().maxCoeff());
    CHECK(inc.t == static_cast<double>(k) / 100.0);
  }
  INFO("dwell: worst angle error " << worst.angle << " rad, velocity error " << worst.velocity << " m/s");
  CHECK(worst.angle < kAchievedAngle);
  CHECK(worst.velocity < kAchievedVelocity);
  CHECK_THROWS_AS(integrator.sample(0), std::out_of_range);
  CHECK_THROWS_AS(integrator.sample(300001), std::out_of_range);
}

TEST_CASE("constant-rate rotations match the closed-form Rodrigues integral", "[ideal]") {
  const Quaternion q0(Eigen::AngleAxisd(0.7, Vector3(0.3, 1, -0.4).normalized()));
  const RotationFrame frame = GENERATE(RotationFrame::body, RotationFrame::navigation);
  const RotationAxis axis = GENERATE(RotationAxis::x, RotationAxis::z);
  const double rate = 10 * kDeg;
  const double angle = GENERATE(90 * kDeg, -180 * kDeg);
  const TurntableTrajectory trajectory(sequence_with({TurntableStep::rotate(axis, frame, angle, rate)}, q0));
  const IdealIncrementIntegrator integrator(trajectory);
  const TurntableSegment& s = trajectory.segments()[0];
  const double w = angle < 0 ? -s.peak_rate : s.peak_rate;
  const Matrix3 C_b0_n = q0.toRotationMatrix().transpose();
  Errors worst;
  for (std::size_t k = 1; k <= trajectory.sample_count(); k += 37) {
    const double a = static_cast<double>(k - 1) / 100.0;
    const double h = 1.0 / 100.0;  // the integrator's interval: exactly dt long
    const Matrix3 M = rodrigues_integral(s.axis_b, w, a, h);
    const Vector3 dtheta = s.axis_b * (w * h) + M * C_b0_n * trajectory.earth().omega_ie_n;
    const Vector3 dv = -(M * C_b0_n * trajectory.earth().g_n);
    const IdealIncrement inc = integrator.sample(k);
    worst.angle = std::max(worst.angle, (inc.dtheta_b - dtheta).cwiseAbs().maxCoeff());
    worst.velocity = std::max(worst.velocity, (inc.dv_b - dv).cwiseAbs().maxCoeff());
  }
  INFO("rotation: worst angle error " << worst.angle << " rad, velocity error " << worst.velocity << " m/s");
  CHECK(worst.angle < kAchievedAngle);
  CHECK(worst.velocity < kAchievedVelocity);
  CHECK(worst.angle < kRequiredAngle);
  CHECK(worst.velocity < kRequiredVelocity);
}

namespace {
// Independent reference: composite 5-point Gauss-Legendre in long double over n sub-intervals of
// [a, b] (a and b chosen by the caller so that the integrand is smooth inside).
std::pair<Vector3, Vector3> gauss_legendre(const TurntableTrajectory& trajectory, double a, double b, int n) {
  static const long double x[5] = {0.0L, -0.5384693101056830910363144L, 0.5384693101056830910363144L,
                                   -0.9061798459386639927976269L, 0.9061798459386639927976269L};
  static const long double wt[5] = {0.5688888888888888888888889L, 0.4786286704993664680412915L,
                                    0.4786286704993664680412915L, 0.2369268850561890875142640L,
                                    0.2369268850561890875142640L};
  long double sum[6] = {0, 0, 0, 0, 0, 0};
  const long double h = (static_cast<long double>(b) - a) / n;
  for (int i = 0; i < n; ++i) {
    const long double mid = a + (i + 0.5L) * h;
    for (int j = 0; j < 5; ++j) {
      const TurntableKinematics k = trajectory.at_segment(0, static_cast<double>(mid + 0.5L * h * x[j]));
      for (int c = 0; c < 3; ++c) {
        sum[c] += wt[j] * 0.5L * h * k.omega_ib_b(c);
        sum[3 + c] += wt[j] * 0.5L * h * k.f_ib_b(c);
      }
    }
  }
  return {Vector3(double(sum[0]), double(sum[1]), double(sum[2])), Vector3(double(sum[3]), double(sum[4]), double(sum[5]))};
}
}  // namespace

TEST_CASE("trapezoidal rotation: the sample holding a ramp end is split at the kink", "[ideal]") {
  const Quaternion q0(Eigen::AngleAxisd(0.4, Vector3(-1, 0.5, 0.2).normalized()));
  // T = 14 s, ramps of 8/7 s: the kinks fall inside samples 115 and 1286.
  const TurntableTrajectory trajectory(
      sequence_with({TurntableStep::rotate(RotationAxis::y, RotationFrame::body, 90 * kDeg, 7 * kDeg, 6.125 * kDeg)}, q0));
  const IdealIncrementIntegrator integrator(trajectory);
  const std::vector<double> kinks = trajectory.breakpoints(0);
  Errors worst;
  for (const std::size_t k : {std::size_t{1}, std::size_t{50}, std::size_t{115}, std::size_t{116}, std::size_t{700},
                              std::size_t{1286}, std::size_t{1400}}) {
    const double a = static_cast<double>(k - 1) / 100.0;
    const double b = a + 1.0 / 100.0;  // the integrator's interval: exactly dt long
    Vector3 dtheta = Vector3::Zero();
    Vector3 dv = Vector3::Zero();
    std::vector<double> cuts{a};
    for (const double kink : kinks) {
      if (kink > a && kink < b) cuts.push_back(kink);
    }
    cuts.push_back(b);
    for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
      const auto [dth, dvel] = gauss_legendre(trajectory, cuts[p], cuts[p + 1], 8);
      dtheta += dth;
      dv += dvel;
    }
    const IdealIncrement inc = integrator.sample(k);
    worst.angle = std::max(worst.angle, (inc.dtheta_b - dtheta).cwiseAbs().maxCoeff());
    worst.velocity = std::max(worst.velocity, (inc.dv_b - dv).cwiseAbs().maxCoeff());
  }
  INFO("trapezoid: worst angle error " << worst.angle << " rad, velocity error " << worst.velocity << " m/s");
  CHECK(worst.angle < kAchievedAngle);
  CHECK(worst.velocity < kAchievedVelocity);
  // The sum of the rotation increments about y reaches 90 deg plus the Earth-rate contribution.
  Vector3 total = Vector3::Zero();
  for (std::size_t k = 1; k <= trajectory.sample_count(); ++k) total += integrator.sample(k).dtheta_b;
  // The Earth rate adds at most |omega_ie| T to any component over the T = 14 s of the turn.
  const double earth_rate_bound = 14.0 * wgs84::kEarthRate;
  CHECK(std::abs(total.y() - 90 * kDeg) < earth_rate_bound);
}
