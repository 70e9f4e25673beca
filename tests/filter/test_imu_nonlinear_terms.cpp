// The optional model terms' states (gyro scale-factor asymmetry and rate-dependent scale factor,
// accelerometer cubic and cross-coupling terms; imu_extra_states.hpp): the Jacobian columns of the
// compensation against central finite differences of compensate_sample, their names and state
// round trip, and that the terms leave compensate_sample unchanged when they are zero.
#include <catch2/catch.hpp>
#include <random>

#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kDeg;
constexpr double kG = 9.80665;

// Finite-difference steps (the compensation is linear in each of the terms: the central difference
// has no truncation error; its round-off is ~1e-16 |output| / h, so the steps of the new terms are
// their priors: 1e-6 / g^2 for the cubic term left ~1e-7 m/s^2 of round-off, 3e-6 of its column).
constexpr double kStepLeverArm = 1e-4;            // [m]
constexpr double kStepQuadratic = 1e-7;           // [1/(m/s^2)]
constexpr double kStepGSensitivity = 1e-5;        // [rad/s / (m/s^2)] (as test_imu_extra_states.cpp)
constexpr double kStepTimeOffset = 1e-5;          // [s]
constexpr double kStepAsymmetry = 1e-4;           // [-]
constexpr double kStepRateScaleFactor = 1e-6 / kDeg;  // [1/(rad/s)]
constexpr double kStepCubic = 1e-4 / (kG * kG);   // [1/(m/s^2)^2]
constexpr double kStepCrossCoupling = 1e-4 / kG;  // [1/(m/s^2)]
// As test_imu_extra_states.cpp: the analytic columns drop only second-order couplings (products of
// two terms: G K3 u^3 in the rate rows, 5e-8 of a column here); relative 1e-6 is above them and the
// round-off of the differences.
constexpr double kRelativeTolerance = 1e-6;

// The column layout of ImuExtraJacobian (imu_extra_states.hpp).
constexpr int kAsymmetryColumn = 19;
constexpr int kRateColumn = 22;
constexpr int kCubicColumn = 25;
constexpr int kCrossColumn = 28;
constexpr int kCrossEntries[6][2] = {{0, 1}, {0, 2}, {1, 0}, {1, 2}, {2, 0}, {2, 1}};

ImuExtraErrors add_to_term(ImuExtraErrors e, int column, double h) {
  if (column < 6) {
    e.accel_lever_arm(column % 3, 1 + column / 3) += h;
  } else if (column < 9) {
    e.accel_quadratic_scale_factor(column - 6) += h;
  } else if (column < 18) {
    e.gyro_g_sensitivity((column - 9) / 3, (column - 9) % 3) += h;
  } else if (column < kAsymmetryColumn) {
    e.time_offset += h;
  } else if (column < kRateColumn) {
    e.gyro_scale_factor_asymmetry(column - kAsymmetryColumn) += h;
  } else if (column < kCubicColumn) {
    e.gyro_rate_scale_factor(column - kRateColumn) += h;
  } else if (column < kCrossColumn) {
    e.accel_cubic_scale_factor(column - kCubicColumn) += h;
  } else {
    const int n = column - kCrossColumn;
    e.accel_cross_coupling(kCrossEntries[n][0], kCrossEntries[n][1]) += h;
  }
  return e;
}

double step_of(int column) {
  if (column < 6) return kStepLeverArm;
  if (column < 9) return kStepQuadratic;
  if (column < 18) return kStepGSensitivity;
  if (column < kAsymmetryColumn) return kStepTimeOffset;
  if (column < kRateColumn) return kStepAsymmetry;
  if (column < kCubicColumn) return kStepRateScaleFactor;
  if (column < kCrossColumn) return kStepCubic;
  return kStepCrossCoupling;
}

Eigen::Matrix<double, 6, 1> rates(const CompensatedSample& s, double dt) {
  Eigen::Matrix<double, 6, 1> y;
  y << s.dtheta_b / dt, s.dv_b / dt;
  return y;
}

