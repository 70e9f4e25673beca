#include "sinscal/noise/imu_noise.hpp"

#include <stdexcept>

namespace sinscal::noise {

ImuNoise analyse_imu_noise(const std::vector<ImuSample>& samples, double dt, const NoiseConfig& config) {
  ImuNoise result;
  result.sample_interval = dt;
  result.dwells = detect_dwells(samples, dt, config.dwells);
  if (result.dwells.empty()) throw std::invalid_argument("no still segment (dwell) found in the data");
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
