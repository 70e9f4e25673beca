// Strapdown mechanization against independent truth at a static site: error-free data, the Schuler
// oscillation of an accelerometer bias, the static error growth of a gyro drift, and the feedback
// convention of correct().
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sinscal/mechanization/strapdown.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {

using sinscal::units::kPi;
using sinscal::units::kDeg;
using sinscal::units::kArcsec;
using sinscal::units::kDegPerHour;
using sinscal::units::kMicroG;
constexpr double kRateHz = 100.0;
constexpr double kDt = 1.0 / kRateHz;

/// A body at rest on the Earth: C_n_b constant, omega_ib_b = C_b_n omega_ie_n, f_ib_b = C_b_n (-g_n).
/// Both are constant, so the increments over any interval are exactly rate * dt.
struct StaticSite {
  Geodetic position;
  Quaternion q_n_b = Quaternion::Identity();

  Vector3 omega_ib_b() const {
    const EarthTerms earth = earth_terms({}, position, Vector3::Zero());
    return q_n_b.conjugate() * earth.omega_ie_n;
  }
  Vector3 f_ib_b() const {
    const EarthTerms earth = earth_terms({}, position, Vector3::Zero());
    return q_n_b.conjugate() * (-earth.g_n);
  }
  NavState state() const {
    NavState s;
    s.q_n_b = q_n_b;
    s.position = position;
    return s;
  }
};

Quaternion attitude_from_euler(double yaw, double pitch, double roll) {
  // ENU / right-forward-up: C_n_b = R_z(yaw) R_x(pitch) R_y(roll).
  return Quaternion(Eigen::AngleAxisd(yaw, Vector3::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3::UnitX()) *
                    Eigen::AngleAxisd(roll, Vector3::UnitY()));
}

/// phi of C_est = (I - [phi x]) C_true, i.e. C_est C_true^T = exp(-[phi x]).
Vector3 attitude_error(const Quaternion& q_est, const Quaternion& q_true) {
  return -quat_log(q_est * q_true.conjugate());
}

/// Horizontal position error [m].
double horizontal_error_m(const Geodetic& est, const Geodetic& truth) {
  const EarthTerms e = earth_terms({}, truth, Vector3::Zero());
  const double north = (est.latitude - truth.latitude) * e.R_M_h;
  const double east = (est.longitude - truth.longitude) * e.R_N_h * e.cos_lat;
  return std::hypot(north, east);
}

/// Times where x crosses zero going up or down, by linear interpolation.
std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& x) {
  std::vector<double> crossings;
  for (std::size_t k = 1; k < x.size(); ++k) {
    if ((x[k - 1] < 0.0) != (x[k] < 0.0)) {
      crossings.push_back(t[k - 1] + (t[k] - t[k - 1]) * x[k - 1] / (x[k - 1] - x[k]));
    }
  }
  return crossings;
}

}  // namespace

TEST_CASE("error-free data at a static site keep the solution over 1 h", "[strapdown][slow]") {
  // Required: position below 1 m and attitude below 0.01 arcsec over 1 h (fixed height).
  constexpr double kPositionTolerance = 1.0;              // [m], required
  constexpr double kAttitudeTolerance = 0.01 * kArcsec;   // [rad], required
  // Velocity: only round-off drives it; 1 um/s is a thousand times below a 0.01 deg/h effect.
  constexpr double kVelocityTolerance = 1e-6;             // [m/s]
  constexpr int kSteps = static_cast<int>(3600 * kRateHz);

  const std::vector<Quaternion> attitudes = {
      Quaternion::Identity(), attitude_from_euler(130.0 * kDeg, -20.0 * kDeg, 30.0 * kDeg),
      attitude_from_euler(-75.0 * kDeg, 89.0 * kDeg, -170.0 * kDeg)};
  for (const Quaternion& q : attitudes) {
    for (const double latitude : {45.75 * kDeg, -30.0 * kDeg}) {
      StaticSite site{Geodetic{latitude, 126.63 * kDeg, 150.0}, q};
      StrapdownConfig config;  // integrate position, fixed height
      Strapdown ins(config, site.state());
      const Vector3 dtheta = site.omega_ib_b() * kDt;
      const Vector3 dv = site.f_ib_b() * kDt;
      for (int k = 0; k < kSteps; ++k) {
        ins.step(dtheta, dv, kDt);
      }
      const NavState& s = ins.state();
      INFO("attitude " << q.coeffs().transpose() << " latitude " << latitude / kDeg);
      CHECK(horizontal_error_m(s.position, site.position) < kPositionTolerance);
      CHECK(attitude_error(s.q_n_b, site.q_n_b).norm() < kAttitudeTolerance);
      CHECK(s.v_n.norm() < kVelocityTolerance);
      CHECK(s.position.height == site.position.height);
    }
  }
}