ImuExtraErrors every_term() {
  ImuExtraErrors extra;
  extra.accel_lever_arm.col(1) = Vector3(0.02, -0.01, 0.015);
  extra.accel_lever_arm.col(2) = Vector3(-0.01, 0.03, 0.005);
  extra.accel_quadratic_scale_factor = Vector3(20e-6, -15e-6, 10e-6) / kG;
  extra.gyro_g_sensitivity << 0.1, -0.05, 0.02, 0.03, 0.08, -0.04, -0.02, 0.06, 0.1;
  extra.gyro_g_sensitivity *= kDeg / 3600.0 / kG;
  extra.time_offset = 1e-3;
  extra.gyro_scale_factor_asymmetry = Vector3(50e-6, -30e-6, 40e-6);
  extra.gyro_rate_scale_factor = Vector3(0.5e-6, -0.8e-6, 0.3e-6) / kDeg;
  extra.accel_cubic_scale_factor = Vector3(10e-6, -20e-6, 15e-6) / (kG * kG);
  extra.accel_cross_coupling << 0, 30e-6, -20e-6, 25e-6, 0, -15e-6, 10e-6, 35e-6, 0;
  extra.accel_cross_coupling /= kG;
  return extra;
}

// Samples in rotation ramps: rate ~10 deg/s (both signs), angular acceleration ~20 deg/s^2, f ~ g.
std::vector<SampleWindow> windows(double dt) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<SampleWindow> out;
  for (int trial = 0; trial < 5; ++trial) {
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
    out.push_back(w);
  }
  return out;
}

void check_columns(const TriadErrors& gyro, const TriadErrors& accel, const ImuExtraErrors& extra, bool gyro_force_rows) {
  const double dt = 0.01;
  int trial = 0;
  for (const SampleWindow& w : windows(dt)) {
    const CompensatedSample s = compensate_sample(gyro, accel, extra, w);
    const ImuExtraJacobian J = imu_extra_jacobian(gyro, accel, extra, s, dt);
    for (int c = 0; c < kImuExtraTermCount; ++c) {
      const double h = step_of(c);
      const Eigen::Matrix<double, 6, 1> plus = rates(compensate_sample(gyro, accel, add_to_term(extra, c, h), w), dt);
      const Eigen::Matrix<double, 6, 1> minus = rates(compensate_sample(gyro, accel, add_to_term(extra, c, -h), w), dt);
      const Eigen::Matrix<double, 6, 1> fd = (plus - minus) / (2.0 * h);
      INFO("trial " << trial << " column " << c << "\nanalytic " << J.col(c).transpose() << "\nfinite   " << fd.transpose());
      REQUIRE(fd.norm() > 0.0);
      const bool gyro_term = c >= kAsymmetryColumn && c < kCubicColumn;
      if (gyro_term && !gyro_force_rows) {
        // The size effect's omega_dot through a, c is neglected (imu_extra_states.hpp): the rate rows only.
        CHECK((J.col(c).head<3>() - fd.head<3>()).norm() <= kRelativeTolerance * fd.head<3>().norm());
      } else {
        CHECK((J.col(c) - fd).norm() <= kRelativeTolerance * fd.norm());
      }
    }
    ++trial;
  }
}

TriadErrors gyro_triad() {
  TriadErrors gyro;
  gyro.bias = Vector3(0.01, -0.02, 0.015) * kDeg / 3600.0;
  gyro.scale_factor_error = Vector3(20e-6, -30e-6, 15e-6);
  gyro.installation << 0, -6e-5, 8e-5, 7e-5, 0, -5e-5, -9e-5, 4e-5, 0;
  return gyro;
}

TriadErrors accel_triad() {
  TriadErrors accel;
  accel.bias = Vector3(50e-6, -40e-6, 60e-6) * kG;
  accel.scale_factor_error = Vector3(40e-6, -25e-6, 30e-6);
  accel.installation << 0, 1e-4, -7e-5, -9e-5, 0, 6e-5, 1e-4, -8e-5, 0;
  return accel;
}
}  // namespace

TEST_CASE("optional model terms: all 34 Jacobian columns match finite differences (no lever arms)", "[imu_extra][nonlinear]") {
  ImuExtraErrors extra = every_term();
  extra.accel_lever_arm.setZero();
  // Without lever arms there is no size effect: every column, force rows included, is exact to first order.
  // (The lever-arm columns themselves are still tested: they are -W, independent of r.)
  check_columns(gyro_triad(), accel_triad(), extra, true);
}

TEST_CASE("optional model terms: the Jacobian columns match finite differences with every term on", "[imu_extra][nonlinear]") {
  check_columns(gyro_triad(), accel_triad(), every_term(), false);
}

