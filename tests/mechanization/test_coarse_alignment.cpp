#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "sinscal/mechanization/coarse_alignment.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kPi;
using sinscal::units::kDeg;
// Exact inputs: the TRIAD reproduces the attitude to the round-off of a few normalisations.
constexpr double kExactAttitude = 1e-12;  // [rad]
// The first-order heading error b_E / (Omega cos L): its second-order remainder is (b_E / Omega)^2 ~ 1e-4 relative here.
constexpr double kFirstOrderRelative = 1e-2;

EarthTerms site(double latitude_deg) {
  return earth_terms(GravityModel{}, Geodetic{latitude_deg * kDeg, 126.63 * kDeg, 150.0}, Vector3::Zero());
}
}  // namespace

TEST_CASE("coarse alignment recovers the attitude from exact gravity and Earth rate", "[coarse_alignment]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  for (const double latitude : {-60.0, 0.0, 45.75, 80.0}) {
    const EarthTerms earth = site(latitude);
    for (int k = 0; k < 20; ++k) {
      const Vector3 phi(3.0 * normal(rng), 3.0 * normal(rng), 3.0 * normal(rng));
      const Matrix3 C_n_b = exp_so3(phi.norm() > kPi ? phi * (3.0 / phi.norm()) : phi);
      const Vector3 f_ib_b = C_n_b.transpose() * (-earth.g_n);
      const Vector3 omega_ib_b = C_n_b.transpose() * earth.omega_ie_n;
      const Matrix3 C = coarse_alignment(f_ib_b, omega_ib_b, earth);
      CHECK(log_so3(C * C_n_b.transpose()).norm() < kExactAttitude);
    }
  }
}

TEST_CASE("coarse alignment: a gyro bias east gives the heading error b_E / (Omega cos L), a tilt none",
          "[coarse_alignment]") {
  const EarthTerms earth = site(45.75);
  const Matrix3 C_n_b = exp_so3(Vector3(0.1, -0.2, 1.0));
  const double b_east = 1e-3 * wgs84::kEarthRate;  // 0.015 deg/h
  const Vector3 omega_ib_b = C_n_b.transpose() * (earth.omega_ie_n + Vector3(b_east, 0.0, 0.0));
  const Vector3 f_ib_b = C_n_b.transpose() * (-earth.g_n);
  const Matrix3 C = coarse_alignment(f_ib_b, omega_ib_b, earth);
  // C_est = (I - [phi x]) C_true: phi = -vee(log(C_est C_true^T)).
  const Vector3 phi = -log_so3(C * C_n_b.transpose());
  const double expected = b_east / (wgs84::kEarthRate * earth.cos_lat);
  CHECK(std::abs(std::abs(phi.z()) - expected) < kFirstOrderRelative * expected);
  CHECK(std::abs(phi.x()) < kExactAttitude);  // the level comes from f alone
  CHECK(std::abs(phi.y()) < kExactAttitude);
}

TEST_CASE("coarse alignment is undefined at a pole and without signal", "[coarse_alignment]") {
  const EarthTerms pole = site(90.0);
  CHECK_THROWS_AS(coarse_alignment(-pole.g_n, pole.omega_ie_n, pole), std::invalid_argument);
  const EarthTerms earth = site(45.0);
  CHECK_THROWS_AS(coarse_alignment(Vector3::Zero(), earth.omega_ie_n, earth), std::invalid_argument);
  CHECK_THROWS_AS(coarse_alignment(-earth.g_n, Vector3::Zero(), earth), std::invalid_argument);
}