TEST_CASE("fixed position mode integrates the full velocity and holds the position", "[strapdown]") {
  constexpr double kVelocityTolerance = 1e-6;            // [m/s], round-off only (see above)
  constexpr double kAttitudeTolerance = 0.01 * kArcsec;  // [rad], required
  StaticSite site{Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0}, attitude_from_euler(10.0 * kDeg, 5.0 * kDeg, -3.0 * kDeg)};
  StrapdownConfig config;
  config.position_mode = PositionMode::fixed;
  Strapdown ins(config, site.state());
  const Vector3 dtheta = site.omega_ib_b() * kDt;
  const Vector3 dv = site.f_ib_b() * kDt;
  for (int k = 0; k < static_cast<int>(600 * kRateHz); ++k) {
    ins.step(dtheta, dv, kDt);
  }
  CHECK(ins.state().v_n.norm() < kVelocityTolerance);
  CHECK(attitude_error(ins.state().q_n_b, site.q_n_b).norm() < kAttitudeTolerance);
  CHECK(ins.state().position.latitude == site.position.latitude);
  CHECK(ins.state().position.longitude == site.position.longitude);
  CHECK(ins.state().position.height == site.position.height);

  // A vertical accelerometer error now shows as a growing vertical velocity (nothing forces it).
  // The Coriolis force turns it into an east velocity v_E = -Omega_N a t^2, which feeds back as
  // dv_U/dt = 2 Omega_N v_E: v_U(T) = a T (1 - (2/3) Omega_N^2 T^2) (a relative 1.7e-5 at 100 s).
  constexpr double kVerticalError = 1e-3;                // [m/s^2]
  constexpr double kDuration = 100.0;                    // [s]
  constexpr double kRelativeTolerance = 1e-7;            // next terms O((Omega T)^4, T^2 / R) ~ 1e-9
  Strapdown vertical(config, site.state());
  const Vector3 dv_biased = (site.f_ib_b() + site.q_n_b.conjugate() * Vector3(0.0, 0.0, kVerticalError)) * kDt;
  for (int k = 0; k < static_cast<int>(kDuration * kRateHz); ++k) {
    vertical.step(dtheta, dv_biased, kDt);
  }
  const double Omega_N = vertical.earth().omega_ie_n.y();
  const double v_up_expected = kVerticalError * kDuration * (1.0 - 2.0 / 3.0 * std::pow(Omega_N * kDuration, 2));
  CHECK(vertical.state().v_n.z() == Approx(v_up_expected).epsilon(kRelativeTolerance));
  // ... and the east velocity tilts n through the transport rate: the Schuler loop starts,
  // v_E(T) = -Omega_N a T^2 (1 - omega_s^2 T^2 / 12), omega_s^2 = g / (R_N + h).
  const double omega_s2 = -vertical.earth().g_n.z() / vertical.earth().R_N_h;
  const double v_east_expected = -Omega_N * kVerticalError * kDuration * kDuration * (1.0 - omega_s2 * kDuration * kDuration / 12.0);
  constexpr double kSchulerSeriesTolerance = 1e-4;       // neglected Earth-rate feedbacks O((Omega T)^2) ~ 3e-5
  CHECK(vertical.state().v_n.x() == Approx(v_east_expected).epsilon(kSchulerSeriesTolerance));
  // The mean specific force of the last step is -g_n plus the error, in n; the transport rate of
  // the east velocity tilts n by ~ Omega_N a T^3 / (3 R) ~ 3e-9 rad, i.e. 3e-8 m/s^2 of g.
  constexpr double kSpecificForceTolerance = 1e-7;       // [m/s^2]
  const Vector3 f_expected = -vertical.earth().g_n + Vector3(0.0, 0.0, kVerticalError);
  CHECK((vertical.f_ib_n() - f_expected).norm() < kSpecificForceTolerance);
}

