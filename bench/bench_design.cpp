// One score of a candidate program by the design scorer (design/scorer.hpp) against the full
// covariance analysis it replaces in the search: imupos19 (2442 s) and the same program stretched
// to 40 min of dwells. Run: build/bench/bench_design.
#include <benchmark/benchmark.h>

#include <string>

#include "sinscal/design/scorer.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/observability/observability.hpp"

namespace {

sinscal::TurntableSequence imupos19() {
  return sinscal::io::load_sequence(std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/imupos19.json");
}

void BM_DesignScore(benchmark::State& state) {
  const sinscal::TurntableTrajectory trajectory(imupos19());
  sinscal::CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.observe = state.range(0) ? sinscal::Observation::velocity_attitude : sinscal::Observation::velocity;
  const sinscal::design::ScoringModel model = sinscal::design::scoring_model(config);
  for (auto _ : state) {
    benchmark::DoNotOptimize(sinscal::design::predict_covariance(model, trajectory));
  }
}
BENCHMARK(BM_DesignScore)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_FullCovarianceAnalysis(benchmark::State& state) {
  const sinscal::TurntableTrajectory trajectory(imupos19());
  sinscal::CalibrationConfig config;
  config.site = trajectory.sequence().site;
  sinscal::ObservabilityOptions options;
  options.pwcs = false;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sinscal::analyse_observability(trajectory, config, options));
  }
}
BENCHMARK(BM_FullCovarianceAnalysis)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
