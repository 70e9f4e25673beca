// sinscal compensate RUN.json --params PARAMS.json --out DIR [--allow-gaps] [--quiet]
// Applies a calibration to a run: DIR/imu.csv holds the increments compensated with the exact
// inverse of the docs/formats.md section 2 model (both triads, dt from the time stamps), DIR/run.json a
// manifest naming it and the run's original reference (paths relative to DIR), so the compensated
// run can be replayed (calibrate, navigation). PARAMS.json is any parameter file (a calibration
// result, a simulator truth) or a campaign model (MODEL.json of `sinscal campaign`), evaluated at the
// run's temperature. Streaming; both outputs atomic, run.json renamed last.
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <system_error>

#include "commands.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/runs/campaign_run.hpp"
#include "sinscal/runs/compensate.hpp"

namespace sinscal::cli {

namespace {

struct CompensateOptions {
  std::string run;          // RUN.json
  std::string params;       // PARAMS.json
  std::string out_dir;      // DIR
  bool allow_gaps = false;
  bool extrapolate = false;  // a campaign model outside its temperature range
  bool quiet = false;
};

/// The parameters of PARAMS.json: a parameter file as it is, a campaign model at the run's temperature.
struct LoadedParameters {
  ImuParameters parameters;
  std::optional<double> temperature_c;  // a campaign model's evaluation temperature [degC]
};
LoadedParameters load_parameters(const CompensateOptions& options) {
  const nlohmann::json document = io::load_json_file(options.params);
  if (!runs::is_campaign_model(document)) return {io::load_imu_parameters(options.params), std::nullopt};
  const runs::CampaignModel model = runs::read_campaign_model(document, options.params);
  const double temperature_c = runs::run_temperature_c(options.run);
  return {runs::campaign_parameters_at(model, temperature_c, options.params, options.extrapolate), temperature_c};
}

/// Refuses to replace an input: compensating a run into its own folder would overwrite the raw data.
void refuse_overwrite(const std::filesystem::path& output, const std::string& input, const char* what) {
  std::error_code ec;
  if (std::filesystem::exists(output, ec) && std::filesystem::equivalent(output, input, ec)) {
    io::throw_input_error(output.string(), "",
                          std::string("is the input ") + what + ": choose another --out folder (the raw data would be "
                                                                "overwritten)");
  }
}

/// `target` as a path relative to `folder` (both made absolute first), or absolute if no relative
/// path exists (another drive / root).
std::string relative_to(const std::string& target, const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path absolute_target = fs::weakly_canonical(fs::absolute(target), ec);
  const fs::path absolute_folder = fs::weakly_canonical(fs::absolute(folder), ec);
  const fs::path relative = absolute_target.lexically_relative(absolute_folder);
  return relative.empty() ? absolute_target.string() : relative.generic_string();
}

struct Outputs {
  runs::CompensationSummary summary;
  std::string imu_path;
  std::string manifest_path;
  std::string reference;  // as written in the new run.json
};

/// Writes DIR/imu.csv and DIR/run.json (temporaries renamed at the end; removed on an exception).
Outputs write_outputs(const CompensateOptions& options, const io::RunManifest& manifest,
                      const ImuParameters& parameters) {
  const std::filesystem::path dir(options.out_dir);
  runs::CompensationOptions compensation;
  if (manifest.rate_hz) {
    compensation.time.nominal_interval = 1.0 / *manifest.rate_hz;
    compensation.first_interval = 1.0 / *manifest.rate_hz;
  }
  if (options.allow_gaps) compensation.time.gap_tolerance = std::numeric_limits<double>::infinity();
  // A ramp run's temperature coefficients (RESULT.json "temperature_coefficients"): each row at its temp_c.
  compensation.temperature = io::load_temperature_coefficients(options.params);

  io::AtomicFileWriter imu_file((dir / "imu.csv").string());
  io::AtomicFileWriter manifest_file((dir / "run.json").string());
  Outputs outputs;
  // A result's real-data terms are applied too (none: the SPEC compensation, unchanged).
  const ImuExtraErrors extra = io::load_imu_extra(options.params);
  outputs.summary = runs::compensate_imu_csv(manifest.imu_path, manifest.imu_layout, parameters, extra, imu_file.stream(),
                                           compensation);  // b-axis rad and m/s increments out

  io::RunManifest compensated = manifest;
  compensated.imu = "imu.csv";
  compensated.imu_layout = io::ImuLayout{};
  // A run without a reference attitude (reference_kind "none") stays without one.
  if (manifest.reference_kind == io::ReferenceKind::program) {
    compensated.program = relative_to(manifest.program_path, options.out_dir);
  } else if (manifest.reference_kind != io::ReferenceKind::none) {
    compensated.reference = relative_to(manifest.reference_path, options.out_dir);
  }
  nlohmann::json manifest_json = io::run_manifest_to_json(compensated);
  manifest_json["description"] = "IMU data of " + options.run + " compensated with " + options.params +
                                 " (sinscal compensate: exact inverse of the sensor model)";
  manifest_file.stream() << io::dump_json(manifest_json);

  imu_file.commit();
  manifest_file.commit();
  outputs.imu_path = imu_file.path();
  outputs.manifest_path = manifest_file.path();
  outputs.reference = compensated.reference;
  return outputs;
}

int run_compensate(const CompensateOptions& options) {
  namespace fs = std::filesystem;
  const io::RunManifest manifest = io::load_run_manifest(options.run);
  const LoadedParameters loaded = load_parameters(options);
  const ImuParameters& parameters = loaded.parameters;

  const fs::path dir(options.out_dir);
  refuse_overwrite(dir / "imu.csv", manifest.imu_path, "IMU data file");
  refuse_overwrite(dir / "run.json", options.run, "run manifest");
  const bool created = io::prepare_output_folder(options.out_dir);
  Outputs outputs;
  try {
    outputs = write_outputs(options, manifest, parameters);
  } catch (...) {
    // A failure leaves nothing behind: the temporaries are gone, and so is a folder made for them.
    if (created) {
      std::error_code ec;
      fs::remove(dir, ec);
    }
    throw;
  }

  if (!options.quiet) {
    std::cout << "sinscal compensate: " << outputs.summary.samples << " samples ("
              << io::format_fixed(outputs.summary.t_first, 3) << " s to " << io::format_fixed(outputs.summary.t_last, 3)
              << " s) compensated with " << options.params
              << (loaded.temperature_c ? " at " + io::format_significant(*loaded.temperature_c, 6) + " degC" : std::string())
              << "\n  " << outputs.imu_path << "\n  "
              << outputs.manifest_path
              << (outputs.reference.empty() ? std::string(" (no reference attitude)")
                                            : " (reference: " + outputs.reference + ")")
              << "\n";
  }
  return 0;
}

}  // namespace

void add_compensate_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<CompensateOptions>();
  CLI::App* sub = app.add_subcommand(
      "compensate",
      "Apply a calibration to a run: DIR/imu.csv with the sensor model exactly inverted (both triads, dt from "
      "the time stamps) and DIR/run.json naming it and the original reference");
  sub->add_option("run", options->run, "run manifest (docs/formats.md section 4)")->required()->type_name("RUN.json");
  sub->add_option("--params", options->params,
                  "parameter file: a calibration result, a truth.json, or a campaign model (MODEL.json, evaluated at "
                  "the run's temperature: imu.csv's temp_c column or run.json's temperature_c)")
      ->required()
      ->type_name("PARAMS.json");
  sub->add_option("--out", options->out_dir, "output folder (created if missing; not the run's own folder)")
      ->required()
      ->type_name("DIR");
  sub->add_flag("--allow-gaps", options->allow_gaps,
                "accept gaps in the IMU time stamps (each sample is compensated with its own interval)");
  sub->add_flag("--extrapolate", options->extrapolate,
                "evaluate a campaign model outside the temperature range of its runs");
  sub->add_flag("--quiet", options->quiet, "print nothing on success");
  commands.push_back({sub, [options] { return run_compensate(*options); }});
}

}  // namespace sinscal::cli
