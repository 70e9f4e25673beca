// Strapdown mechanization speed: steps per second, and the pieces of one step.
// Target: 3 x 48 h at 100 Hz = 51.8 M steps in under 5 s on one core, ~96 ns per step.
#include <benchmark/benchmark.h>

#include <cmath>

#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/strapdown.hpp"

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kDt = 0.01;

sinscal::NavState static_state() {
  sinscal::NavState s;
  s.q_n_b = sinscal::Quaternion(Eigen::AngleAxisd(0.3, sinscal::Vector3(1.0, 2.0, 3.0).normalized()));
  s.position = sinscal::Geodetic{45.75 * kDeg, 126.63 * kDeg, 0.0};
  return s;
}

// Static navigation as in `sinscal navigate`: integrated position, fixed height, coning/sculling on.
void BM_StrapdownStep(benchmark::State& bench, sinscal::PositionMode mode) {
  const sinscal::NavState initial = static_state();
  sinscal::StrapdownConfig config;
  config.position_mode = mode;
  sinscal::Strapdown ins(config, initial);
  const sinscal::EarthTerms earth = sinscal::earth_terms({}, initial.position, sinscal::Vector3::Zero());
  const sinscal::Vector3 dtheta = initial.q_n_b.conjugate() * earth.omega_ie_n * kDt;
  const sinscal::Vector3 dv = initial.q_n_b.conjugate() * (-earth.g_n) * kDt + sinscal::Vector3(1e-6, 0.0, 0.0);
  for (auto _ : bench) {
    ins.step(dtheta, dv, kDt);
    benchmark::DoNotOptimize(ins.state());
  }
  bench.SetItemsProcessed(bench.iterations());
  bench.counters["ns_per_step"] =
      benchmark::Counter(static_cast<double>(bench.iterations()), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_StrapdownStep, integrate_fixed_height, sinscal::PositionMode::integrate);
BENCHMARK_CAPTURE(BM_StrapdownStep, fixed_position, sinscal::PositionMode::fixed);

// The Earth terms alone (one call per step).
void BM_EarthTerms(benchmark::State& bench) {
  sinscal::Geodetic position{45.75 * kDeg, 126.63 * kDeg, 0.0};
  const sinscal::Vector3 v_n(0.1, -0.2, 0.0);
  for (auto _ : bench) {
    position.latitude += 1e-12;
    benchmark::DoNotOptimize(sinscal::earth_terms({}, position, v_n));
  }
  bench.SetItemsProcessed(bench.iterations());
}
BENCHMARK(BM_EarthTerms);

}  // namespace

BENCHMARK_MAIN();