TEST_CASE("a constant accelerometer bias gives the Schuler oscillation", "[strapdown][schuler][slow]") {
  // At the equator the Foucault coupling 2 Omega sin(L) vanishes and an east bias
  // nabla_E drives a clean Schuler loop (Titterton & Weston 2004 sect. 12.3.2, Britting 1971):
  //   dv_E = (nabla/omega_s) sin(omega_s t),  phi_N = (nabla/g)(1 - cos(omega_s t)),
  //   omega_s^2 = g / (R_N + h)  (the east channel closes through the prime-vertical radius).
  constexpr double kTextbookPeriod = 84.4 * 60.0;       // [s], 2 pi sqrt(R/g)
  constexpr double kTextbookPeriodTolerance = 0.005;    // required: within 0.5 %
  constexpr double kExactPeriodTolerance = 2e-4;        // the exact-radius formula, zero crossings over 4 periods
  constexpr double kAmplitudeTolerance = 0.02;          // required: within 2 %
  constexpr double kBias = 50.0 * kMicroG;              // [m/s^2], a navigation-grade accelerometer
  constexpr double kHours = 6.0;

  StaticSite site{Geodetic{0.0, 10.0 * kDeg, 0.0}, attitude_from_euler(35.0 * kDeg, 0.0, 0.0)};
  Strapdown ins(StrapdownConfig{}, site.state());
  const Vector3 bias_b = site.q_n_b.conjugate() * Vector3(kBias, 0.0, 0.0);
  const Vector3 dtheta = site.omega_ib_b() * kDt;
  const Vector3 dv = (site.f_ib_b() + bias_b) * kDt;

  std::vector<double> t;
  std::vector<double> v_east;
  double max_v_east = 0.0;
  double max_phi_north = 0.0;
  const int steps = static_cast<int>(kHours * 3600.0 * kRateHz);
  for (int k = 1; k <= steps; ++k) {
    ins.step(dtheta, dv, kDt);
    if (k % 100 == 0) {  // 1 Hz record
      t.push_back(k * kDt);
      v_east.push_back(ins.state().v_n.x());
      max_v_east = std::max(max_v_east, std::abs(ins.state().v_n.x()));
      max_phi_north = std::max(max_phi_north, std::abs(attitude_error(ins.state().q_n_b, site.q_n_b).y()));
    }
  }
  const EarthTerms earth = earth_terms({}, site.position, Vector3::Zero());
  const double g = -earth.g_n.z();
  const double omega_s = std::sqrt(g / earth.R_N_h);
  const double exact_period = 2.0 * kPi / omega_s;

  const std::vector<double> crossings = zero_crossings(t, v_east);
  REQUIRE(crossings.size() >= 8);
  const double period = 2.0 * (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  INFO("Schuler period " << period / 60.0 << " min, exact " << exact_period / 60.0 << " min");
  CHECK(std::abs(period / kTextbookPeriod - 1.0) < kTextbookPeriodTolerance);
  CHECK(std::abs(period / exact_period - 1.0) < kExactPeriodTolerance);
  CHECK(max_v_east == Approx(kBias / omega_s).epsilon(kAmplitudeTolerance));
  CHECK(max_phi_north == Approx(2.0 * kBias / g).epsilon(kAmplitudeTolerance));
}

TEST_CASE("a constant east gyro drift gives the static error growth of the closed form", "[strapdown][drift][slow]") {
  // At the equator an east drift eps drives the north channel and the azimuth
  // (Titterton & Weston 2004 sect. 12.3.2 and table 12.1; Britting 1971), with
  // s = phi_E + dL, s'' = -Omega^2 s (Omega = omega_ie, cos L = 1):
  //   phi_U(t) = -(eps/Omega) (1 - cos Omega t)
  //   phi_E(t) = eps/(omega_s^2 - Omega^2) (Omega sin Omega t - omega_s sin omega_s t)
  //   dL(t)    = -(eps/Omega) sin Omega t - phi_E(t),        omega_s^2 = g / (R_M + h).
  // The azimuth reaches -2 eps/Omega after half a sidereal day, the latitude error is bounded.
  constexpr double kDrift = 0.01 * kDegPerHour;   // [rad/s], navigation grade
  constexpr double kHours = 24.0;
  // The closed form neglects second-order terms (phi^2 ~ 1e-6 relative) and the 0.2 % difference
  // of the radii in the small phi_E term: 0.5 % of the amplitude eps/Omega covers both with margin.
  constexpr double kRelativeTolerance = 0.005;

  StaticSite site{Geodetic{0.0, 0.0, 0.0}, attitude_from_euler(-60.0 * kDeg, 0.0, 0.0)};
  Strapdown ins(StrapdownConfig{}, site.state());
  const Vector3 drift_b = site.q_n_b.conjugate() * Vector3(kDrift, 0.0, 0.0);
  const Vector3 dtheta = (site.omega_ib_b() + drift_b) * kDt;
  const Vector3 dv = site.f_ib_b() * kDt;

  const EarthTerms earth = earth_terms({}, site.position, Vector3::Zero());
  const double Omega = wgs84::kEarthRate;
  const double omega_s = std::sqrt(-earth.g_n.z() / earth.R_M_h);
  const double amplitude = kDrift / Omega;

  double worst_azimuth = 0.0;
  double worst_latitude = 0.0;
  double worst_tilt = 0.0;
  double min_phi_up = 0.0;
  const int steps = static_cast<int>(kHours * 3600.0 * kRateHz);
  for (int k = 1; k <= steps; ++k) {
    ins.step(dtheta, dv, kDt);
    if (k % 6000 == 0) {  // once a minute
      const double t = k * kDt;
      const Vector3 phi = attitude_error(ins.state().q_n_b, site.q_n_b);
      const double phi_E = kDrift / (omega_s * omega_s - Omega * Omega) *
                           (Omega * std::sin(Omega * t) - omega_s * std::sin(omega_s * t));
      const double phi_U = -amplitude * (1.0 - std::cos(Omega * t));
      const double dL = -amplitude * std::sin(Omega * t) - phi_E;
      worst_azimuth = std::max(worst_azimuth, std::abs(phi.z() - phi_U));
      worst_latitude = std::max(worst_latitude, std::abs(ins.state().position.latitude - dL));
      worst_tilt = std::max(worst_tilt, std::abs(phi.x() - phi_E));
      min_phi_up = std::min(min_phi_up, phi.z());
    }
  }
  INFO("azimuth amplitude eps/Omega = " << amplitude / kArcsec << " arcsec");
  CHECK(worst_azimuth < kRelativeTolerance * amplitude);
  CHECK(worst_latitude < kRelativeTolerance * amplitude);
  CHECK(worst_tilt < kRelativeTolerance * amplitude);
  CHECK(min_phi_up == Approx(-2.0 * amplitude).epsilon(kRelativeTolerance));
}

TEST_CASE("correct() applies the filter's error convention", "[strapdown][correct]") {
  // C_est = (I - [phi x]) C_true and v_est = v_true + dv: correct(phi, dv) must recover the truth.
  // With the exact perturbation C_est = exp(-[phi x]) C_true the recovery is exact to round-off;
  // with the linear form it is exact to first order (the residual scales as |phi|^2).
  constexpr double kRoundOff = 1e-14;
  constexpr double kSecondOrderBound = 1.0;   // |residual| / |phi|^2, the O(phi^2) coefficient is ~1/2
  NavState truth;
  truth.q_n_b = attitude_from_euler(20.0 * kDeg, -10.0 * kDeg, 40.0 * kDeg);
  truth.v_n = Vector3(1.0, -2.0, 0.0);
  truth.position = Geodetic{45.75 * kDeg, 126.63 * kDeg, 0.0};
  const Vector3 dv_n(0.3, -0.1, 0.0);
  StrapdownConfig config;
  config.position_mode = PositionMode::fixed;

  for (const double size : {1e-6, 1e-4, 1e-2}) {
    const Vector3 phi = size * Vector3(0.3, -0.8, 0.5).normalized();
    NavState est = truth;
    est.q_n_b = quat_exp(-phi) * truth.q_n_b;
    est.v_n = truth.v_n + dv_n;
    Strapdown ins(config, est);
    ins.correct(phi, dv_n);
    CHECK(attitude_error(ins.state().q_n_b, truth.q_n_b).norm() < kRoundOff);
    CHECK((ins.state().v_n - truth.v_n).norm() < kRoundOff);

    // The linear form of the convention, re-orthonormalised.
    const Matrix3 C_est = orthonormalize((Matrix3::Identity() - skew(phi)) * truth.q_n_b.toRotationMatrix());
    est.q_n_b = Quaternion(C_est);
    Strapdown linear(config, est);
    linear.correct(phi, dv_n);
    CHECK(attitude_error(linear.state().q_n_b, truth.q_n_b).norm() < kSecondOrderBound * size * size + kRoundOff);

    // The sign matters: correcting with -phi doubles the error instead.
    est.q_n_b = quat_exp(-phi) * truth.q_n_b;
    Strapdown wrong(config, est);
    wrong.correct(-phi, dv_n);
    CHECK(attitude_error(wrong.state().q_n_b, truth.q_n_b).norm() == Approx(2.0 * size).epsilon(1e-3));
  }
}

TEST_CASE("set_state replaces the solution and the history, bad steps are refused", "[strapdown]") {
  StaticSite site{Geodetic{45.75 * kDeg, 0.0, 0.0}, Quaternion::Identity()};
  Strapdown ins(StrapdownConfig{}, site.state());
  ins.step(Vector3(1e-3, 0.0, 0.0), site.f_ib_b() * kDt, kDt);
  ins.set_state(site.state());
  CHECK(ins.state().q_n_b.coeffs() == site.q_n_b.coeffs());
  CHECK(ins.state().v_n == Vector3::Zero());
  CHECK_THROWS_AS(ins.step(Vector3::Zero(), Vector3::Zero(), 0.0), std::invalid_argument);
  CHECK_THROWS_AS(ins.step(Vector3::Zero(), Vector3::Zero(), -kDt), std::invalid_argument);
  NavState polar = site.state();
  polar.position.latitude = 90.0 * kDeg;
  CHECK_THROWS_AS(ins.set_state(polar), std::invalid_argument);
}
