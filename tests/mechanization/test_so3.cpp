#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "sinscal/mechanization/so3.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
// Round-off level for O(1) rotation matrices and vectors.
constexpr double kRoundOff = 1e-14;
// Near pi the axis comes from a square root of (1 - cos t) ~ 2: still round-off, but a few ulps more.
constexpr double kNearPiTolerance = 1e-12;
using sinscal::units::kPi;

Vector3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vector3(n(rng), n(rng), n(rng)).normalized();
}
}  // namespace

TEST_CASE("skew and vee are inverse and skew(a) b = a x b", "[so3]") {
  const Vector3 a(0.3, -1.2, 2.5);
  const Vector3 b(-0.7, 0.4, 1.1);
  CHECK((skew(a) * b - a.cross(b)).norm() < kRoundOff);
  CHECK((vee(skew(a)) - a).norm() < kRoundOff);
}

TEST_CASE("exp_so3 is a proper rotation and agrees with Eigen::AngleAxis", "[so3]") {
  std::mt19937_64 rng(42);
  for (const double angle : {0.0, 1e-8, 1e-5, 0.1, 1.0, 3.0, kPi - 1e-6}) {
    const Vector3 u = random_unit(rng);
    const Matrix3 C = exp_so3(angle * u);
    const Matrix3 C_ref = Eigen::AngleAxisd(angle, u).toRotationMatrix();
    CHECK((C - C_ref).norm() < kRoundOff);
    CHECK((C * C.transpose() - Matrix3::Identity()).norm() < kRoundOff);
    CHECK(std::abs(C.determinant() - 1.0) < kRoundOff);
  }
}

TEST_CASE("log_so3 inverts exp_so3 at 0, 1e-8, 1e-5 rad, large angles and near pi", "[so3]") {
  std::mt19937_64 rng(7);
  for (const double angle : {0.0, 1e-8, 1e-5, 0.5, 1.5, 2.5, 3.0, kPi - 1e-4, kPi - 1e-8}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Vector3 phi = angle * random_unit(rng);
      const Vector3 back = log_so3(exp_so3(phi));
      const double tolerance = angle > 3.0 ? kNearPiTolerance * 1e4 : kRoundOff;
      INFO("angle " << angle << " back " << back.transpose() << " phi " << phi.transpose());
      CHECK((back - phi).norm() < tolerance * std::max(1.0, angle));
    }
  }
  // Relative accuracy at tiny angles (the series branch must not lose digits).
  const Vector3 tiny(1e-8, -2e-8, 3e-9);
  CHECK((log_so3(exp_so3(tiny)) - tiny).norm() < 1e-22);
}

TEST_CASE("log_so3 at exactly pi returns a rotation vector of length pi that reproduces C", "[so3]") {
  const Vector3 u = Vector3(1.0, 2.0, -2.0).normalized();
  const Matrix3 C = Eigen::AngleAxisd(kPi, u).toRotationMatrix();
  const Vector3 phi = log_so3(C);
  CHECK(std::abs(phi.norm() - kPi) < kNearPiTolerance);
  CHECK((exp_so3(phi) - C).norm() < kNearPiTolerance);
}

TEST_CASE("quaternion exp/log round trip and match the DCM exp", "[so3]") {
  std::mt19937_64 rng(3);
  for (const double angle : {0.0, 1e-8, 1e-5, 0.2, 2.0, kPi - 1e-6}) {
    const Vector3 phi = angle * random_unit(rng);
    const Quaternion q = quat_exp(phi);
    CHECK(std::abs(q.norm() - 1.0) < kRoundOff);
    CHECK((q.toRotationMatrix() - exp_so3(phi)).norm() < kRoundOff);
    CHECK((quat_log(q) - phi).norm() < 1e-9 * std::max(1.0, angle) + kRoundOff);
  }
  const Vector3 tiny(1e-8, 2e-8, -1e-8);
  CHECK((quat_log(quat_exp(tiny)) - tiny).norm() < 1e-22);
}

TEST_CASE("right Jacobian matches central differences", "[so3]") {
  // Central differences with step h have truncation error ~h^2 and round-off ~eps/h.
  constexpr double kStep = 1e-6;
  constexpr double kJacobianTolerance = 1e-8;
  for (const Vector3& phi : {Vector3(0, 0, 0), Vector3(1e-8, 0, 0), Vector3(0.3, -0.2, 0.9)}) {
    const Matrix3 J = right_jacobian_so3(phi);
    Matrix3 J_fd;
    for (int k = 0; k < 3; ++k) {
      const Vector3 d = Vector3::Unit(k) * kStep;
      const Matrix3 C0 = exp_so3(phi).transpose();
      J_fd.col(k) = (log_so3(C0 * exp_so3(phi + d)) - log_so3(C0 * exp_so3(phi - d))) / (2 * kStep);
    }
    CHECK((J - J_fd).norm() < kJacobianTolerance);
  }
}

TEST_CASE("orthonormalize returns the nearest proper rotation", "[so3]") {
  const Matrix3 C = exp_so3(Vector3(0.1, 0.2, 0.3));
  Matrix3 perturbed = C;
  perturbed(0, 1) += 1e-6;
  const Matrix3 R = orthonormalize(perturbed);
  CHECK((R * R.transpose() - Matrix3::Identity()).norm() < kRoundOff);
  CHECK(std::abs(R.determinant() - 1.0) < kRoundOff);
  CHECK((R - C).norm() < 1e-6);
}
