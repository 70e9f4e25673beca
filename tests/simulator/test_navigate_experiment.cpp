// The navigate experiment: the nonlinear mechanization and the linear error model agree,
// `full` leaves no error, and the sensor errors are the exact residual of the compensation.
#include <catch2/catch.hpp>
#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "sinscal/io/option_names.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/navigate_experiment.hpp"

using namespace sinscal;

namespace {

using sinscal::units::kPi;
using sinscal::units::kDeg;
constexpr double kArcmin = kDeg / 60.0;

/// The installation matrices of data/params/navigation_grade_example.json [arcmin]: realistic
/// arcminute errors with all six entries non-zero.
Matrix3 gyro_installation() {
  Matrix3 dC;
  dC << 0.0, -2.2, 1.1, 2.8, 0.0, -1.5, -0.9, 3.2, 0.0;
  return dC * kArcmin;
}
Matrix3 accelerometer_installation() {
  Matrix3 dC;
  dC << 0.0, 1.8, -2.6, -1.2, 0.0, 2.1, 3.4, -0.7, 0.0;
  return dC * kArcmin;
}

const char* figure_name(NavigationFigure figure) {
  static const char* const kNames[] = {"pitch", "roll", "yaw", "v_east", "v_north", "latitude", "longitude", "position"};
  return kNames[static_cast<int>(figure)];
}

std::string describe(const NavigationErrors& nonlinear, const NavigationErrors& linear) {
  std::ostringstream text;
  text.precision(6);
  for (const NavigationFigure figure : kNavigationFigures) {
    text << figure_name(figure) << ": nonlinear " << figure_value(nonlinear, figure) << ", linear "
         << figure_value(linear, figure) << "\n";
  }
  return text.str();
}

}  // namespace

TEST_CASE("the compensation error is the exact residual (I + dC_model)(I + dC)^-1 - I", "[navigate]") {
  constexpr double kRoundOff = 1e-15;          // O(1) matrices of 3x3 products
  constexpr double kSecondOrder = 1e-6;        // |E + (dC - dC_model)| ~ |dC|^2 ~ (1e-3)^2
  const Matrix3 dC = gyro_installation();
  for (const InstallationModel model : kInstallationModels) {
    const Matrix3 dC_model = installation_model_matrix(dC, model);
    const Matrix3 E = compensation_error_matrix(dC, dC_model);
    const Matrix3 reference = (Matrix3::Identity() + dC_model) * (Matrix3::Identity() + dC).inverse() - Matrix3::Identity();
    CHECK((E - reference).norm() < kRoundOff);
    CHECK((E + installation_residual(dC, model)).norm() < kSecondOrder);
  }
  CHECK(compensation_error_matrix(dC, dC).norm() == 0.0);  // full: exactly zero
}

TEST_CASE("full compensation leaves no navigation error", "[navigate][slow]") {
  // The nonlinear run is then fed the exact increments of a body at rest: what remains is the
  // mechanization's own error (required: below 0.01 arcsec and 1 m per hour) and round-off.
  constexpr double kAttitudeZero = 1e-3 * kArcmin / 60.0;  // [rad] 1e-3 arcsec
  constexpr double kVelocityZero = 1e-5;                   // [m/s]
  constexpr double kPositionZero = 0.1;                    // [m]
  NavigateConfig config;  // 45.75 deg N, 48 h, 100 Hz
  const CompensationErrors errors = compensation_errors(gyro_installation(), accelerometer_installation(), InstallationModel::full);
  CHECK(errors.gyro.norm() == 0.0);
  CHECK(errors.accelerometer.norm() == 0.0);
  const NavigationRun nonlinear = navigate_nonlinear(config, errors);
  const NavigationRun linear = navigate_linear(config, errors);
  INFO(describe(nonlinear.peak, linear.peak));
  for (const NavigationFigure figure : {NavigationFigure::pitch, NavigationFigure::roll, NavigationFigure::yaw}) {
    CHECK(figure_value(nonlinear.peak, figure) < kAttitudeZero);
    CHECK(figure_value(linear.peak, figure) == 0.0);
  }
  CHECK(nonlinear.peak.v_east < kVelocityZero);
  CHECK(nonlinear.peak.v_north < kVelocityZero);
  CHECK(nonlinear.peak.position < kPositionZero);
  CHECK(linear.peak.position == 0.0);
}

