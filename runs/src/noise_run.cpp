#include "sinscal/runs/noise_run.hpp"

#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/unit_strings.hpp"
#include "sinscal/runs/calibration_sources.hpp"

namespace sinscal::runs {

namespace {

/// A term as the JSON names it (docs/formats.md section 6, docs/noise.md).
struct TermKey {
  noise::NoiseTerm term;
  const char* json;
};

const TermKey kGyroKeys[3] = {{noise::NoiseTerm::white_noise, "angle_random_walk"},
                              {noise::NoiseTerm::bias_instability, "bias_instability"},
                              {noise::NoiseTerm::random_walk, "rate_random_walk"}};
const TermKey kAccelKeys[3] = {{noise::NoiseTerm::white_noise, "velocity_random_walk"},
                               {noise::NoiseTerm::bias_instability, "bias_instability"},
                               {noise::NoiseTerm::random_walk, "acceleration_random_walk"}};

nlohmann::json triad_json(const noise::ImuNoise& result, std::size_t first_channel, const TermKey (&keys)[3]) {
  nlohmann::json triad = nlohmann::json::object();
  for (const TermKey& key : keys) {
    nlohmann::json values = nlohmann::json::array();
    nlohmann::json sigmas = nlohmann::json::array();
    nlohmann::json regions = nlohmann::json::array();
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const noise::TermEstimate& e = result.terms[first_channel + axis].term(key.term);
      values.push_back(e.value);
      sigmas.push_back(e.identified ? nlohmann::json(e.value * e.relative_sigma) : nlohmann::json(nullptr));
      nlohmann::json region = {{"tau_read_s", e.tau_read}};
      if (e.identified) {
        region["tau_begin_s"] = e.tau_begin;
        region["tau_end_s"] = e.tau_end;
      }
      regions.push_back(region);
    }
    triad[key.json] = values;
    triad["sigma"][key.json] = sigmas;
    triad["region"][key.json] = regions;
  }
  return triad;
}

}  // namespace

ImuRecording read_imu_recording(const std::string& input) {
  ImuRecording r;
  r.imu_path = input;
  io::ImuLayout layout;
  std::optional<double> first_interval;
  io::TimeSeriesOptions options;
  const bool manifest = input.size() >= 5 && input.compare(input.size() - 5, 5, ".json") == 0;
  if (manifest) {
    const io::RunManifest run = io::load_run_manifest(input);
    r.imu_path = run.imu_path;
    layout = run.imu_layout;
    if (run.rate_hz) first_interval = options.nominal_interval = 1.0 / *run.rate_hz;
  }
  CsvImuSource raw(r.imu_path, options);
  io::BodyAxesImuSource body(raw, layout, first_interval, r.imu_path);
  ImuSource& source = layout.is_default() ? static_cast<ImuSource&>(raw) : body;
  // Back from b into the IMU's own axes: the analysis is per IMU channel, in SI increments.
  const Matrix3 C_imu_b = layout.C_b_imu.transpose();
  ImuSample sample;
  while (source.next(sample)) {
    if (!layout.is_default()) {
      sample.dtheta = C_imu_b * sample.dtheta;
      sample.dv = C_imu_b * sample.dv;
    }
    r.samples.push_back(sample);
  }
  if (r.samples.size() < 2 || !raw.nominal_interval()) {
    io::throw_input_error(r.imu_path, "", "expected at least two samples for a noise analysis, got " +
                                          std::to_string(r.samples.size()));
  }
  r.dt = *raw.nominal_interval();
  // docs/formats.md "Gaps and clock jitter": the analysis takes every sample as over the nominal
  // interval, so a jittered row's increments are scaled to it (the rate times the nominal step).
  // Steps within kIntervalRoundOff of the nominal (time stamps k / rate in floating point) are left.
  constexpr double kIntervalRoundOff = 1e-6;
  for (std::size_t k = 1; k < r.samples.size(); ++k) {
    const double step = r.samples[k].t - r.samples[k - 1].t;
    const double off = std::abs(step - r.dt);
    if (off > kIntervalRoundOff * r.dt && off <= options.gap_tolerance * r.dt) {
      r.samples[k].dtheta *= r.dt / step;
      r.samples[k].dv *= r.dt / step;
      ++r.rescaled_rows;
    }
  }
  return r;
}

