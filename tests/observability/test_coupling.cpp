#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/io/option_names.hpp"
#include "sinscal/filter/error_model.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/observability/coupling.hpp"
#include "sinscal/observability/nominal_linearisation.hpp"

using namespace sinscal;

namespace {
// Exact small-integer entries (+-1, C_n_b0 columns) are reproduced to round-off.
constexpr double kRoundOff = 1e-12;
// Propagated through short.json with the filter's second-order step at 100 Hz, the attitude part of
// the coupling direction follows C_n_b(t) zeta to the step's truncation error (omega dt)^3 / 24 per
// step (30 deg/s: 6e-9), ~1.6e-6 after the first rotation and 2.3e-6 at most (measured); the
// velocity part grows from that attitude residual as g t: 1.8e-3 m/s at most (measured, 264 s).
// Bounds: twice the measured values. (Per rad of zeta: a 5 arcmin zeta gives 2.7e-6 m/s.)
constexpr double kPropagatedAttitude = 5e-6;  // [rad per rad]
constexpr double kPropagatedVelocity = 4e-3;  // [m/s per rad]
// A global error of second order in dt falls by 4 when dt halves; measured 4.00 and 4.00.
constexpr double kSecondOrderRatio = 0.2;
}  // namespace

TEST_CASE("coupling directions of the full model: C_n_b zeta and [zeta x] in both triads", "[coupling]") {
  const StateLayout layout(InstallationModel::full);
  const Matrix3 C_n_b0 = Eigen::AngleAxisd(0.4, Vector3(0.3, -1.0, 0.5).normalized()).toRotationMatrix();
  const CouplingSubspace c = common_misalignment_directions(layout, C_n_b0);
  REQUIRE(c.representable);
  REQUIRE(c.directions.cols() == 3);
  // zeta = e_x: attitude C_n_b0 e_x, installation (1,2) = -1, (2,1) = +1 in both triads.
  const Eigen::VectorXd d = c.directions.col(0);
  CHECK((d.segment<3>(NavIdx::att) - C_n_b0.col(0)).norm() < kRoundOff);
  CHECK(d.segment<3>(NavIdx::dv).norm() == 0.0);
  for (const std::string sensor : {"gyro", "accelerometer"}) {
    for (int i = 0; i < layout.size(); ++i) {
      const std::string& name = layout.names()[static_cast<std::size_t>(i)];
      if (name.rfind(sensor + ".", 0) != 0) continue;
      double expected = 0.0;
      if (name == sensor + ".installation[1][2]") expected = -1.0;
      if (name == sensor + ".installation[2][1]") expected = 1.0;
      INFO(name);
      CHECK(std::abs(d(i) - expected) < kRoundOff);
    }
  }
}

TEST_CASE("coupling directions of the misalignment model are zeta itself", "[coupling]") {
  const StateLayout layout(InstallationModel::misalignment);
  const CouplingSubspace c = common_misalignment_directions(layout, Matrix3::Identity());
  REQUIRE(c.representable);
  for (int k = 0; k < 3; ++k) {
    const Eigen::VectorXd d = c.directions.col(k);
    CHECK((d.segment<3>(NavIdx::att) - Vector3::Unit(k)).norm() < kRoundOff);
    const int g = layout.gyro().offset + 6;  // after bias[3], scale_factor_error[3]
    const int a = layout.accelerometer().offset + 6;
    CHECK((d.segment<3>(g) - Vector3::Unit(k)).norm() < kRoundOff);
    CHECK((d.segment<3>(a) - Vector3::Unit(k)).norm() < kRoundOff);
    CHECK(layout.names()[static_cast<std::size_t>(g + k)] == "gyro.misalignment[" + std::to_string(k) + "]");
  }
}

TEST_CASE("the lower-triangular model cannot represent a common rotation", "[coupling]") {
  const StateLayout layout(InstallationModel::lower_triangular);
  const CouplingSubspace c = common_misalignment_directions(layout, Matrix3::Identity());
  CHECK_FALSE(c.representable);
  CHECK(c.directions.cols() == 0);
}