TEST_CASE("the nonlinear mechanization and the linear error model agree within 1 %", "[navigate][agreement][slow]") {
  // Required: every reported figure within 1 % for realistic (arcminute) errors. Measured agreement
  // is ~1e-3: the linearisation neglects terms of relative size |phi| ~ 1e-4 and v^2/(g R) ~ 1e-7,
  // and the transport-rate/Coriolis terms of the nonlinear velocity (|v| / (Omega R) ~ 3e-3).
  constexpr double kAgreement = 0.01;
  NavigateConfig config;  // 45.75 deg N, 48 h
  for (const InstallationModel model : {InstallationModel::misalignment, InstallationModel::lower_triangular}) {
    const CompensationErrors errors = compensation_errors(gyro_installation(), accelerometer_installation(), model);
    const NavigationRun nonlinear = navigate_nonlinear(config, errors);
    const NavigationRun linear = navigate_linear(config, errors);
    INFO(io::installation_model_name(model) << "\n" << describe(nonlinear.peak, linear.peak));
    for (const NavigationFigure figure : kNavigationFigures) {
      INFO(figure_name(figure));
      CHECK(figure_value(nonlinear.peak, figure) > 0.0);
      CHECK(relative_difference(figure_value(nonlinear.peak, figure), figure_value(linear.peak, figure), 0.0) < kAgreement);
    }
  }
}

TEST_CASE("series: one row a minute from 0 to the end on the same grid both ways", "[navigate]") {
  NavigateConfig config;
  config.duration = 2.0 * 3600.0 + 30.0;  // not a whole number of minutes: the end point is added
  config.site.latitude = -30.0 * kDeg;
  const CompensationErrors errors = compensation_errors(gyro_installation(), accelerometer_installation(), InstallationModel::lower_triangular);
  const NavigationRun nonlinear = navigate_nonlinear(config, errors);
  const NavigationRun linear = navigate_linear(config, errors);
  REQUIRE(nonlinear.series.size() == 122);  // 0, 60, ..., 7200, 7230
  REQUIRE(linear.series.size() == nonlinear.series.size());
  for (std::size_t k = 0; k < nonlinear.series.size(); ++k) {
    CHECK(nonlinear.series[k].t == Approx(linear.series[k].t).margin(1e-9));
    if (k + 1 < nonlinear.series.size()) CHECK(nonlinear.series[k].t == Approx(60.0 * static_cast<double>(k)).margin(1e-9));
  }
  CHECK(nonlinear.series.back().t == Approx(7230.0).margin(1e-9));
  CHECK(nonlinear.series.front().position == 0.0);
  // The peak is the largest absolute value over the run (at least that of every series row).
  for (const NavigationErrors& e : nonlinear.series) {
    CHECK(std::abs(e.pitch) <= nonlinear.peak.pitch);
    CHECK(e.position <= nonlinear.peak.position);
  }
}

TEST_CASE("bad experiment settings are refused", "[navigate]") {
  const CompensationErrors errors;
  NavigateConfig config;
  config.duration = 0.0;
  CHECK_THROWS_AS(navigate_nonlinear(config, errors), std::invalid_argument);
  config = NavigateConfig{};
  config.series_interval = 1.5;  // not a multiple of the 1 s evaluation interval
  CHECK_THROWS_AS(navigate_linear(config, errors), std::invalid_argument);
  config = NavigateConfig{};
  config.evaluation_interval = 0.015;  // not a whole number of 0.01 s samples
  CHECK_THROWS_AS(navigate_nonlinear(config, errors), std::invalid_argument);
  config = NavigateConfig{};
  config.site.latitude = 90.0 * kDeg;
  CHECK_THROWS_AS(navigate_nonlinear(config, errors), std::invalid_argument);
}
