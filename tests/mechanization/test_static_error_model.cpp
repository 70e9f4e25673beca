// The linearised static SINS error model against its closed-form solutions: the Schuler, Foucault
// and Earth-rate periods (eigenvalues and time series), the Schuler response to an accelerometer
// error, the static response to a gyro drift, and the mean tilt = accelerometer error / g.
#include <catch2/catch.hpp>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

#include "sinscal/mechanization/static_error_model.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {

using sinscal::units::kPi;
using sinscal::units::kDeg;
using sinscal::units::kMicroG;
using sinscal::units::kDegPerHour;
using I = StaticErrorIdx;

StaticErrorSite wgs84_site(double latitude) {
  return static_error_site(earth_terms({}, Geodetic{latitude, 0.0, 0.0}, Vector3::Zero()), latitude);
}

/// A spherical Earth (R_M = R_N = R), for which the characteristic polynomial factors exactly.
StaticErrorSite spherical_site(double latitude) {
  StaticErrorSite site = wgs84_site(latitude);
  site.R_M_h = 6371000.0;
  site.R_N_h = 6371000.0;
  return site;
}

/// x(t) on a grid (t = k * interval).
struct Trajectory {
  std::vector<double> t;
  std::vector<StaticErrorVector> x;
};

Trajectory integrate(const StaticErrorModel& model, const StaticErrorVector& x0, double duration, double interval) {
  Trajectory trajectory;
  integrate_static_errors(model, x0, duration, interval, [&](double t, const StaticErrorVector& x) {
    trajectory.t.push_back(t);
    trajectory.x.push_back(x);
  });
  return trajectory;
}

}  // namespace

TEST_CASE("the eigenvalues are the Earth-rate, Schuler and Foucault frequencies", "[static_error_model]") {
  // Britting 1971, Titterton & Weston 2004 sect. 12.3.2: for R_M = R_N = R the first six states have
  // the characteristic polynomial (s^2 + Omega^2) ((s^2 + omega_s^2)^2 + 4 Omega_U^2 s^2), so the
  // eigenvalues are 0 (longitude), +-i Omega, +-i (sqrt(omega_s^2 + Omega_U^2) +- Omega_U).
  constexpr double kEigenvalueTolerance = 1e-9;     // relative, round-off of a 7x7 eigensolver
  constexpr double kTextbookSchulerPeriod = 84.4 * 60.0;  // [s]
  constexpr double kTextbookTolerance = 0.005;      // 84.4 min is the textbook value for R ~ 6371 km
  for (const double latitude : {45.75 * kDeg, 0.0, -30.0 * kDeg, 80.0 * kDeg}) {
    const StaticErrorSite site = spherical_site(latitude);
    const StaticErrorModel model(site, {});
    const Eigen::EigenSolver<StaticErrorMatrix> solver(model.F(), false);
    std::vector<double> frequencies;
    for (int k = 0; k < I::size; ++k) {
      CHECK(std::abs(solver.eigenvalues()(k).real()) < 1e-12);
      frequencies.push_back(solver.eigenvalues()(k).imag());
    }
    std::sort(frequencies.begin(), frequencies.end());

    const double Omega = site.earth_rate;
    const double Omega_U = Omega * std::sin(latitude);
    const double omega_s = std::sqrt(site.gravity / site.R_M_h);
    const double schuler_mean = std::sqrt(omega_s * omega_s + Omega_U * Omega_U);
    std::vector<double> expected = {0.0, Omega, -Omega, schuler_mean + Omega_U, schuler_mean - Omega_U,
                                    -(schuler_mean + Omega_U), -(schuler_mean - Omega_U)};
    std::sort(expected.begin(), expected.end());
    INFO("latitude " << latitude / kDeg);
    for (int k = 0; k < I::size; ++k) {
      CHECK(frequencies[k] == Approx(expected[k]).margin(kEigenvalueTolerance * omega_s));
    }
    // Periods: Schuler 2 pi / omega_s, Foucault 2 pi / (Omega sin L), Earth 2 pi / Omega.
    const double schuler_period = 2.0 * kPi / omega_s;
    CHECK(std::abs(schuler_period / kTextbookSchulerPeriod - 1.0) < kTextbookTolerance);
    const double fast = frequencies[6];
    const double slow = frequencies[5];
    if (std::abs(Omega_U) > 0.0) {
      CHECK(2.0 * kPi / (0.5 * (fast - slow)) == Approx(2.0 * kPi / std::abs(Omega_U)).epsilon(kEigenvalueTolerance));
    }
    CHECK(frequencies[4] == Approx(Omega).epsilon(kEigenvalueTolerance));  // the Earth-rate mode
  }
  // With the WGS-84 radii the Schuler frequency lies between sqrt(g / R_N) and sqrt(g / R_M).
  const StaticErrorSite site = wgs84_site(45.75 * kDeg);
  const Eigen::EigenSolver<StaticErrorMatrix> solver(StaticErrorModel(site, {}).F(), false);
  double largest = 0.0;
  for (int k = 0; k < I::size; ++k) largest = std::max(largest, solver.eigenvalues()(k).imag());
  const double Omega_U = site.earth_rate * std::sin(site.latitude);
  CHECK(largest - Omega_U > std::sqrt(site.gravity / site.R_N_h));
  CHECK(largest - Omega_U < std::sqrt(site.gravity / site.R_M_h + Omega_U * Omega_U));
}