namespace {
struct PropagationError {
  double attitude = 0.0;  // max |phi(t) - C_n_b(t) zeta| [rad per rad of zeta]
  double velocity = 0.0;  // max |dv(t)| [m/s per rad of zeta]
};

// Propagates the three coupling directions with the filter's transition (second-order step per IMU
// interval) and compares them with the analytic solution every 10 samples.
PropagationError propagate_coupling(const TurntableTrajectory& trajectory, InstallationModel model) {
  const StateLayout layout(model);
  const CouplingSubspace c = common_misalignment_directions(layout, trajectory.at(0.0).C_n_b);
  REQUIRE(c.representable);
  TransitionAccumulator phi(layout.parameter_size());
  const TriadErrors zero;
  PropagationError worst;
  for (std::size_t k = 1; k <= trajectory.sample_count(); ++k) {
    const ErrorModelPoint p = nominal_error_model_point(trajectory, k);
    phi.add_step(error_dynamics(layout, p, zero, zero), p.dt);
    if (k % 10 != 0) continue;
    const Matrix3 C_n_b = trajectory.at(trajectory.sample_time(k)).C_n_b;
    for (int z = 0; z < 3; ++z) {
      const Eigen::VectorXd x0 = c.directions.col(z);
      Vector6 x_nav = phi.A() * x0.head<NavIdx::size>();
      x_nav.noalias() += phi.B() * x0.tail(layout.parameter_size());
      worst.attitude = std::max(worst.attitude, (x_nav.head<3>() - C_n_b * Vector3::Unit(z)).norm());
      worst.velocity = std::max(worst.velocity, x_nav.tail<3>().norm());
    }
  }
  return worst;
}
}  // namespace

TEST_CASE("the filter's error model carries the coupling direction as derived: phi = C_n_b(t) zeta, dv = 0",
          "[coupling]") {
  // short.json: 18 rotations at 30 deg/s, 264 s. The residual is the truncation of the
  // second-order step alone: it falls by 4 when the IMU rate doubles (the direction is an exact
  // solution of the continuous model), and at 100 Hz it stays below the bounds above.
  TurntableSequence sequence = io::load_sequence(std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/short.json");
  const TurntableTrajectory at_100_hz(sequence);
  sequence.rate_hz = 200.0;
  const TurntableTrajectory at_200_hz(sequence);
  for (const InstallationModel model : {InstallationModel::full, InstallationModel::misalignment}) {
    const PropagationError e100 = propagate_coupling(at_100_hz, model);
    const PropagationError e200 = propagate_coupling(at_200_hz, model);
    INFO("model " << io::installation_model_name(model) << ": 100 Hz attitude " << e100.attitude << ", velocity "
                  << e100.velocity << "; 200 Hz attitude " << e200.attitude << ", velocity " << e200.velocity);
    CHECK(e100.attitude < kPropagatedAttitude);
    CHECK(e100.velocity < kPropagatedVelocity);
    CHECK(e100.attitude / e200.attitude == Approx(4.0).margin(kSecondOrderRatio));
    CHECK(e100.velocity / e200.velocity == Approx(4.0).margin(kSecondOrderRatio));
  }
}

TEST_CASE("coupling directions against the misalignment functionals: zeta = e_k, delta = 0", "[coupling]") {
  const StateLayout layout(InstallationModel::full);
  const Matrix3 C_n_b0 = Eigen::AngleAxisd(0.4, Vector3(0.3, -1.0, 0.5).normalized()).toRotationMatrix();
  const CouplingSubspace c = common_misalignment_directions(layout, C_n_b0);
  REQUIRE(c.representable);
  for (int k = 0; k < 3; ++k) {
    for (int axis = 0; axis < 3; ++axis) {
      const double zeta = misalignment_functional(layout, MisalignmentCombination::common, axis).dot(c.directions.col(k));
      const double delta =
          misalignment_functional(layout, MisalignmentCombination::differential, axis).dot(c.directions.col(k));
      CHECK(std::abs(zeta - (axis == k ? 1.0 : 0.0)) < kRoundOff);
      CHECK(std::abs(delta) < kRoundOff);
    }
  }
}
