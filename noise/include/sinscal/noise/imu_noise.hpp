// Noise identification of a whole IMU recording: dwells (dwells.hpp), the Allan curve of each of the
// six channels over the dwells (allan.hpp), and the IEEE Std 952 terms of each (noise_fit.hpp).
// Channels 0-2: gyro x, y, z (rates [rad/s]); 3-5: accelerometer x, y, z (specific force [m/s^2]).
#pragma once

#include <array>
#include <vector>

#include "sinscal/mechanization/imu_sample.hpp"
#include "sinscal/noise/allan.hpp"
#include "sinscal/noise/dwells.hpp"
#include "sinscal/noise/noise_fit.hpp"

namespace sinscal::noise {

inline constexpr std::size_t kChannels = 6;

struct NoiseConfig {
  DwellDetectionConfig dwells;
  AllanConfig allan;
  FitConfig fit;
  /// No dwell of dwells.min_dwell_duration: the still runs of this length and more are pooled
  /// instead (a hand session's rests, a static recording with sway whose quiet stretches are short) [s].
  double short_dwell_duration = 2.0;
};

struct ImuNoise {
  double sample_interval = 0.0;                         // [s]
  std::vector<Dwell> dwells;                            // still segments used
  DwellDetection detection;                             // how they were found (thresholds, reference)
  double min_dwell_duration = 0.0;                      // the shortest dwell accepted [s]
  std::vector<std::size_t> cluster_samples;             // m of every curve point
  std::array<std::vector<AllanPoint>, kChannels> curves;  // Allan curve per channel
  std::array<ChannelNoise, kChannels> terms;             // fitted terms per channel
};

/// The analysis of the samples (sample interval dt [s]). The dwells of config.dwells, else (none of
/// that length) those of config.short_dwell_duration and more, pooled. Throws std::invalid_argument
/// when no dwell long enough for an Allan curve is found, or on a bad config.
ImuNoise analyse_imu_noise(const std::vector<ImuSample>& samples, double dt, const NoiseConfig& config = {});

}  // namespace sinscal::noise
