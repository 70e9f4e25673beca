#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/filter/error_model.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/observability/nominal_linearisation.hpp"
#include "sinscal/simulator/ideal_increments.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kPi;
using sinscal::units::kDeg;
// Simpson's rule on kink-free pieces vs odeint RKF78 (both ~1e-15 of the increment): the sum of
// both errors and the round-off of a 1.7e-3 rad / 0.1 m/s increment, with margin.
constexpr double kIncrementAngle = 1e-14;     // [rad]
constexpr double kIncrementVelocity = 1e-13;  // [m/s]
// Entries of F built from the same quantities in two ways agree to round-off.
constexpr double kRoundOff = 1e-12;

// A sequence with every kind of sample: dwells, an instant body rotation, a navigation-axis
// rotation, and a trapezoidal rotation whose ramp ends fall inside samples (t_accel = 0.72165 s).
TurntableSequence mixed_sequence() {
  TurntableSequence seq;
  seq.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  seq.rate_hz = 100.0;
  seq.q_n_b0 = Quaternion(Eigen::AngleAxisd(0.3, Vector3(1.0, 2.0, 3.0).normalized()));
  const double angle = 90.0 * kDeg;
  const double rate = 9.7 * kDeg;
  const double total = 10.0;                      // whole number of samples
  const double t_accel = total - angle / rate;    // not a whole number of samples
  seq.steps = {TurntableStep::dwell(1.0),
               TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 30.0 * kDeg, 10.0 * kDeg),
               TurntableStep::dwell(0.5),
               TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, -45.0 * kDeg, 15.0 * kDeg),
               TurntableStep::rotate(RotationAxis::y, RotationFrame::body, angle, rate, rate / t_accel),
               TurntableStep::dwell(0.5)};
  return seq;
}
}  // namespace

TEST_CASE("nominal increments equal the odeint ideal increments, ramps inside samples included",
          "[nominal_linearisation]") {
  const TurntableTrajectory trajectory(mixed_sequence());
  // The ramp ends really fall inside samples.
  const std::vector<double> kinks = trajectory.breakpoints(4);
  REQUIRE(kinks.size() == 2);
  REQUIRE(std::abs(kinks[0] * 100.0 - std::round(kinks[0] * 100.0)) > 0.1);
  const IdealIncrementIntegrator ideal(trajectory);
  double worst_angle = 0.0;
  double worst_velocity = 0.0;
  for (std::size_t k = 1; k <= trajectory.sample_count(); ++k) {
    const NominalIncrements nominal = nominal_increments(trajectory, k);
    const IdealIncrement reference = ideal.sample(k);
    worst_angle = std::max(worst_angle, (nominal.dtheta_b - reference.dtheta_b).cwiseAbs().maxCoeff());
    worst_velocity = std::max(worst_velocity, (nominal.dv_b - reference.dv_b).cwiseAbs().maxCoeff());
  }
  CHECK(worst_angle < kIncrementAngle);
  CHECK(worst_velocity < kIncrementVelocity);
  CHECK_THROWS_AS(nominal_increments(trajectory, 0), std::out_of_range);
  CHECK_THROWS_AS(nominal_increments(trajectory, trajectory.sample_count() + 1), std::out_of_range);
}

TEST_CASE("nominal error-model point: mid-interval attitude, -g_n, rest, the interval", "[nominal_linearisation]") {
  const TurntableTrajectory trajectory(mixed_sequence());
  const std::size_t k = 150;  // inside the body-x rotation (samples 101..400)
  REQUIRE(trajectory.segments()[trajectory.segment_of_sample(k)].rotating);
  const ErrorModelPoint p = nominal_error_model_point(trajectory, k);
  const double t_mid = 0.5 * (trajectory.sample_time(k - 1) + trajectory.sample_time(k));
  CHECK((p.C_n_b - trajectory.at(t_mid).C_n_b).norm() < kRoundOff);
  CHECK((p.f_ib_n + trajectory.earth().g_n).norm() == 0.0);
  CHECK(p.v_n.norm() == 0.0);
  CHECK(p.dt == Approx(0.01).epsilon(1e-14));
  CHECK((p.earth.omega_ie_n - trajectory.earth().omega_ie_n).norm() == 0.0);
}

TEST_CASE("the constant F of a dwell equals the per-sample F inside it", "[nominal_linearisation]") {
  const TurntableTrajectory trajectory(mixed_sequence());
  const StateLayout layout(InstallationModel::full);
  const TriadErrors zero;
  const std::size_t dwell = 2;  // the 0.5 s dwell after the body-x rotation
  REQUIRE_FALSE(trajectory.segments()[dwell].rotating);
  const std::size_t k = trajectory.segments()[dwell].sample_begin + 7;
  const ErrorDynamics F_sample = error_dynamics(layout, nominal_error_model_point(trajectory, k), zero, zero);
  const ErrorDynamics F_dwell = error_dynamics(layout, static_error_model_point(trajectory, dwell), zero, zero);
  CHECK((F_sample.F_nn - F_dwell.F_nn).norm() < kRoundOff);
  CHECK((F_sample.F_np - F_dwell.F_np).norm() < kRoundOff * F_dwell.F_np.norm());
  CHECK_THROWS_AS(static_error_model_point(trajectory, 1), std::invalid_argument);
}