TEST_CASE("an east accelerometer error at the equator gives the pure Schuler oscillation", "[static_error_model]") {
  // Closed form (the east channel decouples at L = 0): dv_E = (nabla/omega_s) sin(omega_s t),
  // phi_N = (nabla/g)(1 - cos omega_s t), dlon = (nabla/g)(1 - cos omega_s t), omega_s^2 = g / R_N.
  constexpr double kRelativeTolerance = 1e-8;  // Odeint relative tolerance 1e-11 over ~34 periods
  constexpr double kBias = 100.0 * kMicroG;
  const StaticErrorSite site = wgs84_site(0.0);
  StaticErrorInputs inputs;
  inputs.accel_error_n = Vector3(kBias, 0.0, 0.0);
  const StaticErrorModel model(site, inputs);
  const Trajectory trajectory = integrate(model, StaticErrorVector::Zero(), 48.0 * 3600.0, 60.0);
  const double g = site.gravity;
  const double omega_s = std::sqrt(g / site.R_N_h);
  double worst_velocity = 0.0;
  double worst_tilt = 0.0;
  double worst_longitude = 0.0;
  double worst_other = 0.0;
  for (std::size_t k = 0; k < trajectory.t.size(); ++k) {
    const double t = trajectory.t[k];
    const StaticErrorVector& x = trajectory.x[k];
    worst_velocity = std::max(worst_velocity, std::abs(x(I::dv) - kBias / omega_s * std::sin(omega_s * t)));
    worst_tilt = std::max(worst_tilt, std::abs(x(I::phi + 1) - kBias / g * (1.0 - std::cos(omega_s * t))));
    worst_longitude = std::max(worst_longitude, std::abs(x(I::longitude) - kBias / g * (1.0 - std::cos(omega_s * t))));
    worst_other = std::max({worst_other, std::abs(x(I::phi)), std::abs(x(I::phi + 2)), std::abs(x(I::dv + 1)),
                            std::abs(x(I::latitude))});
  }
  CHECK(trajectory.t.back() == 48.0 * 3600.0);
  CHECK(worst_velocity < kRelativeTolerance * kBias / omega_s);
  CHECK(worst_tilt < kRelativeTolerance * kBias / g);
  CHECK(worst_longitude < kRelativeTolerance * kBias / g);
  CHECK(worst_other == 0.0);  // the north channel and the azimuth are not excited at all
}

TEST_CASE("an east gyro drift at the equator gives the closed-form static error growth", "[static_error_model]") {
  // Titterton & Weston 2004 sect. 12.3.2 (table 12.1), exact for this model at L = 0:
  //   phi_U = -(eps/Omega)(1 - cos Omega t),
  //   phi_E = eps/(omega_s^2 - Omega^2) (Omega sin Omega t - omega_s sin omega_s t),
  //   dL    = -(eps/Omega) sin Omega t - phi_E,   omega_s^2 = g / R_M.
  constexpr double kRelativeTolerance = 1e-8;  // Odeint relative tolerance 1e-11
  constexpr double kDrift = 0.01 * kDegPerHour;
  const StaticErrorSite site = wgs84_site(0.0);
  StaticErrorInputs inputs;
  inputs.gyro_error_n = Vector3(kDrift, 0.0, 0.0);
  const Trajectory trajectory = integrate(StaticErrorModel(site, inputs), StaticErrorVector::Zero(), 48.0 * 3600.0, 60.0);
  const double Omega = site.earth_rate;
  const double omega_s = std::sqrt(site.gravity / site.R_M_h);
  const double amplitude = kDrift / Omega;
  double worst = 0.0;
  for (std::size_t k = 0; k < trajectory.t.size(); ++k) {
    const double t = trajectory.t[k];
    const StaticErrorVector& x = trajectory.x[k];
    const double phi_E = kDrift / (omega_s * omega_s - Omega * Omega) * (Omega * std::sin(Omega * t) - omega_s * std::sin(omega_s * t));
    const double phi_U = -amplitude * (1.0 - std::cos(Omega * t));
    const double dL = -amplitude * std::sin(Omega * t) - phi_E;
    worst = std::max({worst, std::abs(x(I::phi) - phi_E), std::abs(x(I::phi + 2) - phi_U), std::abs(x(I::latitude) - dL)});
  }
  CHECK(worst < kRelativeTolerance * amplitude);
}