TEST_CASE("optional model terms: with them zero the gyro path is the triad model and the first 19 columns are unchanged", "[imu_extra][nonlinear]") {
  // The shipped runs' outputs depend on this (scripts/compare_outputs.sh checks them byte for byte).
  ImuExtraErrors base = every_term();
  base.gyro_scale_factor_asymmetry.setZero();
  base.gyro_rate_scale_factor.setZero();
  base.accel_cubic_scale_factor.setZero();
  base.accel_cross_coupling.setZero();
  for (const SampleWindow& w : windows(0.01)) {
    const CompensatedSample s = compensate_sample(gyro_triad(), accel_triad(), base, w);
    // The gyro path without a, c is the triad model's own compensate_increment.
    CHECK(compensate_gyro_increment(gyro_triad(), base, w.dtheta, w.dt) == compensate_increment(gyro_triad(), w.dtheta, w.dt));
    const ImuExtraJacobian J = imu_extra_jacobian(gyro_triad(), accel_triad(), base, s, 0.01);
    const ImuExtraJacobian J_error_free_gyro = imu_extra_jacobian(TriadErrors{}, accel_triad(), base, s, 0.01);
    // The first 19 columns do not depend on the gyro triad.
    CHECK(J.leftCols(19) == J_error_free_gyro.leftCols(19));
  }
}

TEST_CASE("optional model terms: groups, names and state round trip", "[imu_extra][nonlinear]") {
  StateLayout layout(InstallationModel::full);
  ImuExtraTerms terms;
  terms.scale_factor_asymmetry = terms.rate_scale_factor = terms.cubic_scale_factor = terms.cross_coupling = true;
  add_imu_extra_groups(layout, terms, ImuExtraSigma{}, ImuExtraErrors{});
  CHECK(layout.size() == kSpecFullModelStates + 15);
  const std::vector<std::string>& names = layout.names();
  const int p = kSpecFullModelStates;
  CHECK(names[static_cast<std::size_t>(p)] == "gyro.scale_factor_asymmetry[0]");
  CHECK(names[static_cast<std::size_t>(p + 3)] == "gyro.rate_scale_factor[0]");
  CHECK(names[static_cast<std::size_t>(p + 6)] == "accelerometer.cubic_scale_factor[0]");
  CHECK(names[static_cast<std::size_t>(p + 9)] == "accelerometer.cross_coupling[0][1]");
  CHECK(names[static_cast<std::size_t>(p + 14)] == "accelerometer.cross_coupling[2][1]");
  CHECK(layout.find_group(kRateScaleFactorGroup)->quantity == Quantity::rate_scale_factor);
  CHECK(layout.find_group(kCubicScaleFactorGroup)->quantity == Quantity::cubic_scale_factor);
  CHECK(is_imu_extra_group(kCrossCouplingGroup));
  CHECK_FALSE(is_imu_extra_group("gyro.bias"));

  const ImuExtraErrors e = every_term();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.size());
  imu_extra_to_state(layout, e, x);
  CHECK(x(p + 1) == e.gyro_scale_factor_asymmetry(1));
  CHECK(x(p + 5) == e.gyro_rate_scale_factor(2));
  CHECK(x(p + 6) == e.accel_cubic_scale_factor(0));
  CHECK(x(p + 12) == e.accel_cross_coupling(1, 2));
  const ImuExtraErrors back = imu_extra_from_state(layout, x, ImuExtraErrors{});
  CHECK(back.gyro_scale_factor_asymmetry == e.gyro_scale_factor_asymmetry);
  CHECK(back.gyro_rate_scale_factor == e.gyro_rate_scale_factor);
  CHECK(back.accel_cubic_scale_factor == e.accel_cubic_scale_factor);
  CHECK(back.accel_cross_coupling == e.accel_cross_coupling);
  // Terms not in the layout stay zero.
  CHECK(back.accel_lever_arm.isZero(0.0));
  CHECK(back.time_offset == 0.0);

  // F_np columns of the 15 states: phi rows -C J_omega, dv rows C J_f of Jacobian columns 19..33.
  ImuExtraJacobian J = ImuExtraJacobian::Zero();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int r = 0; r < 6; ++r) {
    for (int c = kAsymmetryColumn; c < kImuExtraTermCount; ++c) J(r, c) = n(rng);
  }
  const Matrix3 C = exp_so3(Vector3(0.3, -0.2, 1.0));
  ErrorDynamics F;
  F.F_np.setZero(6, layout.parameter_size());
  add_imu_extra_columns(layout, C, J, F);
  constexpr double kRoundOff = 1e-14;  // products of O(1) numbers
  const int q = layout.find_group(kScaleFactorAsymmetryGroup)->offset - layout.parameter_offset();
  CHECK((F.F_np.block(0, q, 3, 15) + C * J.block<3, 15>(0, kAsymmetryColumn)).norm() < kRoundOff);
  CHECK((F.F_np.block(3, q, 3, 15) - C * J.block<3, 15>(3, kAsymmetryColumn)).norm() < kRoundOff);
  CHECK(F.F_np.leftCols(q).isZero(0.0));
}