nlohmann::json noise_to_json(const ImuRecording& recording, const noise::ImuNoise& result) {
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
  const noise::DwellDetection& detection = result.detection;
  nlohmann::json found = {{"min_dwell_s", result.min_dwell_duration},
                          {"gyro_still_level_rad_s", detection.gyro_threshold},
                          {"accelerometer_still_level_mps2", detection.accel_threshold},
                          {"still_fraction", detection.still_fraction},
                          {"bias_removed", detection.bias_removed},
                          {"rows_rescaled_to_nominal_interval", recording.rescaled_rows}};
  if (detection.bias_removed) {
    found["still_rate_rad_s"] = {detection.still_rate.x(), detection.still_rate.y(), detection.still_rate.z()};
  }
  doc["dwell_detection"] = found;
  doc["gyro"] = triad_json(result, 0, kGyroKeys);
  doc["accelerometer"] = triad_json(result, 3, kAccelKeys);
  nlohmann::json missing = nlohmann::json::array();
  for (std::size_t c = 0; c < noise::kChannels; ++c) {
    const TermKey(&keys)[3] = c < 3 ? kGyroKeys : kAccelKeys;
    for (const TermKey& key : keys) {
      if (!result.terms[c].term(key.term).identified) {
        missing.push_back(std::string(c < 3 ? "gyro." : "accelerometer.") + key.json + "[" + std::to_string(c % 3) +
                          "]");
      }
    }
  }
  doc["not_identified"] = missing;
  doc["method"] =
      "overlapping Allan deviation over the dwells (IEEE Std 952-1997 annex C); white noise read at tau = 1 s, "
      "bias instability = flat deviation / 0.664, random walk read at tau = 3 s; sigma: 1-sigma from the "
      "independent clusters (Lesage & Audoin 1973); a term in not_identified has no slope region in the data "
      "that the rest of the curve does not contradict (a value above another point's bound, a hump that falls "
      "faster than white noise: a periodic signal such as sway) and its number is an upper bound (SI units)";
  return doc;
}

std::string allan_to_csv(const noise::ImuNoise& result) {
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

namespace {

double positive_quantity(const std::string& text, io::Dimension dimension, const std::string& option) {
  double x = 0.0;
  try {
    x = io::parse_quantity(text, dimension);
  } catch (const std::invalid_argument& e) {
    throw io::UsageError(option + ": " + e.what());
  }
  if (!(x > 0.0)) throw io::UsageError(option + ": expected a positive value, got \"" + text + "\"");
  return x;
}

}  // namespace

noise::NoiseConfig noise_config_of(const NoiseLevels& levels) {
  noise::NoiseConfig config;
  if (!levels.still_level.empty()) {
    config.dwells.gyro_still_level = positive_quantity(levels.still_level, io::Dimension::angular_rate, "--still-level");
  }
  if (!levels.accel_still_level.empty()) {
    config.dwells.accel_still_level =
        positive_quantity(levels.accel_still_level, io::Dimension::acceleration, "--accel-still-level");
  }
  if (!levels.min_dwell.empty()) {
    config.dwells.min_dwell_duration = positive_quantity(levels.min_dwell, io::Dimension::time, "--min-dwell");
    config.short_dwell_duration = config.dwells.min_dwell_duration;
  }
  return config;
}

NoiseOutcome noise_run(const NoiseRequest& request) {
  NoiseOutcome outcome;
  outcome.recording = read_imu_recording(request.input);
  try {
    outcome.result = noise::analyse_imu_noise(outcome.recording.samples, outcome.recording.dt, request.config);
  } catch (const std::invalid_argument& e) {
    io::throw_input_error(outcome.recording.imu_path, "", e.what());
  }
  // Everything is computed before anything is written.
  outcome.json = noise_to_json(outcome.recording, outcome.result);
  const std::string json_text = request.json_path.empty() ? std::string() : io::dump_json(outcome.json);
  if (!request.csv_path.empty()) outcome.allan_csv = allan_to_csv(outcome.result);
  std::vector<std::pair<std::string, std::string>> files;
  if (!request.json_path.empty()) files.emplace_back(request.json_path, json_text);
  if (!request.csv_path.empty()) files.emplace_back(request.csv_path, outcome.allan_csv);
  io::write_files_atomically(files);
  return outcome;
}

}  // namespace sinscal::runs
