// WGS-84 Earth model and the per-step Earth terms of the navigation equations in n = ENU.
// All quantities SI. Computed once per step by earth_terms() and passed around by const&.
#pragma once

#include <optional>

#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

namespace wgs84 {
constexpr double kSemiMajorAxis = 6378137.0;               // a [m]
constexpr double kFlattening = 1.0 / 298.257223563;        // f [-]
constexpr double kEarthRate = 7.2921151467e-5;             // omega_ie [rad/s]
constexpr double kGM = 3.986004418e14;                     // [m^3/s^2]
constexpr double kEccentricitySquared = kFlattening * (2.0 - kFlattening);  // e^2
constexpr double kSemiMinorAxis = kSemiMajorAxis * (1.0 - kFlattening);     // b [m]
constexpr double kGravityEquator = 9.7803253359;           // Somigliana gamma_e [m/s^2]
constexpr double kSomiglianaK = 0.00193185265241;          // k = b gamma_p / (a gamma_e) - 1
}  // namespace wgs84

/// Geodetic position of the site or of the navigation solution.
struct Geodetic {
  double latitude = 0.0;   // [rad]
  double longitude = 0.0;  // [rad]
  double height = 0.0;     // ellipsoidal height [m]
};

/// Gravity model choice: normal gravity, or a surveyed local value that replaces it.
struct GravityModel {
  std::optional<double> surveyed_gravity;  // [m/s^2] magnitude, along -up; empty: Somigliana
};

/// The Earth terms of one navigation step, in n = ENU.
struct EarthTerms {
  double sin_lat = 0.0;
  double cos_lat = 1.0;
  double tan_lat = 0.0;
  double R_M = wgs84::kSemiMajorAxis;   // meridian radius of curvature [m]
  double R_N = wgs84::kSemiMajorAxis;   // prime-vertical radius of curvature [m]
  double R_M_h = wgs84::kSemiMajorAxis; // R_M + h [m]
  double R_N_h = wgs84::kSemiMajorAxis; // R_N + h [m]
  Vector3 omega_ie_n = Vector3::Zero(); // Earth rate in n [rad/s]
  Vector3 omega_en_n = Vector3::Zero(); // transport rate in n [rad/s]
  Vector3 omega_in_n = Vector3::Zero(); // omega_ie_n + omega_en_n [rad/s]
  Vector3 g_n = Vector3::Zero();        // plumb-bob gravity in n, (0, 0, -g) [m/s^2]
};

/// Normal gravity magnitude at geodetic latitude/height: Somigliana's formula (Groves 2013
/// eq. 2.134) with the ellipsoidal height correction (Groves 2013 eq. 2.139).
double normal_gravity(double latitude, double height);

/// Earth terms at a position and velocity (ENU): radii of curvature (Groves 2013 eqs. 2.105,
/// 2.106), omega_ie_n (Groves eq. 5.41 in ENU axes), transport rate omega_en_n = (-v_N/(R_M+h),
/// v_E/(R_N+h), v_E tan(L)/(R_N+h)) (Groves eq. 5.44 in ENU axes), gravity.
EarthTerms earth_terms(const GravityModel& model, const Geodetic& position, const Vector3& v_n);

/// The same with sin and cos of the latitude given (from LatitudeSineCosine): earth_terms() is this
/// with std::sin and std::cos.
EarthTerms earth_terms(const GravityModel& model, const Geodetic& position, const Vector3& v_n, double sin_lat,
                       double cos_lat);

/// sin and cos of a slowly varying latitude, one std::sin/std::cos per anchor: for a latitude
/// within kMaxOffset of the anchor, by angle addition sin(L0 + d) = sin L0 + (sin L0 (cos d - 1) +
/// cos L0 sin d), cos(L0 + d) = cos L0 + (cos L0 (cos d - 1) - sin L0 sin d), with cos d - 1 =
/// -d^2/2 + d^4/24 and sin d = d - d^3/6 (truncation below 1e-22 for |d| <= 1e-4); else the latitude
/// becomes the new anchor. The anchor's values are exact std::sin/std::cos, so the error does not
/// accumulate: |error| <= 2^-53 against the exact sine (1e6 random cases; libm's is half of that).
/// At the anchor itself (d = 0, a fixed position) the values are std::sin and std::cos, unchanged.
class LatitudeSineCosine {
 public:
  static constexpr double kMaxOffset = 1e-4;  // [rad] (640 m of latitude)
  void at(double latitude, double& sin_lat, double& cos_lat);
  /// Forgets the anchor (the next latitude becomes one).
  void reset() { anchored_ = false; }

 private:
  bool anchored_ = false;
  double anchor_ = 0.0;  // [rad]
  double sin_anchor_ = 0.0;
  double cos_anchor_ = 1.0;
};

}  // namespace sinscal
