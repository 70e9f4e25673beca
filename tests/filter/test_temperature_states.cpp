// The first-order temperature coefficients as filter states (filter/temperature_states.hpp): their
// columns of F against finite differences of the compensation, a simulated ramp run that recovers
// them within 3 sigma, and a constant-temperature run that does not see them (each coefficient
// collinear with its bias or scale factor).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "calibration_scenario.hpp"
#include "sinscal/filter/replay.hpp"
#include "sinscal/filter/temperature_states.hpp"
#include "sinscal/io/calibration_result.hpp"
#include "sinscal/io/term_names.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
// The acceptance criterion for a consistent filter.
constexpr double kThreeSigma = 3.0;
// Central differences of the compensation (bias: linear; scale factor: 1 / (1 + k), whose second
// derivative makes the O(h^2) error ~(h dT)^2 ~ 1e-10 relative at h = 1e-3 prior sigma): agreement
// to 1e-7 of the column's largest entry.
constexpr double kFiniteDifferenceTolerance = 1e-7;
// Without noise the model is exact (the simulator's errors at each sample's temperature are what
// the filter compensates): every parameter within this fraction of its sigma (measured: 0.1).
constexpr double kNoiseFreeSigma = 0.25;
// A coefficient is collinear with its bias / scale factor when their correlation is beyond this:
// at a constant temperature only b0 + b1 (T - T0) is seen, so the posterior of the pair lies
// along that line.
constexpr double kCollinear = 0.99;

// The campaign's truth (scripts/campaign_simulation.py, the linear coefficients c1).
TemperatureSpec campaign_coefficients() {
  TemperatureSpec t;
  t.reference_c = 25.0;
  t.gyro_bias_per_degc = Vector3(0.002, -0.0015, 0.0018) * kDegPerHour;
  t.gyro_scale_factor_per_degc = Vector3(0.3, -0.2, 0.25) * kPpm;
  t.accel_bias_per_degc = Vector3(0.5, -0.4, 0.6) * kMicroG;
  t.accel_scale_factor_per_degc = Vector3(0.4, -0.3, 0.35) * kPpm;
  return t;
}

// The truth of the four groups in the layout's state coordinates.
Eigen::VectorXd coefficient_truth(const StateLayout& layout, const TemperatureSpec& t) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.size());
  x.segment<3>(layout.find_group(kGyroBiasTemperatureGroup)->offset) = t.gyro_bias_per_degc;
  x.segment<3>(layout.find_group(kGyroScaleFactorTemperatureGroup)->offset) = t.gyro_scale_factor_per_degc;
  x.segment<3>(layout.find_group(kAccelBiasTemperatureGroup)->offset) = t.accel_bias_per_degc;
  x.segment<3>(layout.find_group(kAccelScaleFactorTemperatureGroup)->offset) = t.accel_scale_factor_per_degc;
  return x;
}

const char* const kGroups[] = {kGyroBiasTemperatureGroup, kGyroScaleFactorTemperatureGroup, kAccelBiasTemperatureGroup,
                               kAccelScaleFactorTemperatureGroup};

CalibrationConfig temperature_config(const TurntableSequence& seq) {
  CalibrationConfig config;
  config.site = seq.site;
  config.extra_terms = io::parse_imu_extra_terms("temperature");
  return config;
}

SimulatedRun run_with_profile(const TurntableSequence& seq, std::vector<std::array<double, 2>> profile, std::uint64_t seed,
                              bool noise = true) {
  ImuSpec spec = navigation_grade_spec();
  spec.temperature = campaign_coefficients();
  spec.temperature.profile = std::move(profile);
  return simulate_run(seq, spec, seed, noise);
}

// Estimate minus truth over the parameter states: the triads against the truth at T0 (the draw),
// the coefficients against the spec's.
Eigen::VectorXd ramp_error(const CalibrationResult& result, const SimulatedRun& run) {
  const StateLayout& layout = result.layout;
  Eigen::VectorXd error = parameter_error(result, run.truth);
  const Eigen::VectorXd truth = coefficient_truth(layout, campaign_coefficients());
  const int p0 = layout.parameter_offset();
  for (const char* name : kGroups) {
    const StateGroup* g = layout.find_group(name);
    error.segment<3>(g->offset - p0) = result.state_estimate.segment<3>(g->offset) - truth.segment<3>(g->offset);
  }
  return error;
}
}  // namespace

TEST_CASE("temperature: the term's name, outside \"all\"", "[temperature]") {
  CHECK(io::parse_imu_extra_terms("temperature").temperature);
  CHECK(io::to_string(io::parse_imu_extra_terms("temperature")) == "temperature");
  CHECK_FALSE(io::parse_imu_extra_terms("all").temperature);
  CalibrationConfig config;
  config.extra_terms.temperature = true;
  const StateLayout layout = calibration_layout(config);
  CHECK(layout.size() == kSpecFullModelStates + 12);
  CHECK(layout.names().back() == "accelerometer.scale_factor_temperature_coefficient[2]");
}

