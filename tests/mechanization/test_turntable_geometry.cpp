#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "sinscal/mechanization/turntable_geometry.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kPi;
using sinscal::units::kDeg;
// Round trips through a few rotations, atan2 and acos: a few ulps of pi.
constexpr double kRoundOff = 1e-12;  // [rad]
// 1e-6 rad from the lock the outer/inner split is conditioned by 1 / sin(1e-6): eps * 1e6 ~ 2e-10 rad on the angles.
constexpr double kNearLockAngle = 1e-8;  // [rad]

double attitude_difference(const Matrix3& A, const Matrix3& B) { return log_so3(A * B.transpose()).norm(); }

std::vector<TurntableGeometry> geometries() {
  std::vector<TurntableGeometry> list;
  list.push_back(TurntableGeometry{});  // z-x-y, no offsets
  TurntableGeometry g;
  g.outer = {2, 1.0};
  g.middle = {1, -1.0};
  g.inner = {0, 1.0};
  g.zero_offset = Vector3(0.3, -0.02, 1.1);
  g.azimuth = 12.5 * kDeg;
  g.level_x = 20e-6;
  g.level_y = -35e-6;
  list.push_back(g);
  TurntableGeometry euler;  // proper Euler z-x-z
  euler.outer = {2, 1.0};
  euler.middle = {0, 1.0};
  euler.inner = {2, -1.0};
  euler.zero_offset = Vector3(-0.5, 0.0, 0.25);
  list.push_back(euler);
  return list;
}
}  // namespace

TEST_CASE("gimbal angles: known orientations of the default z-x-y table", "[turntable_geometry]") {
  const TurntableGeometry g;
  // All zero: b = n.
  CHECK(attitude_difference(gimbal_to_C_n_b(g, GimbalAngles::Zero()), Matrix3::Identity()) < kRoundOff);
  // Outer +90 deg about up: the body x (right) axis points north.
  const Matrix3 C_outer = gimbal_to_C_n_b(g, GimbalAngles(90 * kDeg, 0, 0));
  CHECK((C_outer * Vector3::UnitX() - Vector3::UnitY()).norm() < kRoundOff);
  // Middle +90 deg about x: the body y (forward) axis points up.
  const Matrix3 C_middle = gimbal_to_C_n_b(g, GimbalAngles(0, 90 * kDeg, 0));
  CHECK((C_middle * Vector3::UnitY() - Vector3::UnitZ()).norm() < kRoundOff);
  // Inner +90 deg about y: the body z (up) axis points east.
  const Matrix3 C_inner = gimbal_to_C_n_b(g, GimbalAngles(0, 0, 90 * kDeg));
  CHECK((C_inner * Vector3::UnitZ() - Vector3::UnitX()).norm() < kRoundOff);
  // Azimuth 30 deg: the base's y axis points 30 deg east of north.
  TurntableGeometry turned;
  turned.azimuth = 30 * kDeg;
  const Matrix3 C_base = gimbal_to_C_n_b(turned, GimbalAngles::Zero());
  CHECK((C_base * Vector3::UnitY() - Vector3(0.5, std::sqrt(3.0) / 2.0, 0.0)).norm() < kRoundOff);
  // Level about east by 1e-4 rad: the base's up axis tilts towards south, by exactly that angle.
  TurntableGeometry tilted;
  tilted.level_x = 1e-4;
  const Vector3 up = gimbal_to_C_n_b(tilted, GimbalAngles::Zero()) * Vector3::UnitZ();
  CHECK(std::abs(std::acos(up.z()) - 1e-4) < kRoundOff);
  CHECK(up.y() < 0.0);
}

TEST_CASE("gimbal angles: zero offsets shift the readings and nothing else", "[turntable_geometry]") {
  TurntableGeometry g;
  g.zero_offset = Vector3(0.1, -0.2, 0.3);
  const GimbalAngles physical(0.4, 0.5, -0.6);
  CHECK(attitude_difference(gimbal_to_C_n_b(g, physical + g.zero_offset), gimbal_to_C_n_b(TurntableGeometry{}, physical)) <
        kRoundOff);
  // At the physical zero the reading is the offset.
  const GimbalSolution zero = C_n_b_to_gimbal(g, Matrix3::Identity());
  CHECK((zero.angles - g.zero_offset).norm() < kRoundOff);
}

