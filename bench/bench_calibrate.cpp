// End-to-end calibration benchmark: the shipped ~40 min 100 Hz 19-position run,
// simulated once into a temporary folder, then calibrated from the files (CSV parsing, spooling,
// every pass, the result JSON) per iteration. Also the filter's two verbs on their own.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <optional>
#include <random>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_result.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/reference_csv.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/runs/calibrate_run.hpp"
#include "sinscal/runs/calibration_sources.hpp"
#include "sinscal/runs/simulate_run.hpp"
#include "sinscal/runs/prefetching_source.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

namespace {

namespace fs = std::filesystem;

// Simulates data/sequences/imupos19.json with data/imus/navigation_grade.json once.
const fs::path& simulated_run() {
  static const fs::path folder = [] {
    const fs::path dir = fs::temp_directory_path() / "sinscal_bench_calibrate";
    fs::create_directories(dir);
    const std::string source = SINSCAL_SOURCE_DIR;
    const sinscal::TurntableSequence sequence = sinscal::io::load_sequence(source + "/data/sequences/imupos19.json");
    const sinscal::ImuSpec spec = sinscal::io::load_imu_spec(source + "/data/imus/navigation_grade.json");
    const sinscal::TurntableTrajectory trajectory(sequence);
    const sinscal::TurntableSimulator simulator(trajectory, sinscal::draw_parameters(spec, 1), spec);
    std::ofstream imu(dir / "imu.csv");
    std::ofstream ref(dir / "reference.csv");
    sinscal::io::ImuCsvWriter imu_writer(imu);
    sinscal::io::ReferenceCsvWriter ref_writer(ref);
    simulator.run([&](const sinscal::ImuSample& s) { imu_writer.write(s); },
                  [&](const sinscal::ReferenceSample& s) { ref_writer.write(s); });
    imu_writer.flush();
    ref_writer.flush();
    return dir;
  }();
  return folder;
}

void BM_CalibrateEndToEnd19Position(benchmark::State& state) {
  const fs::path dir = simulated_run();
  const std::string source = SINSCAL_SOURCE_DIR;
  const sinscal::TurntableSequence sequence = sinscal::io::load_sequence(source + "/data/sequences/imupos19.json");
  std::size_t samples = 0;
  for (auto _ : state) {
    sinscal::CalibrationConfig config;
    config.site = sequence.site;
    config.gravity = sequence.gravity;
    sinscal::io::TimeSeriesOptions options;
    options.nominal_interval = 0.01;
    sinscal::io::TimeSeriesOptions ref_options;
    ref_options.gap_tolerance = std::numeric_limits<double>::infinity();
    sinscal::runs::CsvImuSource imu((dir / "imu.csv").string(), options);
    sinscal::runs::CsvReferenceSource reference((dir / "reference.csv").string(), ref_options);
    // Read ahead by worker threads as runs::calibrate_run does (runs/prefetching_source.hpp).
    std::optional<sinscal::runs::PrefetchingImuSource> imu_ahead;
    std::optional<sinscal::runs::PrefetchingReferenceSource> reference_ahead;
    if (sinscal::runs::prefetch_imu()) imu_ahead.emplace(imu);
    if (sinscal::runs::prefetch_reference()) reference_ahead.emplace(reference);
    const sinscal::CalibrationResult result = sinscal::calibrate(
        config, imu_ahead ? static_cast<sinscal::ImuSource&>(*imu_ahead) : imu,
        reference_ahead ? static_cast<sinscal::ReferenceSource&>(*reference_ahead) : reference);
    const std::string text = sinscal::io::dump_json(sinscal::io::calibration_result_to_json(result, config, {}));
    benchmark::DoNotOptimize(text.data());
    samples = result.passes.back().samples;
    state.counters["passes"] = static_cast<double>(result.passes.size());
  }
  state.counters["samples"] = static_cast<double>(samples);
  state.counters["file_MB"] = static_cast<double>(fs::file_size(dir / "imu.csv") + fs::file_size(dir / "reference.csv")) / 1e6;
}
// Wall time and the process's CPU time: the CSV readers parse large files on worker threads.
BENCHMARK(BM_CalibrateEndToEnd19Position)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime()->MeasureProcessCPUTime();

// The quick start's run (imupos19, navigation-grade IMU, seed 1: 244,200 samples, 2442 s) as
// `sinscal simulate` writes it, simulated once.
const fs::path& simulated_command_run() {
  static const fs::path manifest = [] {
    const fs::path dir = fs::temp_directory_path() / "sinscal_bench_calibrate_run";
    const std::string source = SINSCAL_SOURCE_DIR;
    sinscal::runs::SimulateRequest request;
    request.sequence_path = source + "/data/sequences/imupos19.json";
    request.imu_spec_path = source + "/data/imus/navigation_grade.json";
    request.out_dir = dir.string();
    request.seed = 1;
    return fs::path(sinscal::runs::simulate_run(request).manifest);
  }();
  return manifest;
}

// `sinscal calibrate RUN --out RESULT` of the 40-min run as the command runs it (runs::calibrate_run:
// the manifest, the glitch pre-scan's two reads, the kept samples, both passes, the result JSON
// written). The target (docs/benchmarks.md): at most 0.9 of f75fcbd's wall time, 0.2 s.
void BM_CalibrateRun40Min(benchmark::State& state) {
  const fs::path manifest = simulated_command_run();
  sinscal::runs::CalibrateRequest request;
  request.run = manifest.string();
  request.out = (manifest.parent_path() / "result.json").string();
  std::size_t samples = 0;
  for (auto _ : state) {
    const sinscal::runs::CalibrateOutcome outcome = sinscal::runs::calibrate_run(request);
    samples = outcome.result.passes.back().samples;
    state.counters["passes"] = static_cast<double>(outcome.result.passes.size());
  }
  state.counters["samples"] = static_cast<double>(samples);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * samples));
}
BENCHMARK(BM_CalibrateRun40Min)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime()->MeasureProcessCPUTime();