TEST_CASE("temperature: the coefficients' columns of F against finite differences", "[temperature]") {
  CalibrationConfig config;
  config.extra_terms.temperature = true;
  config.initial.gyro.bias = Vector3(0.02, -0.01, 0.03) * kDegPerHour;
  config.initial.gyro.scale_factor_error = Vector3(40, -25, 60) * kPpm;
  config.initial.gyro.installation << 0, 20, -15, 12, 0, 30, -25, 10, 0;
  config.initial.gyro.installation *= kArcsec;
  config.initial.accel.bias = Vector3(80, -50, 40) * kMicroG;
  config.initial.accel.scale_factor_error = Vector3(-30, 50, 20) * kPpm;
  config.initial.accel.installation << 0, -18, 22, 14, 0, -11, 9, 16, 0;
  config.initial.accel.installation *= kArcsec;
  const StateLayout layout = calibration_layout(config);
  ClosedLoopEstimate estimate(layout, config);
  // Coefficients of a few times the campaign's (feed_back subtracts the correction).
  const TemperatureSpec c = campaign_coefficients();
  estimate.feed_back(-3.0 * coefficient_truth(layout, c));

  const Geodetic site{45.75 * kDeg, 126.63 * kDeg, 150.0};
  ReplayInterval interval;
  ErrorModelPoint& point = interval.point;
  point.C_n_b = exp_so3(Vector3(0.3, -0.2, 0.5));
  point.earth = earth_terms(GravityModel{}, site, Vector3::Zero());
  point.f_ib_n = Vector3(0.0, 0.0, 9.8);
  point.dt = 0.01;
  point.dtheta_meas = Vector3(0.004, -0.002, 0.003);
  point.dv_meas = Vector3(0.02, -0.03, 0.097);
  const double dT = 17.5;
  interval.temperature_offset = dT;
  const ErrorDynamics F = interval_dynamics(layout, interval, estimate);

  // The compensated rate and specific force with the triads' errors at T written out:
  // e(T) = e0 + c dT with c the state vector's coefficients.
  const auto compensated = [&](const Eigen::VectorXd& state) {
    TriadErrors g = estimate.gyro();
    TriadErrors a = estimate.accelerometer();
    g.bias += state.segment<3>(layout.find_group(kGyroBiasTemperatureGroup)->offset) * dT;
    g.scale_factor_error += state.segment<3>(layout.find_group(kGyroScaleFactorTemperatureGroup)->offset) * dT;
    a.bias += state.segment<3>(layout.find_group(kAccelBiasTemperatureGroup)->offset) * dT;
    a.scale_factor_error += state.segment<3>(layout.find_group(kAccelScaleFactorTemperatureGroup)->offset) * dT;
    // phi_dot = ... - C_n_b omega_est, dv_dot = ... + C_n_b f_est (error = estimate - truth).
    Vector6 out;
    out.head<3>() = -point.C_n_b * compensate_increment(g, point.dtheta_meas, point.dt) / point.dt;
    out.tail<3>() = point.C_n_b * compensate_increment(a, point.dv_meas, point.dt) / point.dt;
    return out;
  };
  const Eigen::VectorXd state = estimate.state();
  const int p0 = layout.parameter_offset();
  for (const char* name : kGroups) {
    const StateGroup* group = layout.find_group(name);
    for (int i = 0; i < 3; ++i) {
      const int s = group->offset + i;
      const double h = 1e-3 * group->prior_sigma(i);
      Eigen::VectorXd plus = state;
      Eigen::VectorXd minus = state;
      plus(s) += h;
      minus(s) -= h;
      const Vector6 numeric = (compensated(plus) - compensated(minus)) / (2.0 * h);
      const Vector6 analytic = F.F_np.col(s - p0);
      INFO(layout.names()[static_cast<std::size_t>(s)] << ": analytic " << analytic.transpose() << ", numeric "
                                                        << numeric.transpose());
      REQUIRE(numeric.cwiseAbs().maxCoeff() > 0.0);
      CHECK((analytic - numeric).cwiseAbs().maxCoeff() <= kFiniteDifferenceTolerance * numeric.cwiseAbs().maxCoeff());
    }
  }
}

