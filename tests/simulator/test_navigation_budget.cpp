// The navigation budget of a parameter covariance: the linear covariance propagation against the
// closed-form Schuler response and against a Monte Carlo of the same static error model.
#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/navigation_budget.hpp"

using namespace sinscal;

namespace {

using units::kArcsec;
using units::kDegPerHour;
using units::kMicroG;
using units::kPpm;

// The propagation is exact for a linear model; the matrix exponential of A t (scaling and squaring,
// Higham 2005) is accurate to round-off times |A t|, and A mixes g ~ 10 with 1/R ~ 1e-7: measured
// 1e-8 of the response's amplitude after 6 h. 1e-7 of the amplitude (as the Odeint closed-form tests).
constexpr double kClosedFormTolerance = 1e-7;
// Root-mean-square of N = 1000 draws: relative standard error ~ 1/sqrt(2 N) = 2.2 % for one
// component; 10 % is the acceptance (4.5 standard errors).
constexpr double kMonteCarloTolerance = 0.10;
constexpr int kDraws = 1000;

/// A navigation-grade covariance: the 1-sigma of a good turntable calibration (0.002 deg/h, 5 ug,
/// 3 ppm, 3 arcsec) with correlations between each bias and the scale factor of its axis.
ImuParamMatrix navigation_grade_covariance() {
  Eigen::Matrix<double, ImuParamIdx::size, 1> sigma;
  for (const int offset : {ImuParamIdx::gyro, ImuParamIdx::accelerometer}) {
    const bool gyro = offset == ImuParamIdx::gyro;
    for (int i = 0; i < 3; ++i) {
      sigma(offset + TriadParam::bias + i) = gyro ? 0.002 * kDegPerHour : 5.0 * kMicroG;
      sigma(offset + TriadParam::scale_factor_error + i) = 3.0 * kPpm;
    }
    for (int k = 0; k < 6; ++k) sigma(offset + TriadParam::installation + k) = 3.0 * kArcsec;
  }
  Eigen::Matrix<double, ImuParamIdx::size, ImuParamIdx::size> correlation =
      Eigen::Matrix<double, ImuParamIdx::size, ImuParamIdx::size>::Identity();
  for (const int offset : {ImuParamIdx::gyro, ImuParamIdx::accelerometer}) {
    for (int i = 0; i < 3; ++i) {
      const int b = offset + TriadParam::bias + i;
      const int k = offset + TriadParam::scale_factor_error + i;
      correlation(b, k) = correlation(k, b) = -0.6;
    }
  }
  return sigma.asDiagonal() * correlation * sigma.asDiagonal();
}

/// Estimated parameters of the size a navigation-grade IMU has (they set the Jacobian's point).
ImuParameters navigation_grade_estimate() {
  ImuParameters p;
  p.gyro.bias = Vector3(0.01, -0.02, 0.015) * kDegPerHour;
  p.gyro.scale_factor_error = Vector3(20.0, -15.0, 10.0) * kPpm;
  p.gyro.installation << 0.0, -20.0, 10.0, 25.0, 0.0, -12.0, -8.0, 30.0, 0.0;
  p.gyro.installation *= kArcsec;
  p.accelerometer.bias = Vector3(50.0, -30.0, 80.0) * kMicroG;
  p.accelerometer.scale_factor_error = Vector3(-40.0, 25.0, 30.0) * kPpm;
  p.accelerometer.installation << 0.0, 15.0, -20.0, -10.0, 0.0, 18.0, 30.0, -6.0, 0.0;
  p.accelerometer.installation *= kArcsec;
  return p;
}

double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(a), std::abs(b)); }

}  // namespace

TEST_CASE("an east accelerometer bias at the equator: the Schuler oscillation in closed form", "[simulator][budget]") {
  // At L = 0 (Omega_U = 0) dv_E and phi_N form a closed pair: dv_E'' = -(g / R) dv_E + 0, so
  // dv_E = (nabla / omega_s) sin(omega_s t) and dE = (nabla / omega_s^2) (1 - cos(omega_s t))
  // (Titterton & Weston 2004 sect. 12.3.2; docs/navigate.md). nabla_E = -db_x at a zero estimate.
  NavigationBudgetConfig config;
  config.site = Geodetic{0.0, 0.0, 0.0};
  config.duration = 6.0 * 3600.0;
  config.output_interval = 600.0;
  const double sigma_bias = 10.0 * kMicroG;
  ImuParamMatrix P = ImuParamMatrix::Zero();
  P(ImuParamIdx::accelerometer + TriadParam::bias + 0, ImuParamIdx::accelerometer + TriadParam::bias + 0) =
      sigma_bias * sigma_bias;
  const std::vector<NavigationSigma> budget = navigation_budget(config, ImuParameters{}, P);
  const EarthTerms earth = earth_terms(config.gravity, config.site, Vector3::Zero());
  const double omega_s = std::sqrt(-earth.g_n.z() / earth.R_N_h);
  REQUIRE(budget.size() == 37);
  for (const NavigationSigma& s : budget) {
    INFO("t = " << s.t);
    const double velocity = sigma_bias / omega_s * std::abs(std::sin(omega_s * s.t));
    const double east = sigma_bias / (omega_s * omega_s) * (1.0 - std::cos(omega_s * s.t));
    const double velocity_amplitude = sigma_bias / omega_s;
    const double east_amplitude = 2.0 * sigma_bias / (omega_s * omega_s);
    CHECK(s.velocity_east == Approx(velocity).epsilon(0.0).margin(kClosedFormTolerance * velocity_amplitude));
    CHECK(s.velocity_north == Approx(0.0).margin(kClosedFormTolerance * velocity_amplitude));
    CHECK(s.position_east == Approx(east).epsilon(0.0).margin(kClosedFormTolerance * east_amplitude));
    CHECK(s.position == Approx(east).epsilon(0.0).margin(kClosedFormTolerance * east_amplitude));
    CHECK(s.heading == Approx(0.0).margin(1e-15));
  }
}

