#include <catch2/catch.hpp>
#include <random>

#include "sinscal/filter/kalman.hpp"

using namespace sinscal;

namespace {
Eigen::MatrixXd random_spd(int n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd L(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) L(i, j) = g(rng);
  return L * L.transpose() + Eigen::MatrixXd::Identity(n, n);
}
// Structured and dense algebra of O(1) matrices of size ~20 agree to round-off.
constexpr double kRoundOff = 1e-11;
}  // namespace

TEST_CASE("structured predict equals the dense Phi P Phi^T + Q", "[kalman]") {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 18;
  const int np = n - 6;
  const Eigen::MatrixXd P0 = random_spd(n, rng);
  Matrix6 A;
  NavParamMatrix B(6, np);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) A(i, j) = g(rng);
    for (int j = 0; j < np; ++j) B(i, j) = g(rng);
  }
  const Eigen::MatrixXd Q6 = random_spd(6, rng);
  const Matrix6 Qnav = Q6;
  Eigen::VectorXd qp(np);
  for (int i = 0; i < np; ++i) qp(i) = std::abs(g(rng));
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) x0(i) = g(rng);

  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(n, n);
  Phi.topLeftCorner(6, 6) = A;
  Phi.topRightCorner(6, np) = B;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  Q.topLeftCorner(6, 6) = Qnav;
  Q.diagonal().tail(np) += qp;
  const Eigen::MatrixXd P_expected = Phi * P0 * Phi.transpose() + Q;

  ErrorStateKalman kf(n);
  kf.set_covariance(P0);
  // Give the filter a non-zero state through an exact update-free path: predict acts on x too.
  kf.predict(A, B, Qnav, qp);
  CHECK((kf.P() - P_expected).norm() < kRoundOff * P_expected.norm());
}

TEST_CASE("Joseph update equals the textbook update for the optimal gain", "[kalman]") {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 12;
  const Eigen::MatrixXd P0 = random_spd(n, rng);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(4, n);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < n; ++j) H(i, j) = g(rng);
  const Eigen::MatrixXd R = random_spd(4, rng);
  Eigen::VectorXd r(4);
  r << 0.3, -0.1, 0.7, 0.2;

  const Eigen::MatrixXd S = H * P0 * H.transpose() + R;
  const Eigen::MatrixXd K = P0 * H.transpose() * S.ldlt().solve(Eigen::MatrixXd::Identity(4, 4));
  const Eigen::MatrixXd P_expected = P0 - K * H * P0;
  const Eigen::VectorXd x_expected = K * r;

  ErrorStateKalman kf(n);
  kf.set_covariance(P0);
  const UpdateResult u = kf.update(H, r, R, 0.0);
  CHECK(u.accepted);
  CHECK(u.nis == Approx(r.dot(S.ldlt().solve(r))).epsilon(1e-12));
  CHECK((kf.x() - x_expected).norm() < kRoundOff);
  CHECK((kf.P() - P_expected).norm() < kRoundOff * P0.norm());
  CHECK((kf.P() - kf.P().transpose()).norm() == 0.0);
  CHECK(kf.health().positive_definite);
}

TEST_CASE("the chi-square gate rejects an outlier and leaves the filter untouched", "[kalman]") {
  const int n = 8;
  ErrorStateKalman kf(n);
  kf.set_covariance(Eigen::MatrixXd::Identity(n, n));
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(1, n);
  H(0, 0) = 1.0;
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  Eigen::VectorXd outlier(1);
  outlier << 100.0;  // NIS = 100^2 / 2 = 5000, far beyond any sensible gate
  const UpdateResult u = kf.update(H, outlier, R, 30.0);
  CHECK_FALSE(u.accepted);
  CHECK(kf.P() == Eigen::MatrixXd::Identity(n, n));
  CHECK(kf.x().isZero());
}

TEST_CASE("a covariance with a negative eigenvalue is reported unhealthy", "[kalman]") {
  ErrorStateKalman kf(7);
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(7, 7);
  P(0, 1) = P(1, 0) = 2.0;  // eigenvalues 3 and -1
  kf.set_covariance(P);
  CHECK_FALSE(kf.health().positive_definite);
  CHECK_THROWS_AS(kf.require_healthy("test"), FilterDivergence);
}

TEST_CASE("the selection update equals the general Joseph update", "[kalman]") {
  std::mt19937_64 rng(4);
  const int n = 30;
  const Eigen::MatrixXd P0 = random_spd(n, rng);
  for (const int offset : {0, 3, 12}) {
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, n);
    H.block<3, 3>(0, offset).setIdentity();
    const Matrix3 R = Matrix3::Identity() * 0.3 + Matrix3::Constant(0.05);
    const Vector3 r(0.2, -0.4, 0.1);
    ErrorStateKalman general(n);
    ErrorStateKalman selected(n);
    general.set_covariance(P0);
    selected.set_covariance(P0);
    const Eigen::MatrixXd R_dyn = R;
    const Eigen::VectorXd r_dyn = r;
    const UpdateResult a = general.update(H, r_dyn, R_dyn, 0.0);
    const UpdateResult b = selected.update_selected(offset, r, R, 0.0);
    CHECK(a.nis == Approx(b.nis).epsilon(1e-12));
    CHECK((general.P() - selected.P()).norm() < kRoundOff * P0.norm());
    CHECK((general.x() - selected.x()).norm() < kRoundOff);
    CHECK((selected.P() - selected.P().transpose()).norm() == 0.0);
  }
}