TEST_CASE("the Schuler oscillation turns at the Foucault rate Omega sin L", "[static_error_model]") {
  // Foucault pendulum behaviour of the Schuler loop (Titterton & Weston 2004 sect. 12.3.2): the
  // direction of the oscillation in the (dv_E, dv_N) plane turns at -Omega sin L (clockwise in the
  // northern hemisphere). Measured from the time series of a free oscillation (initial dv_E).
  constexpr double kRateTolerance = 1e-3;  // relative; the Earth-rate coupling perturbs the direction (~1e-4)
  for (const double latitude : {45.75 * kDeg, -60.0 * kDeg}) {
    const StaticErrorSite site = wgs84_site(latitude);
    StaticErrorVector x0 = StaticErrorVector::Zero();
    x0(I::dv) = 1.0;
    const Trajectory trajectory = integrate(StaticErrorModel(site, {}), x0, 48.0 * 3600.0, 60.0);
    // Direction of the oscillation, defined modulo pi, where the velocity is large enough.
    std::vector<double> t;
    std::vector<double> angle;
    for (std::size_t k = 0; k < trajectory.t.size(); ++k) {
      const StaticErrorVector& x = trajectory.x[k];
      if (std::hypot(x(I::dv), x(I::dv + 1)) < 0.5) continue;
      double a = std::atan2(x(I::dv + 1), x(I::dv));
      if (!angle.empty()) {  // unwrap modulo pi
        while (a - angle.back() > 0.5 * kPi) a -= kPi;
        while (a - angle.back() < -0.5 * kPi) a += kPi;
      }
      t.push_back(trajectory.t[k]);
      angle.push_back(a);
    }
    // Least-squares slope of angle(t).
    const double n = static_cast<double>(t.size());
    double st = 0, sa = 0, stt = 0, sta = 0;
    for (std::size_t k = 0; k < t.size(); ++k) {
      st += t[k];
      sa += angle[k];
      stt += t[k] * t[k];
      sta += t[k] * angle[k];
    }
    const double rate = (n * sta - st * sa) / (n * stt - st * st);
    const double foucault = site.earth_rate * std::sin(latitude);
    INFO("latitude " << latitude / kDeg << ": Foucault period " << 2 * kPi / std::abs(rate) / 3600.0 << " h, expected "
                     << 2 * kPi / std::abs(foucault) / 3600.0 << " h");
    CHECK(rate == Approx(-foucault).epsilon(kRateTolerance));
  }
}

TEST_CASE("mean tilt = accelerometer error / g", "[static_error_model]") {
  constexpr double kSteadyTolerance = 1e-12;   // relative: the constant solution stays put (Odeint round-off)
  constexpr double kMeanTolerance = 0.005;     // relative: time mean over 2 sidereal days from rest (~0.2 % left)
  const StaticErrorSite site = wgs84_site(45.75 * kDeg);
  StaticErrorInputs inputs;
  inputs.accel_error_n = Vector3(80.0 * kMicroG, -50.0 * kMicroG, 0.0);
  const StaticErrorModel model(site, inputs);
  const StaticErrorVector steady = model.accelerometer_steady_state();
  CHECK(steady(I::phi + 1) == Approx(inputs.accel_error_n.x() / site.gravity));
  CHECK(steady(I::phi + 0) == Approx(-inputs.accel_error_n.y() / site.gravity));
  CHECK(model.derivative(steady).norm() < 1e-20);

  // Started at the constant solution the errors stay there.
  const double duration = 2.0 * 2.0 * kPi / site.earth_rate;  // two sidereal days
  const Trajectory at_rest = integrate(model, steady, duration, 600.0);
  for (const StaticErrorVector& x : at_rest.x) {
    CHECK((x - steady).norm() < kSteadyTolerance * steady.norm());
  }
  // Started from zero the tilts oscillate about it (Schuler, Foucault, Earth rate): the time means.
  const Trajectory from_zero = integrate(model, StaticErrorVector::Zero(), duration, 10.0);
  StaticErrorVector mean = StaticErrorVector::Zero();
  for (const StaticErrorVector& x : from_zero.x) mean += x;
  mean /= static_cast<double>(from_zero.x.size());
  CHECK(mean(I::phi + 0) == Approx(steady(I::phi + 0)).epsilon(kMeanTolerance));
  CHECK(mean(I::phi + 1) == Approx(steady(I::phi + 1)).epsilon(kMeanTolerance));
}

TEST_CASE("no input, no error, bad arguments are refused", "[static_error_model]") {
  const StaticErrorModel model(wgs84_site(45.75 * kDeg), {});
  const Trajectory trajectory = integrate(model, StaticErrorVector::Zero(), 3600.0, 7.0);
  CHECK(trajectory.t.size() == 516);  // 0, 7, ..., 3605 > 3600: 0..514 * 7 and the end point 3600
  CHECK(trajectory.t.back() == 3600.0);
  for (const StaticErrorVector& x : trajectory.x) CHECK(x.norm() == 0.0);
  const auto ignore = [](double, const StaticErrorVector&) {};
  CHECK_THROWS_AS(integrate_static_errors(model, StaticErrorVector::Zero(), 10.0, 0.0, ignore), std::invalid_argument);
  CHECK_THROWS_AS(integrate_static_errors(model, StaticErrorVector::Zero(), -1.0, 1.0, ignore), std::invalid_argument);
}
