// `sinscal navigate` speed: all three installation models over 48 h with the nonlinear
// mechanization at 100 Hz (3 x 17.28 M steps) in under 5 s on one core; and the linear error model.
#include <benchmark/benchmark.h>

#include "sinscal/simulator/navigate_experiment.hpp"

namespace {

constexpr double kArcmin = 3.14159265358979323846 / 180.0 / 60.0;

// The installation matrices of data/params/navigation_grade_example.json.
sinscal::Matrix3 gyro_installation() {
  sinscal::Matrix3 dC;
  dC << 0.0, -2.2, 1.1, 2.8, 0.0, -1.5, -0.9, 3.2, 0.0;
  return dC * kArcmin;
}
sinscal::Matrix3 accelerometer_installation() {
  sinscal::Matrix3 dC;
  dC << 0.0, 1.8, -2.6, -1.2, 0.0, 2.1, 3.4, -0.7, 0.0;
  return dC * kArcmin;
}

void BM_NavigateNonlinearThreeModels48h(benchmark::State& bench) {
  const sinscal::NavigateConfig config;  // 45.75 deg N, 48 h, 100 Hz
  for (auto _ : bench) {
    for (const sinscal::InstallationModel model : sinscal::kInstallationModels) {
      const sinscal::CompensationErrors errors =
          sinscal::compensation_errors(gyro_installation(), accelerometer_installation(), model);
      benchmark::DoNotOptimize(sinscal::navigate_nonlinear(config, errors));
    }
  }
  bench.SetItemsProcessed(bench.iterations() * 3 * static_cast<long long>(config.duration * config.rate_hz));
}
BENCHMARK(BM_NavigateNonlinearThreeModels48h)->Unit(benchmark::kSecond)->Iterations(1)->MeasureProcessCPUTime();

void BM_NavigateLinearThreeModels48h(benchmark::State& bench) {
  const sinscal::NavigateConfig config;
  for (auto _ : bench) {
    for (const sinscal::InstallationModel model : sinscal::kInstallationModels) {
      const sinscal::CompensationErrors errors =
          sinscal::compensation_errors(gyro_installation(), accelerometer_installation(), model);
      benchmark::DoNotOptimize(sinscal::navigate_linear(config, errors));
    }
  }
}
BENCHMARK(BM_NavigateLinearThreeModels48h)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
