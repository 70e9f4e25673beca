// sinscal export PARAMS.json --format FMT [--out FILE] [--noise NOISE.json] [--gyro-noise-density X]
//   [--accel-noise-density X] [--gyro-random-walk X] [--accel-random-walk X]
// The calibration of a parameter file (a calibration result, a truth.json) in the conventions of
// other tools (io/export_formats.hpp, docs/conventions.md). Without --out the file goes to stdout.
// kalibr writes two files (imu.yaml, results-imu.yaml) and imu_tk three (acc.calib, gyro.calib,
// body_to_imu_tk.txt), so their --out is a folder; on stdout the files are shown one after the
// other under "# ==> NAME <==" lines. The noise values come from the explicit options, else from
// NOISE.json (sinscal noise), else from a result's filter settings, each marked in the files with
// its source. What a format cannot hold is named on stderr ("sinscal export: warning: ...").
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/interop/export_formats.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/runs/campaign_run.hpp"

namespace sinscal::cli {

namespace {

struct ExportOptions {
  std::string params;   // PARAMS.json
  std::string format;   // FMT
  std::string out;      // FILE (DIR for kalibr, imu_tk), empty: stdout
  std::string noise;    // NOISE.json of sinscal noise, empty: none
  std::optional<double> gyro_noise_density;   // [rad/s/sqrt(Hz)]
  std::optional<double> accel_noise_density;  // [m/s^2/sqrt(Hz)]
  std::optional<double> gyro_random_walk;     // [rad/s^2/sqrt(Hz)]
  std::optional<double> accel_random_walk;    // [m/s^3/sqrt(Hz)]
  std::optional<double> temperature_c;        // a campaign model's evaluation temperature [degC]
};

void apply_user_value(std::optional<interop::NoiseSetting>& setting, const std::optional<double>& value, const char* option) {
  if (value) setting = interop::NoiseSetting{*value, std::string("given by the user (") + option + ")"};
}

int run_export(const ExportOptions& options) {
  const std::optional<interop::ExportFormat> format = interop::export_format_from_name(options.format);
  if (!format) {
    std::cerr << "sinscal export: unknown --format \"" << options.format << "\" (expected one of "
              << interop::export_format_names() << ")\n";
    return 2;
  }
  const nlohmann::json document = io::load_json_file(options.params);
  const io::JsonView root(document, options.params);
  // A campaign model: its parameters at --temperature (default its reference temperature).
  const bool campaign_model = runs::is_campaign_model(document);
  if (options.temperature_c && !campaign_model) {
    io::throw_input_error(options.params, "", "--temperature applies to a campaign model (sinscal campaign's MODEL.json) only");
  }
  ImuParameters parameters;
  interop::ExportMetadata metadata;
  if (campaign_model) {
    const runs::CampaignModel model = runs::read_campaign_model(document, options.params);
    const double temperature_c = options.temperature_c.value_or(model.model.reference_temperature_c);
    parameters = runs::campaign_parameters_at(model, temperature_c, options.params, false);
    metadata.source = options.params;
    metadata.thermal = interop::ThermalModelExport{temperature_c, document};
  } else {
    parameters = io::read_imu_parameters(root);
    metadata = interop::read_export_metadata(root);
  }
  if (!options.noise.empty()) {
    const nlohmann::json noise_document = io::load_json_file(options.noise);
    interop::apply_noise_file(metadata, io::JsonView(noise_document, options.noise));
  }
  apply_user_value(metadata.gyro_noise_density, options.gyro_noise_density, "--gyro-noise-density");
  apply_user_value(metadata.accel_noise_density, options.accel_noise_density, "--accel-noise-density");
  apply_user_value(metadata.gyro_random_walk, options.gyro_random_walk, "--gyro-random-walk");
  apply_user_value(metadata.accel_random_walk, options.accel_random_walk, "--accel-random-walk");

  std::vector<interop::ExportFile> files;
  std::vector<std::string> warnings;
  try {
    files = interop::export_calibration(parameters, metadata, *format, &warnings);
  } catch (const std::invalid_argument& e) {
    io::throw_input_error(options.params, "", std::string("cannot convert the calibration: ") + e.what());
  }
  for (const std::string& warning : warnings) std::cerr << "sinscal export: warning: " << warning << "\n";

  if (options.out.empty()) {
    for (const interop::ExportFile& file : files) {
      if (files.size() > 1) std::cout << "# ==> " << file.name << " <==\n";
      std::cout << file.content;
    }
    return 0;
  }
  if (files.size() == 1) {
    io::write_file_atomically(options.out, files.front().content);
    return 0;
  }
  // A folder of files, written by write_files_atomically (all or none); a folder made for them is
  // removed again on a failure.
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool existed = fs::exists(options.out, ec);
  fs::create_directories(options.out, ec);
  if (ec || !fs::is_directory(options.out)) {
    io::throw_input_error(options.out, "",
                          "cannot create the output folder for the " + std::string(interop::export_format_name(*format)) +
                              " files" + (ec ? " (" + ec.message() + ")" : std::string()));
  }
  try {
    std::vector<std::pair<std::string, std::string>> outputs;
    for (const interop::ExportFile& file : files) outputs.emplace_back((fs::path(options.out) / file.name).string(), file.content);
    io::write_files_atomically(outputs);
  } catch (...) {
    if (!existed) fs::remove(options.out, ec);
    throw;
  }
  return 0;
}

}  // namespace

void add_export_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export",
      "Write a calibration in the conventions of other tools (Kalibr, OpenVINS, imu_tk, PSINS; docs/conventions.md)");
  sub->add_option("params", options->params,
                  "parameter file: a calibration result, a truth.json or a campaign model (MODEL.json)")
      ->required()
      ->type_name("PARAMS.json");
  sub->add_option("--temperature", options->temperature_c,
                  "a campaign model's parameters at this temperature in degC (default its reference temperature; "
                  "within its range)")
      ->type_name("T")
      ->check(number_above(-273.15, true));
  sub->add_option("--format", options->format, "target convention: " + interop::export_format_names())
      ->required()
      ->type_name("FMT");
  sub->add_option("--out", options->out, "output file (a folder for kalibr and imu_tk); default: stdout")
      ->type_name("FILE");
  sub->add_option("--noise", options->noise,
                  "noise terms measured by sinscal noise (its --json): white noise and random walks for the tools' "
                  "noise keys (largest axis; a term it could not identify is written as its upper bound, so marked)")
      ->type_name("NOISE.json");
  sub->add_option("--gyro-noise-density", options->gyro_noise_density,
                  "gyroscope_noise_density [rad/s/sqrt(Hz)] (overrides --noise and the result)")
      ->check(positive_number());
  sub->add_option("--accel-noise-density", options->accel_noise_density,
                  "accelerometer_noise_density [m/s^2/sqrt(Hz)] (overrides --noise and the result)")
      ->check(positive_number());
  sub->add_option("--gyro-random-walk", options->gyro_random_walk,
                  "gyroscope_random_walk [rad/s^2/sqrt(Hz)] (overrides --noise and the result)")
      ->check(positive_number());
  sub->add_option("--accel-random-walk", options->accel_random_walk,
                  "accelerometer_random_walk [m/s^3/sqrt(Hz)] (overrides --noise and the result)")
      ->check(positive_number());
  commands.push_back({sub, [options] { return run_export(*options); }});
}

}  // namespace sinscal::cli
