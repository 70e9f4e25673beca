// sinscal simulate SEQUENCE.json --imu IMU_SPEC.json --out DIR [--seed N] [--no-noise] [--quiet]
// The turntable simulator (docs/simulator.md): writes DIR/imu.csv, DIR/reference.csv,
// DIR/truth.json (the true IMU errors, SPEC section 4 parameter file) and DIR/run.json (manifest).
//
// Atomic outputs: the four files are streamed to temporary names in DIR and renamed into place only
// after everything was written (run.json last, so a run.json always names complete data); an error
// on the way removes the temporaries and leaves earlier files of DIR untouched.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "shipped_files.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/reference_csv.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/sequence_json.hpp"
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
};

void prepare_output_folder(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(dir, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) {
      io::throw_input_error(dir, "", "cannot write the output folder: it exists and is not a folder");
    }
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) {
    io::throw_input_error(dir, "", "cannot create the output folder (" + ec.message() + ")");
  }
}

int run_simulate(const SimulateOptions& options) {
  // Read and validate every input before touching the output folder.
  const TurntableTrajectory trajectory = io::load_trajectory(options.sequence_path);
  const ImuSpec spec = io::load_imu_spec(options.imu_spec_path);
  const ImuParameters truth = draw_parameters(spec, options.seed);
  SimulationOptions simulation;
  simulation.noise = !options.no_noise;
  simulation.seed = options.seed;
  const TurntableSimulator simulator(trajectory, truth, spec, simulation);
  std::optional<TurntableGeometry> geometry;
  if (!options.gimbal_config.empty()) {
    CalibrationConfig config;
    io::load_calibration_config(options.gimbal_config, config);
    if (!config.turntable) {
      io::throw_input_error(options.gimbal_config, "turntable",
                            "missing member: expected the turntable geometry the gimbal angles are written for");
    }
    geometry = config.turntable;
  }

  prepare_output_folder(options.out_dir);
  const std::filesystem::path dir(options.out_dir);
  io::AtomicFileWriter imu_file((dir / "imu.csv").string());
  std::unique_ptr<io::AtomicFileWriter> reference_file;
  if (!options.no_reference) reference_file = std::make_unique<io::AtomicFileWriter>((dir / "reference.csv").string());
  io::AtomicFileWriter truth_file((dir / "truth.json").string());
  io::AtomicFileWriter manifest_file((dir / "run.json").string());

  io::ImuCsvWriter imu_writer(imu_file.stream());
  std::unique_ptr<io::ReferenceCsvWriter> reference_writer;
  std::unique_ptr<io::GimbalReferenceCsvWriter> gimbal_writer;
  if (reference_file && geometry) {
    gimbal_writer = std::make_unique<io::GimbalReferenceCsvWriter>(reference_file->stream());
  } else if (reference_file) {
    reference_writer = std::make_unique<io::ReferenceCsvWriter>(reference_file->stream());
  }
  std::optional<GimbalAngles> previous_angles;  // continuity of the written angles
  const std::size_t total = trajectory.sample_count();
  const bool show_progress = !options.quiet && total >= kProgressMinimumSamples;
  simulator.run([&](const ImuSample& s) { imu_writer.write(s); },
                [&](const ReferenceSample& s) {
                  if (reference_writer) reference_writer->write(s);
                  if (gimbal_writer) {
                    const GimbalSolution angles = C_n_b_to_gimbal(*geometry, s.q_n_b.toRotationMatrix(), previous_angles);
                    gimbal_writer->write(s.t, angles.angles);
                    previous_angles = angles.angles;
                  }
                },
                [&](std::size_t done, std::size_t all) {
                  if (show_progress) {
                    std::cerr << "sinscal simulate: " << (100 * done / all) << " % (" << done << " / " << all
                              << " samples)\n";
                  }
                },
                total / kProgressSteps);
  imu_writer.flush();
  if (reference_writer) reference_writer->flush();
  if (gimbal_writer) gimbal_writer->flush();

  nlohmann::json truth_json = io::imu_parameters_to_json(truth);
  // The real-data terms of the spec (issue 9), only when present (SPEC-model truth files unchanged).
  if (spec.extra.any()) truth_json["real_data_terms"] = io::imu_extra_to_json(spec.extra);
  // The mounting's table lever arm [m] (issue 9), only when not zero.
  if (!spec.table_lever_arm.isZero(0.0)) {
    truth_json["table_lever_arm"] = {spec.table_lever_arm.x(), spec.table_lever_arm.y(), spec.table_lever_arm.z()};
  }
  truth_json["simulation"] = {{"seed", options.seed},
                              {"noise", simulation.noise},
                              {"sequence", options.sequence_path},
                              {"imu_spec", options.imu_spec_path},
                              {"rate_hz", trajectory.rate_hz()},
                              {"samples", total}};
  truth_file.stream() << io::dump_json(truth_json);

  io::RunManifest manifest;
  manifest.site.position = trajectory.sequence().site;
  manifest.site.gravity = trajectory.sequence().gravity;
  manifest.imu = "imu.csv";
  manifest.reference = options.no_reference ? "" : "reference.csv";
  manifest.reference_kind = options.no_reference ? io::ReferenceKind::none
                            : geometry            ? io::ReferenceKind::gimbal_angles
                                                  : io::ReferenceKind::quaternion;
  manifest.rate_hz = trajectory.rate_hz();
  manifest_file.stream() << io::dump_json(io::run_manifest_to_json(manifest));

  imu_file.commit();
  if (reference_file) reference_file->commit();
  truth_file.commit();
  manifest_file.commit();

  if (!options.quiet) {
    std::cout << "sinscal simulate: " << total << " samples (" << io::format_fixed(trajectory.duration(), 2) << " s at "
              << io::format_double(trajectory.rate_hz()) << " Hz, " << trajectory.segments().size() << " steps, seed "
              << options.seed << (simulation.noise ? "" : ", no noise") << ")\n"
              << "  " << imu_file.path() << "\n  " << (reference_file ? reference_file->path() + "\n  " : std::string())
              << truth_file.path() << "\n  "
              << manifest_file.path() << "\n";
  }
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Simulate a turntable calibration run: exact IMU increments of a sequence, the SPEC sensor model "
      "and noise; writes DIR/imu.csv, DIR/reference.csv, DIR/truth.json and DIR/run.json");
  sub->add_option("sequence", options->sequence_path, "turntable sequence (SPEC section 4)")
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
  commands.push_back({sub, [options] { return run_simulate(*options); }});
}

}  // namespace sinscal::cli
