// One score of a candidate program by the design scorer (design/scorer.hpp) against the full
// covariance analysis it replaces in the search (imupos19, 2442 s), and the cost per candidate of a
// search on the three-axis table at imupos19's duration: the cached scorer (CachedScorer, the
// default) against the stepwise one of before issue 28, the same search in one run, and the ratio.
// Run: build/bench/bench_design.
#include <benchmark/benchmark.h>

#include <ctime>
#include <string>

#include "sinscal/design/scorer.hpp"
#include "sinscal/design/search.hpp"
#include "sinscal/runs/table_json.hpp"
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

// The search from imupos19 on the three-axis table (as `sinscal design --duration "2442 s"`), its
// candidates scored stepwise and cached; counters: CPU ms per candidate of each and their ratio.
void BM_SearchPerCandidate(benchmark::State& state) {
  const sinscal::TurntableSequence baseline = imupos19();
  sinscal::design::Table table =
      sinscal::runs::load_table(std::string(SINSCAL_SOURCE_DIR) + "/data/tables/three_axis.json").table;
  table.site = baseline.site;
  table.gravity = baseline.gravity;
  table.rate_hz = baseline.rate_hz;
  sinscal::CalibrationConfig config;
  config.site = baseline.site;
  config.observe = state.range(0) ? sinscal::Observation::velocity_attitude : sinscal::Observation::velocity;
  const sinscal::design::ScoringModel model = sinscal::design::scoring_model(config);
  sinscal::design::SearchOptions options;
  options.duration = 2442.0;
  options.evaluations = static_cast<int>(state.range(1));
  options.start = sinscal::design::program_of(table, baseline);
  const auto per_candidate = [&](bool cached) {
    options.cached_scorer = cached;
    // CPU time (the search is single-threaded): the VM is shared, wall time would count the others' jobs.
    const std::clock_t start = std::clock();
    const sinscal::design::SearchResult r = sinscal::design::search_program(table, model, {}, options);
    benchmark::DoNotOptimize(r.score.worst_ratio);
    return 1000.0 * static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC / r.evaluations;
  };
  for (auto _ : state) {
    const double stepwise = per_candidate(false);
    const double cached = per_candidate(true);
    state.counters["stepwise_ms"] = stepwise;
    state.counters["cached_ms"] = cached;
    state.counters["speedup"] = stepwise / cached;
  }
}
BENCHMARK(BM_SearchPerCandidate)->Args({1, 300})->Args({0, 300})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