TEST_CASE("an epoch's selection updates and predict read P's lower triangle: the bits of a mirrored P", "[kalman]") {
  // The updates leave P's upper triangle stale (its elements before the update) and predict reads
  // the lower one; the same steps with P read whole (P() mirrors it) in between must agree bit for
  // bit, and with the general update (which reads P whole) to round-off.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 30;
  const int np = n - 6;
  const Eigen::MatrixXd P0 = random_spd(n, rng);
  Matrix6 A = Matrix6::Identity();
  NavParamMatrix B(6, np);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) A(i, j) += 0.1 * g(rng);
    for (int j = 0; j < np; ++j) B(i, j) = 0.1 * g(rng);
  }
  const Matrix6 Qnav = Matrix6::Identity() * 0.01;
  const Eigen::VectorXd qp = Eigen::VectorXd::Constant(np, 1e-4);
  const Matrix3 R = Matrix3::Identity() * 0.3;
  const Vector3 r(0.2, -0.4, 0.1);
  ErrorStateKalman lower(n);
  ErrorStateKalman whole(n);
  ErrorStateKalman general(n);
  lower.set_covariance(P0);
  whole.set_covariance(P0);
  general.set_covariance(P0);
  for (int epoch = 0; epoch < 3; ++epoch) {
    for (const int offset : {3, 0}) {
      lower.update_selected(offset, r, R, 0.0);
      whole.update_selected(offset, r, R, 0.0);
      (void)whole.P();
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, n);
      H.block<3, 3>(0, offset).setIdentity();
      general.update(H, Eigen::VectorXd(r), Eigen::MatrixXd(R), 0.0);
    }
    lower.predict(A, B, Qnav, qp);
    whole.predict(A, B, Qnav, qp);
    (void)whole.P();
    general.predict(A, B, Qnav, qp);
  }
  CHECK((lower.P().array() == whole.P().array()).all());
  CHECK((lower.x().array() == whole.x().array()).all());
  CHECK((lower.P() - general.P()).norm() < kRoundOff * P0.norm());
  CHECK((lower.P() - lower.P().transpose()).norm() == 0.0);
}

TEST_CASE("the selection update with a second block equals the general Joseph update", "[kalman][table_lever_arm]") {
  std::mt19937_64 rng(5);
  const int n = 33;
  const Eigen::MatrixXd P0 = random_spd(n, rng);
  Matrix3 H_block;
  H_block << 0.3, -1.2, 0.4, 0.8, 0.1, -0.5, -0.2, 0.7, 0.9;
  for (const int block_offset : {30, 12}) {
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, n);
    H.block<3, 3>(0, 3).setIdentity();
    H.block<3, 3>(0, block_offset) = H_block;
    const Matrix3 R = Matrix3::Identity() * 0.3 + Matrix3::Constant(0.05);
    const Vector3 r(0.2, -0.4, 0.1);
    ErrorStateKalman general(n);
    ErrorStateKalman selected(n);
    general.set_covariance(P0);
    selected.set_covariance(P0);
    // A non-zero prior state: the innovation is r - H x.
    const UpdateResult a0 = general.update(H, r, R, 0.0);
    const UpdateResult b0 = selected.update_selected_with_block(3, block_offset, H_block, r, R, 0.0);
    const Eigen::MatrixXd R_dyn = R;
    const Eigen::VectorXd r_dyn = Vector3(-0.1, 0.3, 0.25);
    const UpdateResult a = general.update(H, r_dyn, R_dyn, 0.0);
    const UpdateResult b = selected.update_selected_with_block(3, block_offset, H_block, Vector3(-0.1, 0.3, 0.25), R, 0.0);
    CHECK(a0.nis == Approx(b0.nis).epsilon(1e-12));
    CHECK(a.nis == Approx(b.nis).epsilon(1e-10));
    CHECK((general.P() - selected.P()).norm() < kRoundOff * P0.norm());
    CHECK((general.x() - selected.x()).norm() < kRoundOff);
    CHECK((selected.P() - selected.P().transpose()).norm() == 0.0);
  }
}

TEST_CASE("the selected updates' wide (AVX2) and narrow (SSE2) Joseph triangles give the same bits", "[kalman]") {
  const bool wide_by_default = wide_kernels();
  if (!use_wide_kernels(true)) {
    WARN("no AVX2 on this CPU (or not an x86-64 build): the narrow kernels only");
    return;
  }
  std::mt19937_64 rng(7);
  // Sizes with every remainder of four and two rows, and both parities of the columns.
  for (const int n : {9, 10, 11, 12, 31, 33}) {
    const Eigen::MatrixXd P0 = random_spd(n, rng);
    const Vector3 r(0.3, -0.1, 0.7);
    const Matrix3 R = random_spd(3, rng);
    Eigen::MatrixXd P[2];
    Eigen::VectorXd x[2];
    for (const bool wide : {false, true}) {
      REQUIRE(use_wide_kernels(wide) == wide);
      ErrorStateKalman kf(n);
      kf.set_covariance(P0);
      // Several updates in a row (the second reads the first's triangle), at odd and even offsets.
      for (const int offset : {0, 3, n - 3, 1}) REQUIRE(kf.update_selected(offset, r, R, 0.0).accepted);
      P[wide] = kf.P();
      x[wide] = kf.x();
    }
    INFO("n = " << n);
    CHECK(P[0] == P[1]);  // bit for bit, not to round-off
    CHECK(x[0] == x[1]);
  }
  use_wide_kernels(wide_by_default);
}
