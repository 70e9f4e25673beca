#include "sinscal/mechanization/earth.hpp"

#include <cmath>

namespace sinscal {

namespace {
// normal_gravity() from sin(latitude), so that earth_terms() reuses its sine (one sine per step).
double normal_gravity_from_sin(double sin_lat, double height) {
  using namespace wgs84;
  const double s2 = sin_lat * sin_lat;
  // Somigliana (Groves 2013 eq. 2.134).
  const double g0 = kGravityEquator * (1.0 + kSomiglianaK * s2) / std::sqrt(1.0 - kEccentricitySquared * s2);
  // Height correction (Groves 2013 eq. 2.139), m = omega^2 a^2 b / GM.
  const double m = kEarthRate * kEarthRate * kSemiMajorAxis * kSemiMajorAxis * kSemiMinorAxis / kGM;
  const double a = kSemiMajorAxis;
  return g0 * (1.0 - 2.0 / a * (1.0 + kFlattening + m - 2.0 * kFlattening * s2) * height +
               3.0 * height * height / (a * a));
}
}  // namespace

double normal_gravity(double latitude, double height) {
  return normal_gravity_from_sin(std::sin(latitude), height);
}

EarthTerms earth_terms(const GravityModel& model, const Geodetic& position, const Vector3& v_n) {
  return earth_terms(model, position, v_n, std::sin(position.latitude), std::cos(position.latitude));
}

void LatitudeSineCosine::at(double latitude, double& sin_lat, double& cos_lat) {
  const double d = latitude - anchor_;
  if (anchored_ && d == 0.0) {
    sin_lat = sin_anchor_;
    cos_lat = cos_anchor_;
    return;
  }
  if (!anchored_ || !(std::abs(d) <= kMaxOffset)) {
    anchored_ = true;
    anchor_ = latitude;
    sin_anchor_ = std::sin(latitude);
    cos_anchor_ = std::cos(latitude);
    sin_lat = sin_anchor_;
    cos_lat = cos_anchor_;
    return;
  }
  // Angle addition with the Taylor series of sin d and cos d - 1 (Abramowitz & Stegun 4.3.16, 4.3.65-66).
  const double d2 = d * d;
  const double sin_d = d - d * d2 / 6.0;
  const double cos_d_minus_1 = d2 * (-0.5 + d2 / 24.0);
  sin_lat = sin_anchor_ + (sin_anchor_ * cos_d_minus_1 + cos_anchor_ * sin_d);
  cos_lat = cos_anchor_ + (cos_anchor_ * cos_d_minus_1 - sin_anchor_ * sin_d);
}

EarthTerms earth_terms(const GravityModel& model, const Geodetic& position, const Vector3& v_n, double sin_lat,
                       double cos_lat) {
  using namespace wgs84;
  EarthTerms e;
  e.sin_lat = sin_lat;
  e.cos_lat = cos_lat;
  e.tan_lat = e.sin_lat / e.cos_lat;
  const double w = 1.0 - kEccentricitySquared * e.sin_lat * e.sin_lat;
  const double sqrt_w = std::sqrt(w);
  e.R_N = kSemiMajorAxis / sqrt_w;                               // Groves eq. 2.106
  e.R_M = kSemiMajorAxis * (1.0 - kEccentricitySquared) / (w * sqrt_w);  // Groves eq. 2.105
  e.R_M_h = e.R_M + position.height;
  e.R_N_h = e.R_N + position.height;
  e.omega_ie_n = Vector3(0.0, kEarthRate * e.cos_lat, kEarthRate * e.sin_lat);
  e.omega_en_n = Vector3(-v_n.y() / e.R_M_h, v_n.x() / e.R_N_h, v_n.x() * e.tan_lat / e.R_N_h);
  e.omega_in_n = e.omega_ie_n + e.omega_en_n;
  e.g_n = Vector3(0.0, 0.0, -(model.surveyed_gravity ? *model.surveyed_gravity
                                                     : normal_gravity_from_sin(e.sin_lat, position.height)));
  return e;
}

}  // namespace sinscal
