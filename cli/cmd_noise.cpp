// sinscal noise IMU.csv|RUN.json [--json OUT.json] [--csv ALLAN.csv]: the overlapping Allan deviation
// of every gyro and accelerometer channel over the still segments of the recording and the IEEE Std
// 952 noise terms fitted to it (noise/imu_noise.hpp). The table shows engineering units; the JSON
// (SPEC section 5) and the CSV are SI. A term whose slope region the data does not show is listed in
// "not_identified" and its number is an upper bound.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "engineering_units.hpp"
#include "measured_noise.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/noise/imu_noise.hpp"

namespace sinscal::cli {

namespace {

struct NoiseOptions {
  std::string input;      // IMU.csv or RUN.json
  std::string json_path;  // empty: no JSON
  std::string csv_path;   // empty: no CSV
};

/// A term as the JSON and the table name it.
struct TermName {
  noise::NoiseTerm term;
  const char* json;          // SPEC section 5 key
  const char* label;         // table label
  const char* unit;          // table unit
  double si_per_unit;        // SI value of one table unit
};

constexpr double kPerSqrtHour = 1.0 / 60.0;  // 1/sqrt(h) = (1/60) 1/sqrt(s)
// [rad/sqrt(s)] per deg/sqrt(h); [rad/s] per deg/h; [rad/s^1.5] per deg/h/sqrt(h).
const TermName kGyroTerms[3] = {
    {noise::NoiseTerm::white_noise, "angle_random_walk", "angle random walk", "deg/sqrt(h)", kPi / 180.0 * kPerSqrtHour},
    {noise::NoiseTerm::bias_instability, "bias_instability", "bias instability", "deg/h", kDegPerHour},
    {noise::NoiseTerm::random_walk, "rate_random_walk", "rate random walk", "deg/h/sqrt(h)", kDegPerHour * kPerSqrtHour}};
// [m/s^1.5] per ug/sqrt(Hz); [m/s^2] per ug; [m/s^2.5] per ug/sqrt(h).
const TermName kAccelTerms[3] = {
    {noise::NoiseTerm::white_noise, "velocity_random_walk", "velocity random walk", "ug/sqrt(Hz)", kMicroG},
    {noise::NoiseTerm::bias_instability, "bias_instability", "bias instability", "ug", kMicroG},
    {noise::NoiseTerm::random_walk, "acceleration_random_walk", "acceleration random walk", "ug/sqrt(h)",
     kMicroG * kPerSqrtHour}};

std::string significant(double x, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, x);
  return buffer;
}

std::string pad_left(const std::string& text, std::size_t width) {
  return text.size() >= width ? " " + text : std::string(width - text.size(), ' ') + text;
}

std::string pad_right(const std::string& text, std::size_t width) {
  return text.size() >= width ? text + " " : text + std::string(width - text.size(), ' ');
}

using Recording = ImuRecording;

nlohmann::json triad_json(const noise::ImuNoise& result, std::size_t first_channel, const TermName (&names)[3]) {
  nlohmann::json triad = nlohmann::json::object();
  for (const TermName& name : names) {
    nlohmann::json values = nlohmann::json::array();
    nlohmann::json sigmas = nlohmann::json::array();
    nlohmann::json regions = nlohmann::json::array();
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const noise::TermEstimate& e = result.terms[first_channel + axis].term(name.term);
      values.push_back(e.value);
      sigmas.push_back(e.identified ? nlohmann::json(e.value * e.relative_sigma) : nlohmann::json(nullptr));
      nlohmann::json region = {{"tau_read_s", e.tau_read}};
      if (e.identified) {
        region["tau_begin_s"] = e.tau_begin;
        region["tau_end_s"] = e.tau_end;
      }
      regions.push_back(region);
    }
    triad[name.json] = values;
    triad["sigma"][name.json] = sigmas;
    triad["region"][name.json] = regions;
  }
  return triad;
}

nlohmann::json noise_json(const Recording& recording, const noise::ImuNoise& result) {
  nlohmann::json doc;
  doc["source"] = {{"imu", recording.imu_path},
                   {"samples", recording.samples.size()},
                   {"sample_interval_s", recording.dt}};
  nlohmann::json dwells = nlohmann::json::array();
  for (const noise::Dwell& d : result.dwells) {
    dwells.push_back({{"t_begin", recording.samples[d.begin].t - recording.dt},
                      {"t_end", recording.samples[d.end - 1].t},
                      {"samples", d.size()}});
  }
  doc["dwells"] = dwells;
  doc["gyro"] = triad_json(result, 0, kGyroTerms);
  doc["accelerometer"] = triad_json(result, 3, kAccelTerms);
  nlohmann::json missing = nlohmann::json::array();
  for (std::size_t c = 0; c < noise::kChannels; ++c) {
    const TermName(&names)[3] = c < 3 ? kGyroTerms : kAccelTerms;
    for (const TermName& name : names) {
      if (!result.terms[c].term(name.term).identified) {
        missing.push_back(std::string(c < 3 ? "gyro." : "accelerometer.") + name.json + "[" +
                          std::to_string(c % 3) + "]");
      }
    }
  }
  doc["not_identified"] = missing;
  doc["method"] =
      "overlapping Allan deviation over the dwells (IEEE Std 952-1997 annex C); white noise read at tau = 1 s, "
      "bias instability = flat deviation / 0.664, random walk read at tau = 3 s; sigma: 1-sigma from the "
      "independent clusters (Lesage & Audoin 1973); a term in not_identified has no slope region in the data "
      "and its number is an upper bound (SI units)";
  return doc;
}

