// The real-data terms' states: the Jacobian of the compensation against central
// finite differences of the nonlinear compensate_sample, its mapping into F_np, the groups' names,
// and the round trip between ImuExtraErrors and the state vector.
#include <catch2/catch.hpp>
#include <random>

#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kPi;
using sinscal::units::kDeg;
constexpr double kG = 9.80665;

// Perturbation of the finite differences per term (about 1e-3 of the term's prior, g-sensitivity
// larger, see there: the central
// difference's truncation error is then far below the tolerance, round-off ~1e-16 / h).
constexpr double kStepLeverArm = 1e-4;          // [m]
constexpr double kStepQuadratic = 1e-7;         // [1/(m/s^2)]
constexpr double kStepGSensitivity = 1e-5;      // [rad/s / (m/s^2)] (the size effect is quadratic in omega: exact central difference; smaller steps lose the 1e-3 m/s^2 size-effect change to round-off)
constexpr double kStepTimeOffset = 1e-5;        // [s]
// The compensation is linear in r, G and (nearly) in q, tau; the analytic Jacobian drops only the
// second-order couplings (G in the size effect's omega, q in the triad part): relative 1e-6 of a
// column is far below them and far above the differences' round-off.
constexpr double kRelativeTolerance = 1e-6;

ImuExtraErrors add_to_term(ImuExtraErrors e, int column, double h) {
  if (column < 6) {
    e.accel_lever_arm(column % 3, 1 + column / 3) += h;
  } else if (column < 9) {
    e.accel_quadratic_scale_factor(column - 6) += h;
  } else if (column < 18) {
    e.gyro_g_sensitivity((column - 9) / 3, (column - 9) % 3) += h;
  } else {
    e.time_offset += h;
  }
  return e;
}

double step_of(int column) {
  if (column < 6) return kStepLeverArm;
  if (column < 9) return kStepQuadratic;
  if (column < 18) return kStepGSensitivity;
  return kStepTimeOffset;
}

Eigen::Matrix<double, 6, 1> rates(const CompensatedSample& s, double dt) {
  Eigen::Matrix<double, 6, 1> y;
  y << s.dtheta_b / dt, s.dv_b / dt;
  return y;
}
}  // namespace

TEST_CASE("imu extra terms: the compensation Jacobian matches finite differences", "[imu_extra]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const double dt = 0.01;
  TriadErrors gyro;
  TriadErrors accel;
  accel.bias = Vector3(50e-6, -40e-6, 60e-6) * kG;
  accel.scale_factor_error = Vector3(40e-6, -25e-6, 30e-6);
  accel.installation << 0, 1e-4, -7e-5, -9e-5, 0, 6e-5, 1e-4, -8e-5, 0;
  gyro.scale_factor_error = Vector3(20e-6, -30e-6, 15e-6);
  ImuExtraErrors extra;
  extra.accel_lever_arm.col(1) = Vector3(0.02, -0.01, 0.015);
  extra.accel_lever_arm.col(2) = Vector3(-0.01, 0.03, 0.005);
  extra.accel_quadratic_scale_factor = Vector3(20e-6, -15e-6, 10e-6) / kG;
  extra.gyro_g_sensitivity << 0.1, -0.05, 0.02, 0.03, 0.08, -0.04, -0.02, 0.06, 0.1;
  extra.gyro_g_sensitivity *= kDeg / 3600.0 / kG;
  extra.time_offset = 1e-3;

  for (int trial = 0; trial < 5; ++trial) {
    // A sample in a rotation ramp: rate ~10 deg/s, angular acceleration ~20 deg/s^2, f ~ g.
    const Vector3 omega(n(rng) * 0.2, n(rng) * 0.2, n(rng) * 0.2);
    const Vector3 omega_dot(n(rng) * 0.3, n(rng) * 0.3, n(rng) * 0.3);
    const Vector3 f = Vector3(n(rng), n(rng), n(rng)).normalized() * kG;
    const Vector3 f_dot = omega.cross(f) * -1.0;
    SampleWindow w;
    w.dt = dt;
    w.span = 2.0 * dt;
    w.dtheta = omega * dt;
    w.dtheta_prev = (omega - omega_dot * dt) * dt;
    w.dtheta_next = (omega + omega_dot * dt) * dt;
    w.dv = f * dt;
    w.dv_prev = (f - f_dot * dt) * dt;
    w.dv_next = (f + f_dot * dt) * dt;

    const CompensatedSample s = compensate_sample(gyro, accel, extra, w);
    const ImuExtraJacobian J = imu_extra_jacobian(gyro, accel, extra, s, dt);
    for (int c = 0; c < 19; ++c) {
      const double h = step_of(c);
      const Eigen::Matrix<double, 6, 1> plus = rates(compensate_sample(gyro, accel, add_to_term(extra, c, h), w), dt);
      const Eigen::Matrix<double, 6, 1> minus = rates(compensate_sample(gyro, accel, add_to_term(extra, c, -h), w), dt);
      const Eigen::Matrix<double, 6, 1> fd = (plus - minus) / (2.0 * h);
      INFO("trial " << trial << " column " << c << "\nanalytic " << J.col(c).transpose() << "\nfinite   " << fd.transpose());
      REQUIRE(fd.norm() > 0.0);
      CHECK((J.col(c) - fd).norm() <= kRelativeTolerance * fd.norm());
    }
  }
}