TEST_CASE("the propagated budget against a Monte Carlo of 1000 parameter draws", "[simulator][budget]") {
  NavigationBudgetConfig config;  // 45.75 deg N, 48 h
  config.output_interval = 3600.0;
  const ImuParameters estimate = navigation_grade_estimate();
  const ImuParamMatrix P = navigation_grade_covariance();
  const std::vector<NavigationSigma> budget = navigation_budget(config, estimate, P);
  const std::vector<NavigationSigma> mc = navigation_budget_monte_carlo(config, estimate, P, kDraws, 7);
  REQUIRE(budget.size() == mc.size());
  REQUIRE(budget.size() == 49);
  for (const std::size_t k : {std::size_t{1}, std::size_t{48}}) {
    INFO("t = " << budget[k].t / 3600.0 << " h: position " << budget[k].position << " / " << mc[k].position
                << " m, velocity " << budget[k].velocity << " / " << mc[k].velocity << " m/s, heading "
                << budget[k].heading << " / " << mc[k].heading << " rad");
    CHECK(relative(budget[k].position, mc[k].position) < kMonteCarloTolerance);
    CHECK(relative(budget[k].velocity, mc[k].velocity) < kMonteCarloTolerance);
    CHECK(relative(budget[k].heading, mc[k].heading) < kMonteCarloTolerance);
    CHECK(budget[k].position > 0.0);
  }
  // A parameter nobody estimated (zero rows) adds nothing; a covariance scaled by 4 doubles every sigma.
  const std::vector<NavigationSigma> scaled = navigation_budget(config, estimate, 4.0 * P);
  CHECK(scaled[48].position == Approx(2.0 * budget[48].position).epsilon(1e-9));
  CHECK(scaled[48].heading == Approx(2.0 * budget[48].heading).epsilon(1e-9));
}

TEST_CASE("the budget refuses a bad configuration or covariance", "[simulator][budget]") {
  NavigationBudgetConfig config;
  ImuParamMatrix P = ImuParamMatrix::Zero();
  config.output_interval = 0.0;
  CHECK_THROWS_AS(navigation_budget(config, ImuParameters{}, P), std::invalid_argument);
  config.output_interval = 60.0;
  P(0, 0) = std::nan("");
  CHECK_THROWS_AS(navigation_budget(config, ImuParameters{}, P), std::invalid_argument);
  CHECK_THROWS_AS(navigation_budget_monte_carlo(config, ImuParameters{}, ImuParamMatrix::Zero(), 1, 1),
                  std::invalid_argument);
}

namespace {

// Both computations of a dwell are exact exponentials, composed over 10-min steps or taken at once;
// each is accurate to round-off times |A t| (A mixes g ~ 10 with 1/R ~ 1e-7): measured 6e-8 of the
// figure's largest value over 12 h. 1e-7 of it, as kClosedFormTolerance.
constexpr double kSameModelTolerance = 1e-7;

/// A short turntable program at 45.75 deg N: six 90-deg turns (body x, y, z, each way; trapezoidal
/// rate profiles, so the ramp ends are kinks) with 30 s dwells, 2 min of rest first, and a last turn
/// that leaves body z East.
TurntableSequence six_turn_sequence() {
  TurntableSequence seq;
  seq.site = Geodetic{45.75 * units::kDeg, 0.0, 0.0};
  seq.rate_hz = 100.0;
  seq.steps.push_back(TurntableStep::dwell(120.0));
  for (const RotationAxis axis : {RotationAxis::x, RotationAxis::y, RotationAxis::z}) {
    for (const double sign : {1.0, -1.0}) {
      seq.steps.push_back(TurntableStep::rotate(axis, RotationFrame::body, sign * 90.0 * units::kDeg,
                                                10.0 * units::kDeg, 20.0 * units::kDeg));
      seq.steps.push_back(TurntableStep::dwell(30.0));
    }
  }
  // Last, body z from Up to East (an instant start and stop: jumps of the rate).
  seq.steps.push_back(TurntableStep::rotate(RotationAxis::y, RotationFrame::body, 90.0 * units::kDeg, 10.0 * units::kDeg));
  seq.steps.push_back(TurntableStep::dwell(30.0));
  return seq;
}

}  // namespace