std::string allan_csv(const noise::ImuNoise& result) {
  std::ostringstream out;
  {
    io::NumericCsvWriter writer(out,
                                "tau_s,independent_clusters,relative_sigma,gyro_x,gyro_y,gyro_z,"
                                "accelerometer_x,accelerometer_y,accelerometer_z");
    for (std::size_t i = 0; i < result.curves[0].size(); ++i) {
      const noise::AllanPoint& p = result.curves[0][i];
      double row[9] = {p.tau, p.independent_clusters, p.relative_sigma};
      for (std::size_t c = 0; c < noise::kChannels; ++c) row[3 + c] = result.curves[c][i].deviation;
      writer.write_row(row, 9);
    }
    writer.flush();
  }
  return out.str();
}

void print_triad(std::ostream& out, const noise::ImuNoise& result, std::size_t first_channel, const char* sensor,
                 const TermName (&names)[3]) {
  constexpr std::size_t kLabel = 40;
  constexpr std::size_t kCell = 18;
  out << pad_right(sensor, kLabel) << pad_left("x", kCell) << pad_left("y", kCell) << pad_left("z", kCell) << "\n";
  for (const TermName& name : names) {
    out << "  " << pad_right(std::string(name.label) + " [" + name.unit + "]", kLabel - 2);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const noise::TermEstimate& e = result.terms[first_channel + axis].term(name.term);
      const std::string value = significant(e.value / name.si_per_unit, 4);
      const std::string cell = e.identified ? value + " +-" + significant(100.0 * e.relative_sigma, 2) + "%"
                                            : "< " + value;
      out << pad_left(cell, kCell);
    }
    out << "\n";
  }
}

int run_noise(const NoiseOptions& options) {
  const Recording recording = read_imu_recording(options.input);
  noise::ImuNoise result;
  try {
    result = noise::analyse_imu_noise(recording.samples, recording.dt);
  } catch (const std::invalid_argument& e) {
    io::throw_input_error(recording.imu_path, "", e.what());
  }
  // Everything is computed before anything is written.
  const std::string json_text = options.json_path.empty() ? std::string() : io::dump_json(noise_json(recording, result));
  const std::string csv_text = options.csv_path.empty() ? std::string() : allan_csv(result);

  std::size_t still = 0;
  for (const noise::Dwell& d : result.dwells) still += d.size();
  std::ostringstream table;
  table << "sinscal noise: " << recording.imu_path << "\n"
        << recording.samples.size() << " samples at " << significant(1.0 / recording.dt, 6) << " Hz; "
        << result.dwells.size() << (result.dwells.size() == 1 ? " still segment, " : " still segments, ")
        << significant(static_cast<double>(still) * recording.dt, 6) << " s used; longest cluster "
        << significant(result.curves[0].back().tau, 4) << " s\n"
        << "overlapping Allan deviation (IEEE Std 952); +-: 1-sigma from the independent clusters;\n"
        << "'< x': not identified (no slope region in the data), x is an upper bound\n\n";
  print_triad(table, result, 0, "gyro", kGyroTerms);
  print_triad(table, result, 3, "accelerometer", kAccelTerms);
  if (!options.json_path.empty()) {
    io::write_file_atomically(options.json_path, json_text);
    table << "\nnoise terms written to " << options.json_path << "\n";
  }
  if (!options.csv_path.empty()) {
    io::write_file_atomically(options.csv_path, csv_text);
    table << "Allan curves written to " << options.csv_path << "\n";
  }
  std::cout << table.str() << std::flush;
  return 0;
}

}  // namespace

void add_noise_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<NoiseOptions>();
  CLI::App* sub = app.add_subcommand(
      "noise",
      "Overlapping Allan deviation of every gyro and accelerometer axis over the still segments of a "
      "recording (a static recording, or the dwells of a calibration run) and the IEEE Std 952 noise terms: "
      "angle / velocity random walk, bias instability, rate / acceleration random walk, with their 1-sigma");
  sub->add_option("input", options->input, "IMU data (imu.csv) or a run manifest (run.json)")
      ->required()
      ->type_name("IMU.csv|RUN.json");
  const auto non_empty = [](const std::string& path) { return path.empty() ? std::string("empty file name") : std::string(); };
  sub->add_option("--json", options->json_path,
                  "write the noise terms (SI units, docs/formats.md section 6) and not_identified to this file, atomically")
      ->type_name("OUT.json")
      ->check(non_empty);
  sub->add_option("--csv", options->csv_path,
                  "write the Allan deviation curves (tau_s, clusters, relative sigma, six channels in rad/s and "
                  "m/s^2) to this file, atomically")
      ->type_name("ALLAN.csv")
      ->check(non_empty);
  commands.push_back({sub, [options] { return run_noise(*options); }});
}

}  // namespace sinscal::cli