TEST_CASE("temperature: a ramp run recovers the linear coefficients within 3 sigma", "[temperature]") {
  const TurntableSequence seq = multi_position_sequence(20.0);
  const double duration = TurntableTrajectory(seq).duration();
  // A chamber ramp from 10 to 40 degC over the run (T0 = 25 at its middle).
  const SimulatedRun run = run_with_profile(seq, {{0.0, 10.0}, {duration, 40.0}}, 31);
  const CalibrationConfig config = temperature_config(seq);
  const CalibrationResult result = calibrate_run(run, config);
  REQUIRE(result.converged);
  const StateLayout& layout = result.layout;
  const int p0 = layout.parameter_offset();
  const Eigen::VectorXd error = ramp_error(result, run);
  const Eigen::VectorXd sigma = result.covariance.diagonal().tail(layout.parameter_size()).cwiseSqrt();
  for (int i = 0; i < error.size(); ++i) {
    INFO(layout.names()[static_cast<std::size_t>(i + p0)] << ": error " << error(i) << ", sigma " << sigma(i));
    CHECK(std::abs(error(i)) < kThreeSigma * sigma(i));
  }
  // The run sees every coefficient: its sigma is below a tenth of the prior (verdict "observable").
  for (const io::DirectionObservability& d : io::observability_of_result(result, config)) {
    if (d.name.find("temperature_coefficient") == std::string::npos) continue;
    INFO(d.name << ": posterior / prior " << d.ratio);
    CHECK(d.verdict == io::Verdict::observable);
  }
}

TEST_CASE("temperature: without noise a ramp run's estimates are exact", "[temperature]") {
  const TurntableSequence seq = multi_position_sequence(20.0);
  const double duration = TurntableTrajectory(seq).duration();
  const SimulatedRun run = run_with_profile(seq, {{0.0, 10.0}, {duration, 40.0}}, 34, false);
  const CalibrationResult result = calibrate_run(run, temperature_config(seq));
  REQUIRE(result.converged);
  const Eigen::VectorXd error = ramp_error(result, run);
  const Eigen::VectorXd sigma = result.covariance.diagonal().tail(result.layout.parameter_size()).cwiseSqrt();
  for (int i = 0; i < error.size(); ++i) {
    INFO(result.layout.names()[static_cast<std::size_t>(i + NavIdx::size)] << ": error / sigma " << error(i) / sigma(i));
    CHECK(std::abs(error(i)) < kNoiseFreeSigma * sigma(i));
  }
}

TEST_CASE("temperature: at a constant temperature a coefficient is collinear with its bias", "[temperature]") {
  const TurntableSequence seq = multi_position_sequence(20.0);
  const double held_c = 30.0;  // T - T0 = 5 degC, all run long
  const SimulatedRun run = run_with_profile(seq, {{0.0, held_c}}, 32);
  const CalibrationConfig config = temperature_config(seq);
  const CalibrationResult result = calibrate_run(run, config);
  REQUIRE(result.converged);
  const StateLayout& layout = result.layout;
  const double dT = held_c - config.temperature.reference_c;
  const TemperatureSpec c = campaign_coefficients();
  const ImuParameters at_held = parameters_at_temperature(run.truth, c, held_c);
  // The coefficients learn nothing (posterior over prior above a half: verdict "unobservable") ...
  int coefficients = 0;
  for (const io::DirectionObservability& d : io::observability_of_result(result, config)) {
    if (d.name.find("temperature_coefficient") == std::string::npos) continue;
    ++coefficients;
    INFO(d.name << ": posterior / prior " << d.ratio);
    CHECK(d.verdict == io::Verdict::unobservable);
  }
  CHECK(coefficients == 12);
  // ... because each lies along its parameter: only b0 + b1 dT is determined, and it is the truth
  // at the run's temperature within 3 sigma.
  const Eigen::MatrixXd& P = result.covariance;
  for (const char* name : kGroups) {
    const StateGroup* g = layout.find_group(name);
    const bool gyro = std::string(name).rfind("gyro", 0) == 0;
    const bool bias = std::string(name).find("bias") != std::string::npos;
    const TriadStateBlock& block = gyro ? layout.gyro() : layout.accelerometer();
    const TriadErrors& truth = gyro ? at_held.gyro : at_held.accelerometer;
    for (int i = 0; i < 3; ++i) {
      const int k = g->offset + i;
      const int p = block.offset + (bias ? TriadParam::bias : TriadParam::scale_factor_error) + i;
      const double rho = P(k, p) / std::sqrt(P(k, k) * P(p, p));
      const double value = result.state_estimate(p) + dT * result.state_estimate(k);
      const double value_sigma = std::sqrt(P(p, p) + 2.0 * dT * P(k, p) + dT * dT * P(k, k));
      const double true_value = bias ? truth.bias(i) : truth.scale_factor_error(i);
      INFO(layout.names()[static_cast<std::size_t>(k)] << ": correlation with its parameter " << rho << ", value at "
                                                       << held_c << " degC off by " << (value - true_value) / value_sigma
                                                       << " sigma");
      CHECK(rho < -kCollinear);
      CHECK(std::abs(value - true_value) < kThreeSigma * value_sigma);
    }
  }
}

TEST_CASE("temperature: a sample without a temperature is refused", "[temperature]") {
  const TurntableSequence seq = multi_position_sequence(2.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 33);  // no profile: temperature_c NaN
  CHECK_THROWS_WITH(calibrate_run(run, temperature_config(seq)), Catch::Contains("has no temperature"));
}
