#include "sinscal/noise/dwells.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sinscal/mechanization/earth.hpp"

namespace sinscal::noise {

namespace {

double median(std::vector<double> values) {
  const std::size_t half = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(half), values.end());
  const double upper = values[half];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(half));
  return 0.5 * (lower + upper);
}

/// median + factor * 1.4826 MAD, within [floor, ceiling].
double robust_threshold(const std::vector<double>& values, double factor, double floor, double ceiling) {
  const double centre = median(values);
  std::vector<double> deviations(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) deviations[i] = std::abs(values[i] - centre);
  const double sigma = 1.4826 * median(deviations);
  return std::min(std::max(centre + factor * sigma, floor), ceiling);
}

}  // namespace

std::vector<Dwell> detect_dwells(const std::vector<ImuSample>& samples, double dt, const DwellDetectionConfig& config) {
  return find_dwells(samples, dt, config).dwells;
}

DwellDetection find_dwells(const std::vector<ImuSample>& samples, double dt, const DwellDetectionConfig& config) {
  const bool config_ok = config.block_duration > 0.0 && std::isfinite(config.block_duration) &&
                         config.mad_factor > 0.0 && std::isfinite(config.mad_factor) && config.gyro_floor >= 0.0 &&
                         config.accel_floor >= 0.0 && config.gyro_ceiling >= config.gyro_floor &&
                         config.accel_ceiling >= config.accel_floor && config.min_dwell_duration >= 0.0 &&
                         std::isfinite(config.min_dwell_duration) && dt > 0.0 && std::isfinite(dt) &&
                         config.gyro_still_level >= 0.0 && std::isfinite(config.gyro_still_level) &&
                         config.accel_still_level >= 0.0 && std::isfinite(config.accel_still_level);
  if (!config_ok) throw std::invalid_argument("detect_dwells: bad configuration or sample interval");
  const std::size_t block = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(config.block_duration / dt)));
  const std::size_t blocks = samples.size() / block;
  if (blocks < 2) throw std::invalid_argument("detect_dwells: fewer than two averaging blocks of data");

  DwellDetection out;
  std::vector<double> rate_distance(blocks);
  std::vector<double> force(blocks);
  std::vector<Vector3> rates(blocks);
  const double block_time = static_cast<double>(block) * dt;
  for (std::size_t i = 0; i < blocks; ++i) {
    Vector3 dtheta = Vector3::Zero();
    Vector3 dv = Vector3::Zero();
    for (std::size_t k = i * block; k < (i + 1) * block; ++k) {
      dtheta += samples[k].dtheta;
      dv += samples[k].dv;
    }
    rates[i] = dtheta / block_time;
    rate_distance[i] = std::abs(dtheta.norm() / block_time - wgs84::kEarthRate);
    force[i] = dv.norm() / block_time;
  }
  if (config.remove_bias) {
    // The bias hides the Earth rate: distances from the data's own still rate.
    out.bias_removed = true;
    for (Eigen::Index axis = 0; axis < 3; ++axis) {
      std::vector<double> component(blocks);
      for (std::size_t i = 0; i < blocks; ++i) component[i] = rates[i](axis);
      out.still_rate(axis) = median(component);
    }
    for (std::size_t i = 0; i < blocks; ++i) rate_distance[i] = (rates[i] - out.still_rate).norm();
  }
  const double gravity = median(force);
  std::vector<double> force_distance(blocks);
  for (std::size_t i = 0; i < blocks; ++i) force_distance[i] = std::abs(force[i] - gravity);
  const double gyro_threshold = config.gyro_still_level > 0.0
                                    ? config.gyro_still_level
                                    : robust_threshold(rate_distance, config.mad_factor, config.gyro_floor, config.gyro_ceiling);
  const double accel_threshold =
      config.accel_still_level > 0.0
          ? config.accel_still_level
          : robust_threshold(force_distance, config.mad_factor, config.accel_floor, config.accel_ceiling);
  out.gyro_threshold = gyro_threshold;
  out.accel_threshold = accel_threshold;
  std::size_t still_blocks = 0;
  for (std::size_t i = 0; i < blocks; ++i) {
    if (rate_distance[i] <= gyro_threshold && force_distance[i] <= accel_threshold) ++still_blocks;
  }
  out.still_fraction = static_cast<double>(still_blocks) / static_cast<double>(blocks);

  std::vector<Dwell>& dwells = out.dwells;
  const std::size_t min_samples = static_cast<std::size_t>(std::ceil(config.min_dwell_duration / dt - 1e-9));
  std::size_t i = 0;
  while (i < blocks) {
    if (!(rate_distance[i] <= gyro_threshold && force_distance[i] <= accel_threshold)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < blocks && rate_distance[j] <= gyro_threshold && force_distance[j] <= accel_threshold) ++j;
    // Blocks [i, j) are still; drop the edge blocks that meet motion (not the ends of the data).
    std::size_t first = i;
    std::size_t last = j;
    if (first > 0) first += config.edge_blocks;
    if (last < blocks) last = last >= config.edge_blocks ? last - config.edge_blocks : 0;
    if (last > first) {
      Dwell dwell{first * block, last == blocks ? samples.size() : last * block};
      if (dwell.size() >= std::max<std::size_t>(min_samples, 3)) dwells.push_back(dwell);
    }
    i = j;
  }
  return out;
}

}  // namespace sinscal::noise
