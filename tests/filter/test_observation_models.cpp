// The replay's observation models (H blocks, residual, R) against the general dense Kalman update,
// and the Gate's lock-out guard and counters.
#include <catch2/catch.hpp>
#include <random>

#include "sinscal/filter/observation_models.hpp"
#include "sinscal/filter/table_lever_arm.hpp"

using namespace sinscal;

namespace {
// The selection-form update and the dense update of O(1) matrices of size ~30 agree to round-off.
constexpr double kRoundOff = 1e-11;
// chi2_3 quantile at 0.99999: the root of erf(sqrt(x/2)) - sqrt(2x/pi) exp(-x/2) = 0.99999 (the
// closed-form chi-square CDF for 3 dof, solved by bisection).
constexpr double kChi2Gate99999 = 25.901749745657;

Eigen::MatrixXd random_spd(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd L(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) L(i, j) = g(rng);
  return L * L.transpose() + Eigen::MatrixXd::Identity(n, n);
}

// The observation's dense H (R^-1/2 H times sigma).
Eigen::MatrixXd dense_H(const Observation3& o, int n) { return o.whitened_H(n) * o.sigma; }

void check_against_dense(const Observation3& o, int n, std::mt19937_64& rng) {
  const Eigen::MatrixXd P0 = random_spd(n, rng);
  ErrorStateKalman selected(n);
  ErrorStateKalman dense(n);
  selected.set_covariance(P0);
  dense.set_covariance(P0);
  const UpdateResult a = apply_observation(selected, o, 0.0);
  const UpdateResult b = dense.update(dense_H(o, n), o.residual, o.R(), 0.0);
  CHECK(a.accepted);
  CHECK(b.accepted);
  CHECK(a.nis == Approx(b.nis).epsilon(kRoundOff));
  CHECK((selected.P() - dense.P()).cwiseAbs().maxCoeff() < kRoundOff * P0.cwiseAbs().maxCoeff());
  CHECK((selected.x() - dense.x()).cwiseAbs().maxCoeff() < kRoundOff * (1.0 + dense.x().cwiseAbs().maxCoeff()));
}
}  // namespace

TEST_CASE("observation models: H blocks, residuals and R as the dense update sees them", "[filter][observation]") {
  std::mt19937_64 rng(3);
  StateLayout layout(InstallationModel::full);
  add_table_lever_arm_group(layout, 0.1, Vector3(0.05, -0.08, 0.12));
  const int n = layout.size();
  const Matrix3 C_n_b = exp_so3(Vector3(0.3, -0.2, 1.1));
  const Vector3 omega_nb_b(0.2, -0.4, 0.6);
  const Vector3 r(0.05, -0.08, 0.12);
  const Vector3 v_n(1e-3, -2e-3, 5e-4);

  SECTION("zero velocity: H = [0 I 0], r = v_n, R = sigma^2 I") {
    const Observation3 o = zero_velocity_observation(v_n, 1e-4);
    const Eigen::MatrixXd H = dense_H(o, n);
    CHECK(H.middleCols<3>(NavIdx::dv).isIdentity(kRoundOff));
    CHECK(H.cwiseAbs().sum() == Approx(3.0));
    CHECK(o.residual == v_n);
    CHECK(o.R() == Matrix3::Identity() * 1e-8);
    check_against_dense(o, n, rng);
  }
  SECTION("zero velocity with an estimated table lever arm: the block -J_v_r at the group") {
    const StateGroup* group = layout.find_group(kTableLeverArmGroup);
    const Observation3 o = table_zero_velocity_observation(v_n, C_n_b, omega_nb_b, r, group, 1e-4);
    const Eigen::MatrixXd H = dense_H(o, n);
    CHECK(H.middleCols<3>(NavIdx::dv).isIdentity(kRoundOff));
    CHECK((H.middleCols<3>(group->offset) + table_lever_arm_jacobian(C_n_b, omega_nb_b)).norm() < kRoundOff);
    CHECK((o.residual - (v_n - C_n_b * omega_nb_b.cross(r))).norm() < kRoundOff);
    check_against_dense(o, n, rng);
  }
  SECTION("zero velocity with a known table lever arm: no second block") {
    const Observation3 o = table_zero_velocity_observation(v_n, C_n_b, omega_nb_b, r, nullptr, 1e-4);
    CHECK(o.block_offset < 0);
    CHECK((o.residual - (v_n - C_n_b * omega_nb_b.cross(r))).norm() < kRoundOff);
  }
  SECTION("reference attitude: H = [I 0 0], r = vee(log(C_ref C_est^T))") {
    const Vector3 phi(2e-5, -1e-5, 3e-5);
    // C_est = exp(-[phi x]) C_ref: C_ref C_est^T = exp([phi x]), whose log is phi exactly.
    const Matrix3 C_est = exp_so3(-phi) * C_n_b;
    const Observation3 o = reference_attitude_observation(C_n_b, C_est, 1e-5);
    CHECK(dense_H(o, n).middleCols<3>(NavIdx::att).isIdentity(kRoundOff));
    CHECK((o.residual - phi).norm() < kRoundOff * phi.norm());
    check_against_dense(o, n, rng);
  }
}

TEST_CASE("gate: rejections, the lock-out guard and the counters", "[filter][observation]") {
  const int max_consecutive = 3;
  Gate gate(0.99999, max_consecutive);
  CHECK(gate.threshold() == Approx(kChi2Gate99999).epsilon(1e-10));
  UpdateResult rejected;
  rejected.accepted = false;
  rejected.nis = 100.0;
  for (int k = 0; k < max_consecutive; ++k) {
    CHECK(gate.threshold() > 0.0);
    gate.record(rejected);
  }
  // Locked out: the next update is applied regardless and counted as forced.
  CHECK(gate.threshold() == 0.0);
  UpdateResult forced;
  forced.accepted = true;
  forced.nis = 120.0;
  gate.record(forced);
  CHECK(gate.threshold() > 0.0);
  UpdateResult normal;
  normal.accepted = true;
  normal.nis = 3.0;
  gate.record(normal);
  CHECK(gate.rejected() == 3);
  CHECK(gate.accepted() == 2);
  CHECK(gate.forced() == 1);
  CHECK(gate.max_forced_nis() == Approx(40.0));
  CHECK(gate.nis_mean() == Approx((40.0 + 1.0) / 2.0));
  gate.reset();
  CHECK(gate.accepted() == 0);
  CHECK(gate.nis_mean() == 0.0);
  CHECK(Gate(0.0, max_consecutive).threshold() == 0.0);
}