TEST_CASE("imu extra terms: groups, names, state round trip and F_np columns", "[imu_extra]") {
  StateLayout layout(InstallationModel::full);
  ImuExtraTerms terms;
  terms.size_effect = terms.quadratic_scale_factor = terms.g_sensitivity = terms.time_offset = true;
  add_imu_extra_groups(layout, terms, ImuExtraSigma{}, ImuExtraErrors{});
  CHECK(layout.size() == kSpecFullModelStates + 19);
  const std::vector<std::string>& names = layout.names();
  CHECK(names[30] == "accelerometer.lever_arm[1][0]");
  CHECK(names[35] == "accelerometer.lever_arm[2][2]");
  CHECK(names[36] == "accelerometer.quadratic_scale_factor[0]");
  CHECK(names[39] == "gyro.g_sensitivity[0][0]");
  CHECK(names[47] == "gyro.g_sensitivity[2][2]");
  CHECK(names[48] == "time_offset");

  ImuExtraErrors e;
  e.accel_lever_arm.col(2) = Vector3(1, 2, 3);
  e.accel_quadratic_scale_factor = Vector3(4, 5, 6);
  e.gyro_g_sensitivity(1, 2) = 7;
  e.time_offset = 8;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.size());
  imu_extra_to_state(layout, e, x);
  CHECK(x(33) == 1.0);
  CHECK(x(36) == 4.0);
  CHECK(x(39 + 5) == 7.0);
  CHECK(x(48) == 8.0);
  const ImuExtraErrors back = imu_extra_from_state(layout, x, ImuExtraErrors{});
  CHECK(back.accel_lever_arm == e.accel_lever_arm);
  CHECK(back.gyro_g_sensitivity == e.gyro_g_sensitivity);
  CHECK(back.time_offset == e.time_offset);

  // Only some groups: the others come from the base.
  StateLayout partial(InstallationModel::misalignment);
  ImuExtraTerms only_time;
  only_time.time_offset = true;
  add_imu_extra_groups(partial, only_time, ImuExtraSigma{}, e);
  CHECK(partial.size() == 25);
  CHECK(partial.find_group(kTimeOffsetGroup)->initial(0) == 8.0);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(partial.size());
  y(24) = -1.0;
  const ImuExtraErrors mixed = imu_extra_from_state(partial, y, e);
  CHECK(mixed.time_offset == -1.0);
  CHECK(mixed.accel_quadratic_scale_factor == e.accel_quadratic_scale_factor);

  // F_np columns: phi rows -C J_omega, dv rows C J_f, at the groups' offsets.
  ImuExtraJacobian J = ImuExtraJacobian::Zero();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 19; ++c) J(r, c) = n(rng);
  }
  const Matrix3 C = exp_so3(Vector3(0.3, -0.2, 1.0));
  ErrorDynamics F;
  F.F_np.setZero(6, layout.parameter_size());
  add_imu_extra_columns(layout, C, J, F);
  constexpr double kRoundOff = 1e-14;  // products of O(1) numbers
  CHECK((F.F_np.block(0, 24, 3, 19) + C * J.topLeftCorner<3, 19>()).norm() < kRoundOff);
  CHECK((F.F_np.block(3, 24, 3, 19) - C * J.bottomLeftCorner<3, 19>()).norm() < kRoundOff);
  CHECK(F.F_np.leftCols(24).isZero(0.0));
}
