// sinscal simulate SEQUENCE.json --imu IMU_SPEC.json --out DIR [--seed N] [--no-noise] [--quiet]
//   [--imu-axes y,x,-z] [--imu-units gyro=deg/s,accelerometer=g] [--clock-jitter TIME [--jittered-rows F]]
// The turntable simulator (docs/simulator.md): writes DIR/imu.csv, DIR/reference.csv,
// DIR/truth.json (the true IMU errors, docs/formats.md section 4 parameter file) and DIR/run.json (manifest).
//
// Atomic outputs: the four files are streamed to temporary names in DIR and renamed into place only
// after everything was written (run.json last, so a run.json always names complete data); an error
// on the way removes the temporaries and leaves earlier files of DIR untouched.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "shipped_files.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/reference_csv.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/unit_strings.hpp"
#include "sinscal/runs/simulate_run.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

namespace sinscal::cli {

namespace {

// Runs at least this long report their progress on stderr, in steps of kProgressSteps.
constexpr std::size_t kProgressMinimumSamples = 50000;
constexpr std::size_t kProgressSteps = 10;

struct SimulateOptions {
  std::string sequence_path;  // SEQUENCE.json
  std::string imu_spec_path;  // IMU_SPEC.json
  std::string out_dir;        // DIR
  std::uint64_t seed = 1;
  bool no_noise = false;
  bool quiet = false;
  std::string gimbal_config;  // CAL.json with a "turntable" geometry: write the reference as gimbal angles
  bool no_reference = false;  // write no reference at all (reference_kind "none")
  std::string imu_axes;       // "y,x,-z": the IMU's own axes in b (empty: right-forward-up)
  std::string imu_units;      // "gyro=deg/s,accelerometer=g" (empty: rad and m/s increments)
  std::string clock_jitter;   // "1 ms" (empty: exact stamps)
  double jittered_rows = 0.1; // fraction of the rows stamped early
};

int run_simulate(const SimulateOptions& options) {
  runs::SimulateRequest request;
  request.sequence_path = options.sequence_path;
  request.imu_spec_path = options.imu_spec_path;
  request.out_dir = options.out_dir;
  request.seed = options.seed;
  request.no_noise = options.no_noise;
  request.gimbal_config = options.gimbal_config;
  request.no_reference = options.no_reference;
  request.imu_axes = options.imu_axes;
  request.imu_units = options.imu_units;
  if (!options.clock_jitter.empty()) {
    try {
      request.clock_jitter = io::parse_quantity(options.clock_jitter, io::Dimension::time);
    } catch (const std::invalid_argument& e) {
      throw io::UsageError("--clock-jitter: " + std::string(e.what()));
    }
    if (!(request.clock_jitter > 0.0)) throw io::UsageError("--clock-jitter: expected a positive time");
  }
  request.clock_jitter_fraction = options.jittered_rows;
  if (!options.quiet) {
    request.progress_steps = kProgressSteps;
    request.on_progress = [](std::size_t done, std::size_t all) {
      if (all < kProgressMinimumSamples) return;
      std::cerr << "sinscal simulate: " << (100 * done / all) << " % (" << done << " / " << all << " samples)\n";
    };
  }
  const runs::SimulateOutcome outcome = runs::simulate_run(request);
  if (!options.quiet) {
    std::cout << "sinscal simulate: " << outcome.samples << " samples (" << io::format_fixed(outcome.duration, 2)
              << " s at " << io::format_double(outcome.rate_hz) << " Hz, " << outcome.steps << " steps, seed "
              << options.seed << (outcome.noise ? "" : ", no noise") << ")\n"
              << "  " << outcome.imu << "\n  " << (outcome.reference.empty() ? std::string() : outcome.reference + "\n  ")
              << outcome.truth << "\n  " << outcome.manifest << "\n";
  }
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Simulate a turntable calibration run: exact IMU increments of a sequence, the sensor model (docs/formats.md section 2) "
      "and noise; writes DIR/imu.csv, DIR/reference.csv, DIR/truth.json and DIR/run.json");
  sub->add_option("sequence", options->sequence_path, "turntable sequence (docs/formats.md section 4)")
      ->required()
      ->type_name("SEQUENCE.json")
      ->transform(shipped_file("sequences"));
  sub->add_option("--imu", options->imu_spec_path, "IMU spec: error terms, noise (docs/simulator.md)")
      ->required()
      ->type_name("IMU_SPEC.json")
      ->transform(shipped_file("imus"));
  sub->add_option("--out", options->out_dir, "output folder (created if missing)")->required()->type_name("DIR");
  sub->add_option("--seed", options->seed, "seed of every random draw and noise process (default 1)")
      ->type_name("N")
      ->check([](const std::string& text) {  // "-1" would otherwise wrap around to 2^64 - 1
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        return digits ? std::string() : "expected a non-negative whole number, got '" + text + "'";
      });
  sub->add_flag("--no-noise", options->no_noise,
                "turn off white noise, bias instability and reference-attitude noise (the errors of the spec stay)");
  sub->add_flag("--quiet", options->quiet, "print nothing on success (no progress, no summary)");
  CLI::Option* gimbal =
      sub->add_option("--gimbal-angles", options->gimbal_config,
                      "write the reference as the turntable's gimbal angles (t,outer,middle,inner in rad) for the "
                      "\"turntable\" geometry of this calibration config")
          ->type_name("CAL.json")
          ->transform(shipped_file("configs"));
  sub->add_flag("--no-reference", options->no_reference,
                "write no reference attitude (reference_kind \"none\": calibrate from the zero velocity at rest)")
      ->excludes(gimbal);
  sub->add_option("--imu-axes", options->imu_axes,
                  "write imu.csv in the IMU's own axes: entry i is the axis of b (right-forward-up) along which "
                  "IMU axis i points, e.g. y,x,-z for forward-right-down (a rotation: determinant +1); the spec's "
                  "errors and truth.json are then in these axes")
      ->type_name("AXES")
      ->check(CLI::Validator(
          [](const std::string& text) {
            try {
              (void)io::parse_imu_axes_list(text);
              return std::string();
            } catch (const std::invalid_argument& e) {
              return std::string(e.what());
            }
          },
          "AXES"));
  sub->add_option("--imu-units", options->imu_units,
                  "units of imu.csv's columns, e.g. gyro=deg/s,accelerometer=g: gyro rad|deg|arcsec (increments) "
                  "or rad/s|deg/s|deg/h (rates), accelerometer m/s (increments) or m/s^2|g|mg (rates); pulse "
                  "counts come from the spec's \"quantisation\"")
      ->type_name("UNITS")
      ->check(CLI::Validator(
          [](const std::string& text) {
            try {
              io::ImuLayout layout;
              io::parse_imu_units_list(text, layout);
              return std::string();
            } catch (const std::invalid_argument& e) {
              return std::string(e.what());
            }
          },
          "UNITS"));
  CLI::Option* jitter =
      sub->add_option("--clock-jitter", options->clock_jitter,
                      "stamp rows like a host clock: a fraction of the rows (--jittered-rows) early by up to this time "
                      "(e.g. \"1 ms\"); the rows hold the sensor's rates, so --imu-units must give rates")
          ->type_name("TIME");
  sub->add_option("--jittered-rows", options->jittered_rows, "the fraction of rows --clock-jitter stamps early (default 0.1)")
      ->check(CLI::Range(0.0, 1.0))
      ->needs(jitter)
      ->type_name("F");
  commands.push_back({sub, [options] { return run_simulate(*options); }});
}

}  // namespace sinscal::cli
