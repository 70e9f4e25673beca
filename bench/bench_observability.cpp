// Observability analysis benchmarks: the full analysis of the shipped 19-position
// sequence (information matrix, PWCS / SOM, covariance analysis) must take under 2 s; also its
// parts, to see where the time goes.
#include <benchmark/benchmark.h>

#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/observability/nominal_linearisation.hpp"
#include "sinscal/observability/observability.hpp"

namespace {

const sinscal::TurntableTrajectory& imupos19() {
  static const sinscal::TurntableTrajectory trajectory =
      sinscal::io::load_trajectory(std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/imupos19.json");
  return trajectory;
}

sinscal::CalibrationConfig config_for(sinscal::Observation observe) {
  sinscal::CalibrationConfig config;
  config.observe = observe;
  config.site = imupos19().sequence().site;
  config.gravity = imupos19().sequence().gravity;
  return config;
}

// The whole analysis, as `sinscal observability` runs it. Target: < 2 s.
void BM_Imupos19FullAnalysis(benchmark::State& state) {
  const sinscal::CalibrationConfig config = config_for(state.range(0) == 0 ? sinscal::Observation::velocity
                                                                           : sinscal::Observation::velocity_attitude);
  for (auto _ : state) {
    const sinscal::ObservabilityReport report = sinscal::analyse_observability(imupos19(), config);
    benchmark::DoNotOptimize(report.information.rank);
  }
  state.SetLabel(state.range(0) == 0 ? "velocity" : "velocity+attitude");
}
BENCHMARK(BM_Imupos19FullAnalysis)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The information matrix alone (no PWCS, no covariance recursion).
void BM_Imupos19InformationOnly(benchmark::State& state) {
  const sinscal::CalibrationConfig config = config_for(sinscal::Observation::velocity);
  sinscal::ObservabilityOptions options;
  options.pwcs = false;
  options.covariance_analysis = false;
  for (auto _ : state) {
    const sinscal::ObservabilityReport report = sinscal::analyse_observability(imupos19(), config, options);
    benchmark::DoNotOptimize(report.information.rank);
  }
}
BENCHMARK(BM_Imupos19InformationOnly)->Unit(benchmark::kMillisecond);

// One linearisation point: kinematics and Simpson increments of one sample.
void BM_NominalErrorModelPoint(benchmark::State& state) {
  const sinscal::TurntableTrajectory& trajectory = imupos19();
  const std::size_t k = trajectory.segments()[1].sample_begin + 100;  // inside the first rotation
  for (auto _ : state) {
    benchmark::DoNotOptimize(sinscal::nominal_error_model_point(trajectory, k));
  }
}
BENCHMARK(BM_NominalErrorModelPoint);

}  // namespace

BENCHMARK_MAIN();