TEST_CASE("gimbal angles: attitude -> angles -> attitude round trip, random attitudes, three geometries",
          "[turntable_geometry]") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> uniform(-kPi, kPi);
  double worst = 0.0;
  for (const TurntableGeometry& g : geometries()) {
    validate(g);
    for (int k = 0; k < 500; ++k) {
      const Matrix3 C = exp_so3(Vector3(uniform(rng), uniform(rng), uniform(rng)) * 0.999);
      const GimbalSolution s = C_n_b_to_gimbal(g, C);
      worst = std::max(worst, attitude_difference(gimbal_to_C_n_b(g, s.angles), C));
      // Angles -> attitude -> angles with the angles as the hint: the same angles, the middle one at
      // least 0.2 rad from a lock (at alpha2 = lambda or lambda + pi, turntable_geometry.hpp).
      const Vector3 a1 = g.outer.vector();
      const Vector3 a2 = g.middle.vector();
      const Vector3 a3 = g.inner.vector();
      const double lambda = std::atan2(a1.dot(a2.cross(a3)), a1.dot(a3));
      const double alpha2 = lambda + 0.2 + (kPi - 0.4) * (uniform(rng) + kPi) / (2.0 * kPi);
      const GimbalAngles angles(uniform(rng), std::remainder(alpha2, 2.0 * kPi) + g.zero_offset(1), uniform(rng));
      const GimbalSolution back = C_n_b_to_gimbal(g, gimbal_to_C_n_b(g, angles), angles);
      CHECK((back.angles - angles).norm() < kRoundOff);
    }
  }
  CHECK(worst < kRoundOff);
}

TEST_CASE("gimbal angles: gimbal lock keeps the attitude exact and the hint's inner angle", "[turntable_geometry]") {
  const TurntableGeometry g;  // z-x-y: the outer (z) and inner (y) axes align at middle = +-90 deg
  for (const double middle : {90 * kDeg, -90 * kDeg}) {
    const GimbalAngles angles(0.7, middle, -0.4);
    const Matrix3 C = gimbal_to_C_n_b(g, angles);
    const GimbalSolution plain = C_n_b_to_gimbal(g, C);
    CHECK(plain.gimbal_lock);
    CHECK(attitude_difference(gimbal_to_C_n_b(g, plain.angles), C) < kRoundOff);
    const GimbalSolution hinted = C_n_b_to_gimbal(g, C, angles);
    CHECK(hinted.gimbal_lock);
    CHECK((hinted.angles - angles).norm() < kRoundOff);
    // Just off the lock: no lock, attitude exact, angles close to the truth.
    const GimbalAngles near(0.7, middle + 1e-6, -0.4);
    const Matrix3 C_near = gimbal_to_C_n_b(g, near);
    const GimbalSolution off = C_n_b_to_gimbal(g, C_near, near);
    CHECK_FALSE(off.gimbal_lock);
    CHECK(attitude_difference(gimbal_to_C_n_b(g, off.angles), C_near) < kRoundOff);
    CHECK((off.angles - near).norm() < kNearLockAngle);
  }
}

TEST_CASE("gimbal angles: a hint unwraps the angles into a continuous record", "[turntable_geometry]") {
  const TurntableGeometry g;
  const GimbalAngles hint(3.1, 0.2, -3.1);
  const GimbalAngles angles(3.2, 0.2, -3.2);  // past +-pi
  const GimbalSolution s = C_n_b_to_gimbal(g, gimbal_to_C_n_b(g, angles), hint);
  CHECK((s.angles - angles).norm() < kRoundOff);
}

TEST_CASE("turntable geometry validation", "[turntable_geometry]") {
  TurntableGeometry g;
  g.middle = {2, 1.0};  // parallel to the outer axis
  CHECK_THROWS_AS(validate(g), std::invalid_argument);
  TurntableGeometry h;
  h.azimuth = std::nan("");
  CHECK_THROWS_AS(validate(h), std::invalid_argument);
}
