#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>

#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kDeg;
}

TEST_CASE("normal gravity matches published WGS-84 values", "[earth]") {
  // WGS-84 (NIMA TR8350.2 table 3.4): gamma_e = 9.7803253359, gamma_p = 9.8321849378 m/s^2.
  constexpr double kPublishedTolerance = 1e-9;  // published to 10 digits
  CHECK(std::abs(normal_gravity(0.0, 0.0) - 9.7803253359) < kPublishedTolerance);
  CHECK(std::abs(normal_gravity(90.0 * kDeg, 0.0) - 9.8321849378) < kPublishedTolerance);
  // Free-air gradient ~ -3.086e-6 s^-2 (Groves 2013 section 2.4.7): 1 km lowers g by ~3.1 mm/s^2.
  const double dg = normal_gravity(45.0 * kDeg, 1000.0) - normal_gravity(45.0 * kDeg, 0.0);
  CHECK(dg == Approx(-3.086e-3).epsilon(0.005));
}

TEST_CASE("surveyed gravity overrides the normal-gravity model", "[earth]") {
  GravityModel model;
  model.surveyed_gravity = 9.80665;
  const EarthTerms e = earth_terms(model, Geodetic{45.0 * kDeg, 0.0, 150.0}, Vector3::Zero());
  CHECK(e.g_n.z() == -9.80665);
}

TEST_CASE("radii of curvature at the equator and the pole", "[earth]") {
  const EarthTerms eq = earth_terms({}, Geodetic{0.0, 0.0, 0.0}, Vector3::Zero());
  const double a = wgs84::kSemiMajorAxis;
  const double e2 = wgs84::kEccentricitySquared;
  CHECK(eq.R_N == Approx(a).epsilon(1e-15));
  CHECK(eq.R_M == Approx(a * (1 - e2)).epsilon(1e-15));
  const EarthTerms pole = earth_terms({}, Geodetic{90.0 * kDeg, 0.0, 0.0}, Vector3::Zero());
  // At the pole both radii equal a^2/b.
  const double b = wgs84::kSemiMinorAxis;
  CHECK(pole.R_N == Approx(a * a / b).epsilon(1e-12));
  CHECK(pole.R_M == Approx(a * a / b).epsilon(1e-12));
}

TEST_CASE("Earth rate and transport rate in ENU", "[earth]") {
  const double L = 45.75 * kDeg;
  const Vector3 v_n(10.0, -5.0, 0.0);
  const EarthTerms e = earth_terms({}, Geodetic{L, 0.0, 100.0}, v_n);
  CHECK(e.omega_ie_n.norm() == Approx(wgs84::kEarthRate).epsilon(1e-15));
  CHECK(e.omega_ie_n.x() == 0.0);
  CHECK(std::atan2(e.omega_ie_n.z(), e.omega_ie_n.y()) == Approx(L).epsilon(1e-14));
  // Moving north (v_N < 0 here: south) rotates n about -East; moving east about North and Up.
  CHECK(e.omega_en_n.x() == Approx(5.0 / e.R_M_h));
  CHECK(e.omega_en_n.y() == Approx(10.0 / e.R_N_h));
  CHECK(e.omega_en_n.z() == Approx(10.0 * std::tan(L) / e.R_N_h));
}

TEST_CASE("LatitudeSineCosine: angle addition within 2^-53 of the exact sine and cosine, no drift", "[earth]") {
  // Reference: long double sinl/cosl (64-bit mantissa, 2^11 more precise than double).
  // The anchor's libm values carry up to 2^-54 and the final sum 2^-54: 2^-53 bounds the error; the
  // test allows twice that.
  const double kTolerance = std::ldexp(1.0, -52);
  std::mt19937_64 random(8);
  std::uniform_real_distribution<double> latitude(-1.55, 1.55);
  std::uniform_real_distribution<double> offset(-LatitudeSineCosine::kMaxOffset, LatitudeSineCosine::kMaxOffset);
  double worst = 0.0;
  for (int k = 0; k < 100000; ++k) {
    LatitudeSineCosine sc;
    const double anchor = latitude(random);
    double s = 0.0;
    double c = 0.0;
    sc.at(anchor, s, c);
    const bool exact_at_anchor = s == std::sin(anchor) && c == std::cos(anchor);
    REQUIRE(exact_at_anchor);
    const double L = anchor + offset(random);
    sc.at(L, s, c);
    worst = std::max({worst, static_cast<double>(std::fabs(s - std::sin(static_cast<long double>(L)))),
                      static_cast<double>(std::fabs(c - std::cos(static_cast<long double>(L))))});
  }
  CHECK(worst <= kTolerance);
  // A slow drift (10^6 steps of 1.5e-9 rad plus a Schuler-like swing of 1.3e-10 rad a step: 15 anchors)
  // stays within the bound: the error does not accumulate.
  LatitudeSineCosine sc;
  double L = 0.7985;
  double drift_worst = 0.0;
  for (int k = 0; k < 1000000; ++k) {
    L += 1.5e-9 + 1.3e-10 * std::sin(1e-5 * k);
    double s = 0.0;
    double c = 0.0;
    sc.at(L, s, c);
    drift_worst = std::max({drift_worst, static_cast<double>(std::fabs(s - std::sin(static_cast<long double>(L)))),
                            static_cast<double>(std::fabs(c - std::cos(static_cast<long double>(L))))});
  }
  CHECK(drift_worst <= kTolerance);
  CHECK(std::abs(L - 0.7985) > 10.0 * LatitudeSineCosine::kMaxOffset);  // several anchors were used
  // Beyond kMaxOffset a latitude becomes the anchor: exact libm values again; reset() forgets the anchor.
  double s = 0.0;
  double c = 0.0;
  sc.at(L + 2.0 * LatitudeSineCosine::kMaxOffset, s, c);
  CHECK(s == std::sin(L + 2.0 * LatitudeSineCosine::kMaxOffset));
  sc.reset();
  sc.at(0.3, s, c);
  CHECK((s == std::sin(0.3) && c == std::cos(0.3)));
}

TEST_CASE("earth_terms with given sin/cos is earth_terms", "[earth]") {
  const Geodetic position{45.75 * kDeg, 0.1, 120.0};
  const Vector3 v_n(0.3, -0.2, 0.01);
  const EarthTerms a = earth_terms({}, position, v_n);
  const EarthTerms b = earth_terms({}, position, v_n, std::sin(position.latitude), std::cos(position.latitude));
  CHECK(std::memcmp(&a, &b, sizeof a) == 0);
}
