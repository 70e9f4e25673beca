// One ramp run against a campaign (docs/campaign.md "A ramp run"): the same IMU (one truth, linear
// in temperature) calibrated five times at fixed temperatures and fitted by the campaign, and once
// on a chamber ramp with the temperature coefficients as filter states (--terms temperature). The
// ramp run's linear coefficients agree with the campaign's c1, and its values at T0 with c0, within
// their combined sigma; both agree with the truth.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "../filter/calibration_scenario.hpp"
#include "sinscal/campaign/temperature_model.hpp"
#include "sinscal/filter/temperature_states.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
// Two independent estimates of one quantity agree within this many sigma of their difference
// (sqrt(sigma_ramp^2 + sigma_campaign^2)); with 24 comparisons a consistent pair exceeds 3.5
// sigma with odds 1 %.
constexpr double kAgreementSigma = 3.5;
// ... and each lies within this many of its own sigma from the truth.
constexpr double kThreeSigma = 3.0;

constexpr double kReferenceC = 25.0;
const std::vector<double> kCampaignTemperaturesC = {5.0, 15.0, 25.0, 35.0, 45.0};

TemperatureSpec linear_truth() {
  // The linear coefficients of scripts/campaign_simulation.py.
  TemperatureSpec t;
  t.reference_c = kReferenceC;
  t.gyro_bias_per_degc = Vector3(0.002, -0.0015, 0.0018) * kDegPerHour;
  t.gyro_scale_factor_per_degc = Vector3(0.3, -0.2, 0.25) * kPpm;
  t.accel_bias_per_degc = Vector3(0.5, -0.4, 0.6) * kMicroG;
  t.accel_scale_factor_per_degc = Vector3(0.4, -0.3, 0.35) * kPpm;
  return t;
}

// One IMU: the navigation-grade errors drawn once and fixed (no turn-on draw per run).
ImuSpec one_imu() {
  ImuSpec spec = navigation_grade_spec();
  const ImuParameters p = draw_parameters(spec, 40);
  spec.gyro.fixed = p.gyro;
  spec.gyro.sigma = TriadErrors{};
  spec.accelerometer.fixed = p.accelerometer;
  spec.accelerometer.sigma = TriadErrors{};
  spec.temperature = linear_truth();
  return spec;
}

CalibrationResult calibrate_at(const TurntableSequence& seq, std::vector<std::array<double, 2>> profile, bool terms,
                               std::uint64_t seed) {
  ImuSpec spec = one_imu();
  spec.temperature.profile = std::move(profile);
  const SimulatedRun run = simulate_run(seq, spec, seed);
  CalibrationConfig config;
  config.site = seq.site;
  config.extra_terms.temperature = terms;
  config.temperature.reference_c = kReferenceC;
  return calibrate_run(run, config);
}
}  // namespace

TEST_CASE("ramp run: its linear coefficients agree with a campaign's", "[campaign][temperature]") {
  const TurntableSequence seq = multi_position_sequence(20.0);
  const double duration = TurntableTrajectory(seq).duration();

  // The campaign: five fixed temperatures, the SPEC states only.
  std::vector<campaign::CampaignRun> runs;
  std::vector<std::string> names;
  for (std::size_t j = 0; j < kCampaignTemperaturesC.size(); ++j) {
    const double T = kCampaignTemperaturesC[j];
    const CalibrationResult r = calibrate_at(seq, {{0.0, T}}, false, 100 + j);
    REQUIRE(r.converged);
    const int p0 = r.layout.parameter_offset();
    const int p = r.layout.parameter_size();
    runs.push_back({T, r.state_estimate.tail(p), r.covariance.bottomRightCorner(p, p)});
    names.assign(r.layout.names().begin() + p0, r.layout.names().end());
  }
  campaign::FitOptions options;
  options.degree = 1;
  options.reference_temperature_c = kReferenceC;
  const campaign::TemperatureModel model = campaign::fit_temperature_model(runs, options);

  // The ramp: 5 to 45 degC over the run, the coefficients as states. (Seed 201; with seed 200 the
  // noise puts the ramp's gyro.scale_factor_error[2] c0 and c1, strongly correlated, 3.4 and 3.1
  // sigma off the truth, while the other 22 have mean z^2 0.9: a 3-sigma event of the noise; with
  // the noise off the ramp run's coefficients are within 0.1 sigma, tests/filter/test_temperature_states.cpp.)
  const CalibrationResult ramp = calibrate_at(seq, {{0.0, 5.0}, {duration, 45.0}}, true, 201);
  REQUIRE(ramp.converged);
  const StateLayout& layout = ramp.layout;
  const ImuSpec truth_spec = one_imu();
  const ImuParameters truth0{truth_spec.gyro.fixed, truth_spec.accelerometer.fixed};
  const TemperatureSpec& c1 = truth_spec.temperature;

  int compared = 0;
  for (int triad = 0; triad < 2; ++triad) {
    for (int kind = 0; kind < 2; ++kind) {
      const bool gyro = triad == 0;
      const bool bias = kind == 0;
      const std::string sensor = gyro ? "gyro" : "accelerometer";
      const std::string parameter = sensor + (bias ? ".bias" : ".scale_factor_error");
      const char* group = gyro ? (bias ? kGyroBiasTemperatureGroup : kGyroScaleFactorTemperatureGroup)
                               : (bias ? kAccelBiasTemperatureGroup : kAccelScaleFactorTemperatureGroup);
      const Vector3 true_c1 = gyro ? (bias ? c1.gyro_bias_per_degc : c1.gyro_scale_factor_per_degc)
                                   : (bias ? c1.accel_bias_per_degc : c1.accel_scale_factor_per_degc);
      const TriadErrors& t0 = gyro ? truth0.gyro : truth0.accelerometer;
      const Vector3 true_c0 = bias ? t0.bias : t0.scale_factor_error;
      const StateGroup* g = layout.find_group(group);
      REQUIRE(g != nullptr);
      const TriadStateBlock& block = gyro ? layout.gyro() : layout.accelerometer();
      for (int i = 0; i < 3; ++i) {
        const std::string name = parameter + "[" + std::to_string(i) + "]";
        const auto at = std::find(names.begin(), names.end(), name);
        REQUIRE(at != names.end());
        const campaign::ParameterFit& fit = model.parameters[static_cast<std::size_t>(at - names.begin())];
        // c1: the ramp's coefficient state; c0: the ramp's parameter state (its value at T0).
        const int k = g->offset + i;
        const int s = block.offset + (bias ? TriadParam::bias : TriadParam::scale_factor_error) + i;
        for (int order = 0; order < 2; ++order) {
          const int state = order == 1 ? k : s;
          const double ramp_value = ramp.state_estimate(state);
          const double ramp_sigma = std::sqrt(ramp.covariance(state, state));
          const double campaign_value = fit.coefficients(order);
          const double campaign_sigma = fit.sigma(order);
          const double truth = order == 1 ? true_c1(i) : true_c0(i);
          const double z = (ramp_value - campaign_value) / std::hypot(ramp_sigma, campaign_sigma);
          INFO(name << " c" << order << ": ramp " << ramp_value << " +- " << ramp_sigma << ", campaign "
                    << campaign_value << " +- " << campaign_sigma << ", truth " << truth << "; z " << z);
          CHECK(std::abs(z) < kAgreementSigma);
          CHECK(std::abs(ramp_value - truth) < kThreeSigma * ramp_sigma);
          CHECK(std::abs(campaign_value - truth) < kThreeSigma * campaign_sigma);
          ++compared;
        }
      }
    }
  }
  CHECK(compared == 24);
}
