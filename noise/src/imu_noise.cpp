#include "sinscal/noise/imu_noise.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace sinscal::noise {

namespace {
std::string short_text(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", x);
  return buffer;
}
}  // namespace

ImuNoise analyse_imu_noise(const std::vector<ImuSample>& samples, double dt, const NoiseConfig& config) {
  ImuNoise result;
  result.sample_interval = dt;
  // The first of: the Earth-rate test with the shortest dwell given, then with the short one; the
  // same with the gyro bias removed (a MEMS gyro, dwells.hpp).
  std::vector<DwellDetectionConfig> attempts;
  for (const bool remove_bias : {false, true}) {
    DwellDetectionConfig attempt = config.dwells;
    attempt.remove_bias = remove_bias;
    attempts.push_back(attempt);
    if (config.short_dwell_duration < config.dwells.min_dwell_duration) {
      attempt.min_dwell_duration = config.short_dwell_duration;
      attempts.push_back(attempt);
    }
  }
  for (const DwellDetectionConfig& attempt : attempts) {
    result.detection = find_dwells(samples, dt, attempt);
    result.min_dwell_duration = attempt.min_dwell_duration;
    if (!result.detection.dwells.empty()) break;
  }
  result.dwells = result.detection.dwells;
  if (result.dwells.empty()) {
    throw std::invalid_argument(
        "no still segment (dwell) of " + short_text(result.min_dwell_duration) + " s or more found in the data (" +
        std::to_string(static_cast<int>(std::lround(100.0 * result.detection.still_fraction))) +
        " % of the averaging blocks below the still levels, gyro " + short_text(result.detection.gyro_threshold) +
        " rad/s, accelerometer " + short_text(result.detection.accel_threshold) +
        " m/s^2): expected a recording at rest, or a higher still level or a shorter dwell (--still-level, --min-dwell)");
  }
  result.cluster_samples = cluster_sizes(result.dwells, config.allan);
  if (result.cluster_samples.size() < 2) {
    throw std::invalid_argument("the dwells are too short for an Allan curve (fewer than two cluster times)");
  }
  std::vector<double> channel(samples.size());
  for (std::size_t c = 0; c < kChannels; ++c) {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      channel[k] = c < 3 ? samples[k].dtheta[static_cast<Eigen::Index>(c)]
                         : samples[k].dv[static_cast<Eigen::Index>(c - 3)];
    }
    result.curves[c] = allan_deviation(channel, dt, result.dwells, result.cluster_samples);
    result.terms[c] = fit_noise_terms(result.curves[c], config.fit);
  }
  return result;
}

}  // namespace sinscal::noise
