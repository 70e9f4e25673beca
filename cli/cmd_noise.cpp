// sinscal noise IMU.csv|RUN.json [--json OUT.json] [--csv ALLAN.csv] [--still-level Q] [--accel-still-level Q]
//   [--min-dwell Q]: the overlapping Allan deviation
// of every gyro and accelerometer channel over the still segments of the recording and the IEEE Std
// 952 noise terms fitted to it (noise/imu_noise.hpp), computed and written by runs::noise_run. The table
// shows engineering units; the JSON (docs/formats.md section 6, docs/noise.md) and the CSV are SI. A
// term whose slope region the data does not show is listed in "not_identified"; its number is an
// upper bound.
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "engineering_units.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/noise/imu_noise.hpp"
#include "sinscal/runs/noise_run.hpp"

namespace sinscal::cli {

namespace {

struct NoiseOptions {
  std::string input;      // IMU.csv or RUN.json
  std::string json_path;  // empty: no JSON
  std::string csv_path;   // empty: no CSV
  runs::NoiseLevels levels;  // --still-level, --accel-still-level, --min-dwell as given
};

/// A term as the table names it.
struct TermName {
  noise::NoiseTerm term;
  const char* label;         // table label
  const char* unit;          // table unit
  double si_per_unit;        // SI value of one table unit
};

constexpr double kPerSqrtHour = 1.0 / 60.0;  // 1/sqrt(h) = (1/60) 1/sqrt(s)
// [rad/sqrt(s)] per deg/sqrt(h); [rad/s] per deg/h; [rad/s^1.5] per deg/h/sqrt(h).
const TermName kGyroTerms[3] = {
    {noise::NoiseTerm::white_noise, "angle random walk", "deg/sqrt(h)", kPi / 180.0 * kPerSqrtHour},
    {noise::NoiseTerm::bias_instability, "bias instability", "deg/h", kDegPerHour},
    {noise::NoiseTerm::random_walk, "rate random walk", "deg/h/sqrt(h)", kDegPerHour * kPerSqrtHour}};
// [m/s^1.5] per ug/sqrt(Hz); [m/s^2] per ug; [m/s^2.5] per ug/sqrt(h).
const TermName kAccelTerms[3] = {
    {noise::NoiseTerm::white_noise, "velocity random walk", "ug/sqrt(Hz)", kMicroG},
    {noise::NoiseTerm::bias_instability, "bias instability", "ug", kMicroG},
    {noise::NoiseTerm::random_walk, "acceleration random walk", "ug/sqrt(h)", kMicroG * kPerSqrtHour}};

using io::pad_left;
using io::pad_right;

void print_triad(std::ostream& out, const noise::ImuNoise& result, std::size_t first_channel, const char* sensor,
                 const TermName (&names)[3]) {
  constexpr std::size_t kLabel = 40;
  constexpr std::size_t kCell = 18;
  out << pad_right(sensor, kLabel) << pad_left("x", kCell) << pad_left("y", kCell) << pad_left("z", kCell) << "\n";
  for (const TermName& name : names) {
    out << "  " << pad_right(std::string(name.label) + " [" + name.unit + "]", kLabel - 2);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const noise::TermEstimate& e = result.terms[first_channel + axis].term(name.term);
      const std::string value = io::format_significant(e.value / name.si_per_unit, 4);
      const std::string cell = e.identified ? value + " +-" + io::format_significant(100.0 * e.relative_sigma, 2) + "%"
                                            : "< " + value;
      out << pad_left(cell, kCell);
    }
    out << "\n";
  }
}

int run_noise(const NoiseOptions& options) {
  const runs::NoiseRequest request{options.input, options.json_path, options.csv_path,
                                   runs::noise_config_of(options.levels)};
  const runs::NoiseOutcome outcome = runs::noise_run(request);
  const runs::ImuRecording& recording = outcome.recording;
  const noise::ImuNoise& result = outcome.result;
  std::size_t still = 0;
  for (const noise::Dwell& d : result.dwells) still += d.size();
  std::ostringstream table;
  table << "sinscal noise: " << recording.imu_path << "\n"
        << recording.samples.size() << " samples at " << io::format_significant(1.0 / recording.dt, 6) << " Hz; "
        << result.dwells.size() << (result.dwells.size() == 1 ? " still segment, " : " still segments, ")
        << io::format_significant(static_cast<double>(still) * recording.dt, 6) << " s used; longest cluster "
        << io::format_significant(result.curves[0].back().tau, 4) << " s\n"
        << "still: dwells of " << io::format_significant(result.min_dwell_duration, 4) << " s and more, "
        << io::format_significant(100.0 * result.detection.still_fraction, 3) << " % of the 1 s blocks below the still "
        << "levels (gyro " << io::format_significant(result.detection.gyro_threshold / (kPi / 180.0), 3) << " deg/s"
        << (result.detection.bias_removed ? " from the data's own still rate, the bias removed" : " from the Earth rate")
        << ", accelerometer " << io::format_significant(result.detection.accel_threshold / kMicroG, 3) << " ug)\n"
        << "overlapping Allan deviation (IEEE Std 952); +-: 1-sigma from the independent clusters;\n"
        << "'< x': not identified (no slope region in the data), x is an upper bound\n\n";
  print_triad(table, result, 0, "gyro", kGyroTerms);
  print_triad(table, result, 3, "accelerometer", kAccelTerms);
  if (!options.json_path.empty()) table << "\nnoise terms written to " << options.json_path << "\n";
  if (!options.csv_path.empty()) table << "Allan curves written to " << options.csv_path << "\n";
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
  sub->add_option("--still-level", options->levels.still_level,
                  "the gyro's still level (e.g. \"0.5 deg/s\"): blocks of 1 s closer to rest are still; default: the "
                  "data's own (median + 10 MAD, within 2 deg/h .. 1 deg/s)")
      ->type_name("RATE");
  sub->add_option("--accel-still-level", options->levels.accel_still_level,
                  "the accelerometers' still level on | |f| - g | (e.g. \"0.01 m/s^2\"); default: the data's own")
      ->type_name("ACCELERATION");
  sub->add_option("--min-dwell", options->levels.min_dwell,
                  "the shortest still segment used (e.g. \"2 s\"); default 10 s, or 2 s when no 10 s segment exists")
      ->type_name("TIME");
  commands.push_back({sub, [options] { return run_noise(*options); }});
}

}  // namespace sinscal::cli