TEST_CASE("along a single East-North-Up dwell the budget is the static one", "[simulator][budget][trajectory]") {
  NavigationBudgetConfig config;  // 45.75 deg N, normal gravity
  config.duration = 12.0 * 3600.0;
  config.output_interval = 600.0;
  TurntableSequence seq;
  seq.site = config.site;
  seq.steps.push_back(TurntableStep::dwell(1800.0));  // then at rest in the same attitude
  const TurntableTrajectory trajectory(seq);
  const ImuParameters estimate = navigation_grade_estimate();
  const ImuParamMatrix P = navigation_grade_covariance();
  const std::vector<NavigationSigma> along = navigation_budget_along(config, trajectory, estimate, P);
  const std::vector<NavigationSigma> at_rest = navigation_budget(config, estimate, P);
  REQUIRE(along.size() == at_rest.size());
  for (double NavigationSigma::*member : {&NavigationSigma::position, &NavigationSigma::velocity,
                                          &NavigationSigma::heading, &NavigationSigma::tilt_east}) {
    double largest = 0.0;
    for (const NavigationSigma& s : at_rest) largest = std::max(largest, s.*member);
    REQUIRE(largest > 0.0);
    for (std::size_t k = 0; k < along.size(); ++k) {
      INFO("t = " << along[k].t);
      CHECK(along[k].t == at_rest[k].t);
      CHECK(std::abs(along[k].*member - at_rest[k].*member) < kSameModelTolerance * largest);
    }
  }
}

TEST_CASE("along a turntable program: the propagated budget against a Monte Carlo of 1000 draws",
          "[simulator][budget][trajectory]") {
  NavigationBudgetConfig config;  // 48 h
  config.output_interval = 3600.0;
  const TurntableTrajectory trajectory(six_turn_sequence());
  const ImuParameters estimate = navigation_grade_estimate();
  const ImuParamMatrix P = navigation_grade_covariance();
  const std::vector<NavigationSigma> along = navigation_budget_along(config, trajectory, estimate, P);
  const std::vector<NavigationSigma> mc = navigation_budget_along_monte_carlo(config, trajectory, estimate, P, kDraws, 7);
  const std::vector<NavigationSigma> at_rest = navigation_budget(config, estimate, P);
  REQUIRE(along.size() == 49);
  REQUIRE(mc.size() == along.size());
  for (const std::size_t k : {std::size_t{1}, std::size_t{48}}) {
    INFO("t = " << along[k].t / 3600.0 << " h: position " << along[k].position << " / " << mc[k].position
                << " m (at rest " << at_rest[k].position << "), velocity " << along[k].velocity << " / " << mc[k].velocity
                << " m/s, heading " << along[k].heading << " / " << mc[k].heading << " rad (at rest " << at_rest[k].heading << ")");
    CHECK(relative(along[k].position, mc[k].position) < kMonteCarloTolerance);
    CHECK(relative(along[k].velocity, mc[k].velocity) < kMonteCarloTolerance);
    CHECK(relative(along[k].heading, mc[k].heading) < kMonteCarloTolerance);
  }
  // The program ends with body z East: a z gyro bias, a drift with a component along the Earth's axis
  // at rest (Up; a secular longitude error, Titterton & Weston 2004 table 12.1), becomes an east
  // drift, whose position errors stay bounded.
  ImuParamMatrix P_z = ImuParamMatrix::Zero();
  const int z_bias = ImuParamIdx::gyro + TriadParam::bias + 2;
  P_z(z_bias, z_bias) = P(z_bias, z_bias);
  const double along_z = navigation_budget_along(config, trajectory, estimate, P_z)[48].position;
  const double at_rest_z = navigation_budget(config, estimate, P_z)[48].position;
  INFO("z gyro bias alone, 48 h: " << along_z << " m along, " << at_rest_z << " m at rest");
  CHECK(10.0 * along_z < at_rest_z);
}

TEST_CASE("small_angle_range_end: the first time an attitude sigma passes the limit, tilt or heading", "[navigate][budget]") {
  std::vector<NavigationSigma> budget(4);
  for (std::size_t k = 0; k < budget.size(); ++k) budget[k].t = 60.0 * static_cast<double>(k);
  CHECK_FALSE(small_angle_range_end(budget).has_value());
  budget[3].heading = 1.01 * kSmallAngleBudgetLimit;
  REQUIRE(small_angle_range_end(budget).has_value());
  CHECK(*small_angle_range_end(budget) == 180.0);
  budget[2].tilt_north = 1.01 * kSmallAngleBudgetLimit;  // a tilt counts as well, and earlier wins
  CHECK(*small_angle_range_end(budget) == 120.0);
  budget[1].tilt_east = kSmallAngleBudgetLimit;  // at the limit is still within
  CHECK(*small_angle_range_end(budget) == 120.0);
}