void BM_FilterPredict(benchmark::State& state) {
  const sinscal::StateLayout layout(sinscal::InstallationModel::full);
  sinscal::ErrorStateKalman kf(layout.size());
  kf.set_covariance(Eigen::MatrixXd::Identity(layout.size(), layout.size()) * 1e-6);
  sinscal::Matrix6 A = sinscal::Matrix6::Identity();
  A(3, 1) = 0.1;
  sinscal::NavParamMatrix B = sinscal::NavParamMatrix::Constant(6, layout.parameter_size(), 1e-3);
  const sinscal::Matrix6 Q = sinscal::Matrix6::Identity() * 1e-12;
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(layout.parameter_size());
  for (auto _ : state) {
    kf.predict(A, B, Q, q);
    benchmark::DoNotOptimize(kf.P().data());
  }
}
BENCHMARK(BM_FilterPredict);

// Argument 0: the narrow (SSE2) Joseph triangle, 1: the wide one (AVX2) where the CPU has it
// (sinscal::use_wide_kernels; the same bits).
void BM_FilterUpdateSelected(benchmark::State& state) {
  const bool wide_by_default = sinscal::wide_kernels();
  state.counters["wide"] = sinscal::use_wide_kernels(state.range(0) != 0) ? 1.0 : 0.0;
  const sinscal::StateLayout layout(sinscal::InstallationModel::full);
  sinscal::ErrorStateKalman kf(layout.size());
  const Eigen::MatrixXd P0 = Eigen::MatrixXd::Identity(layout.size(), layout.size()) * 1e-6;
  const sinscal::Matrix3 R = sinscal::Matrix3::Identity() * 1e-8;
  for (auto _ : state) {
    state.PauseTiming();
    kf.set_covariance(P0);
    state.ResumeTiming();
    benchmark::DoNotOptimize(kf.update_selected(sinscal::NavIdx::dv, sinscal::Vector3(1e-4, 0, 0), R, 0.0));
  }
  sinscal::use_wide_kernels(wide_by_default);
}
BENCHMARK(BM_FilterUpdateSelected)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
