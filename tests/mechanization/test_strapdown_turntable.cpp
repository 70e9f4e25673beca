// The mechanization on a turntable (the calibrator's use): rotations about body- and
// navigation-fixed axes at a fixed site, with increments integrated from the closed-form
// kinematics of sinscal::TurntableTrajectory (4-point Gauss-Legendre per sample: the integrands are
// smooth inside a sample, the error is ~ (omega dt)^8). Position held (PositionMode::fixed).
#include <catch2/catch.hpp>
#include <array>
#include <cmath>

#include "sinscal/mechanization/strapdown.hpp"
#include "sinscal/mechanization/turntable.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {

using sinscal::units::kPi;
using sinscal::units::kDeg;
using sinscal::units::kArcsec;

struct Increments {
  Vector3 dtheta = Vector3::Zero();
  Vector3 dv = Vector3::Zero();
};

Increments integrate_sample(const TurntableTrajectory& trajectory, std::size_t k) {
  static constexpr std::array<double, 4> kNodes = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                                   0.8611363115940526};
  static constexpr std::array<double, 4> kWeights = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                                     0.3478548451374538};
  const double t1 = trajectory.sample_time(k - 1);
  const double t2 = trajectory.sample_time(k);
  const double mid = 0.5 * (t1 + t2);
  const double half = 0.5 * (t2 - t1);
  Increments increments;
  for (std::size_t i = 0; i < kNodes.size(); ++i) {
    const TurntableKinematics kinematics = trajectory.at(mid + half * kNodes[i]);
    increments.dtheta += kWeights[i] * half * kinematics.omega_ib_b;
    increments.dv += kWeights[i] * half * kinematics.f_ib_b;
  }
  return increments;
}

struct TurntableErrors {
  double attitude = 0.0;  // [rad] at the end
  double velocity = 0.0;  // [m/s] largest over the run
};

TurntableErrors run(const TurntableTrajectory& trajectory, bool coning_sculling) {
  StrapdownConfig config;
  config.position_mode = PositionMode::fixed;
  config.coning_sculling = coning_sculling;
  NavState initial;
  initial.q_n_b = trajectory.sequence().q_n_b0;
  initial.position = trajectory.sequence().site;
  Strapdown ins(config, initial);
  TurntableErrors errors;
  for (std::size_t k = 1; k <= trajectory.sample_count(); ++k) {
    const Increments increments = integrate_sample(trajectory, k);
    ins.step(increments.dtheta, increments.dv, trajectory.sample_interval());
    errors.velocity = std::max(errors.velocity, ins.state().v_n.norm());
  }
  const Quaternion q_true = trajectory.at(trajectory.duration()).q_n_b;
  errors.attitude = quat_log(ins.state().q_n_b * q_true.conjugate()).norm();
  return errors;
}

}  // namespace

TEST_CASE("turntable rotations with continuous rates keep attitude and velocity", "[strapdown][turntable]") {
  // Trapezoidal rate profiles (continuous rate): the rotation, third-order and sculling terms make
  // a turn at constant rate exact to O((omega dt)^3) per step. A 0.01 deg/h gyro bias over this
  // 2.5 min run is 0.09 arcsec and a 50 ug accelerometer bias 0.07 m/s: the mechanization's own
  // errors must stay far below such signals.
  constexpr double kAttitudeTolerance = 0.001 * kArcsec;  // [rad]
  constexpr double kVelocityTolerance = 1e-6;             // [m/s]
  TurntableSequence sequence;
  sequence.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  sequence.q_n_b0 = Quaternion(Eigen::AngleAxisd(20.0 * kDeg, Vector3::UnitZ()));
  sequence.steps = {TurntableStep::dwell(10.0),
                    TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90.0 * kDeg, 10.0 * kDeg, 20.0 * kDeg),
                    TurntableStep::dwell(10.0),
                    TurntableStep::rotate(RotationAxis::y, RotationFrame::body, -180.0 * kDeg, 20.0 * kDeg, 10.0 * kDeg),
                    TurntableStep::dwell(10.0),
                    TurntableStep::rotate(RotationAxis::x, RotationFrame::navigation, 270.0 * kDeg, 30.0 * kDeg, 30.0 * kDeg),
                    TurntableStep::dwell(10.0)};
  const TurntableTrajectory trajectory(sequence);
  const TurntableErrors compensated = run(trajectory, true);
  const TurntableErrors uncompensated = run(trajectory, false);
  INFO("compensated: attitude " << compensated.attitude / kArcsec << " arcsec, velocity " << compensated.velocity
                                << " m/s; without coning/sculling: " << uncompensated.attitude / kArcsec
                                << " arcsec, " << uncompensated.velocity << " m/s");
  CHECK(compensated.attitude < kAttitudeTolerance);
  CHECK(compensated.velocity < kVelocityTolerance);
  // Without the compensation terms both errors are larger.
  CHECK(uncompensated.attitude > 10.0 * compensated.attitude);
  CHECK(uncompensated.velocity > 10.0 * compensated.velocity);
}

TEST_CASE("instant starts and stops cost the one-plus-previous sculling term one bounded step", "[strapdown][turntable]") {
  // The previous-sample terms assume rates that are smooth across samples. At an instant start or
  // stop the sculling term (1/12)(dtheta_prev x dv + dv_prev x dtheta) sees a rate jump and adds a
  // spurious (1/12) |omega x f| dt^2 once: 1.4e-5 m/s at 10 deg/s about a horizontal axis.
  // Two jumps here; the bound below is their sum with 10 % margin.
  constexpr double kAttitudeTolerance = 0.001 * kArcsec;  // [rad], coning is unaffected
  TurntableSequence sequence;
  sequence.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  sequence.steps = {TurntableStep::dwell(10.0),
                    TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90.0 * kDeg, 10.0 * kDeg),
                    TurntableStep::dwell(10.0)};
  const TurntableTrajectory trajectory(sequence);
  const TurntableErrors errors = run(trajectory, true);
  const double dt = trajectory.sample_interval();
  const double g = -trajectory.earth().g_n.z();
  const double jump_bound = 2.0 * (10.0 * kDeg) * g * dt * dt / 12.0 * 1.1;
  INFO("attitude " << errors.attitude / kArcsec << " arcsec, velocity " << errors.velocity << " m/s, bound " << jump_bound);
  CHECK(errors.attitude < kAttitudeTolerance);
  CHECK(errors.velocity < jump_bound);
}
