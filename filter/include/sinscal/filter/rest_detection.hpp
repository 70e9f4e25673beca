// Rest detection from the IMU data alone (runs without a reference attitude), with thresholds from
// the data.
//
// Window means. With W = 2h + 1 samples (h = round(window / 2 / dt), dt the mean sample interval
// of the run: (t_last - t_first) / (N - 1), so that rounded time stamps, e.g. float32 ones, do not
// enter), x_bar[a, b] = sum_{k=a..b} x_k / ((b - a + 1) dt) for the rate (x = dtheta) and the
// specific force (x = dv). Three statistics at each sample k (within a window of the ends of the
// data, those of the nearest sample with full windows):
//   level   L_k = | |omega_bar[k-h, k+h]| - Omega_ie |                          (a turn at any rate)
//   changes G_k = |omega_bar[k, k+W-1] - omega_bar[k-W, k-1]|,
//           A_k = |f_bar[k, k+W-1] - f_bar[k-W, k-1]|                (the start and end of motion)
// The changes do not depend on the per-position offsets of a still IMU (biases and scale factors
// projected on Earth rate and gravity), only on the noise: for a still sample G and A are the
// norms of a difference of two independent window means, Maxwell distributed with scale
// sigma_d = sqrt(2) sigma_mean (median 1.5382 sigma_d). The noise scale of each sensor is taken
// from the median over the whole run, sigma_d = median(G) / 1.5382 (the run is mostly still or
// turning at constant rate, where the change is noise too; the ramps are a small fraction), and a
// sample is at rest when
//   L_k <= Omega_ie + K sqrt(3) sigma_d,g / sqrt(2)    (Earth rate is the physical floor: a still
//                                                       gyro triad reads it plus its bias)
//   G_k <= K sigma_d,g + 1e-3 Omega_ie,   A_k <= K sigma_d,a + 1e-6 g
// with K = kRestNoiseFactor = 8 (a Maxwell variable exceeds 8 sigma with probability 1e-13: a
// still sample is not refused for noise; the small floors keep noise-free data at a finite
// threshold). Given thresholds (RestDetectionConfig, > 0) replace the data's: gyro_threshold for
// L and G, accel_threshold for A.
// A MEMS gyro's bias (degrees per second) hides Earth rate: with level_from_still_data the level is
//   L_k = |omega_bar[k-h, k+h] - omega_still|,  omega_still the per-axis median of omega_bar over
//   the samples whose changes G, A pass (bias plus Earth rate in b),
// and its threshold 2 Omega_ie + K sqrt(3) sigma_d,g / sqrt(2) (Earth rate in b differs between two
// positions by up to 2 Omega_ie).
// Trimming. A run of rest samples that borders on motion loses one window W at that end: the last
// W samples before a turn still hold the part of the turn's ramp below the thresholds (a change
// test at k sees W samples ahead, so the first refused sample lies up to W before the motion the
// thresholds can see; the trim adds a second W). Runs shorter than min_rest_duration after the trim
// are dropped. The interval is [t_begin, t_end], the time stamps of its first and last samples.
#pragma once

#include <limits>
#include <vector>

#include "sinscal/filter/settings.hpp"
#include "sinscal/filter/sources.hpp"

namespace sinscal {

// RestDetectionConfig and RestInterval are declared in settings.hpp (CalibrationConfig holds one).

inline constexpr double kRestNoiseFactor = 8.0;      // K above [-]
inline constexpr double kMaxwellMedian = 1.5382;     // median of |x|, x ~ N(0, I_3) [-]

/// What the detection found and with which thresholds (all SI).
struct RestDetection {
  std::vector<RestInterval> intervals;
  double sample_interval = 0.0;       // dt [s]
  std::size_t window_samples = 0;     // W [-]
  double gyro_noise = 0.0;            // sigma_d,g of the change statistic [rad/s]
  double accel_noise = 0.0;           // sigma_d,a [m/s^2]
  double gyro_level_threshold = 0.0;  // on L [rad/s]
  double gyro_change_threshold = 0.0; // on G [rad/s]
  double accel_change_threshold = 0.0;  // on A [m/s^2]
  double trim = 0.0;                  // removed at each end next to motion [s] (W dt)
  bool thresholds_from_data = true;   // false: the config's thresholds
  Vector3 still_rate = Vector3::Zero();  // level_from_still_data: the still rate removed from L [rad/s]
  // The smallest level L over the samples whose changes G and A pass (the stillest rate of the data;
  // infinity when no sample passes them): above gyro_level_threshold, the level alone refuses every
  // still sample, e.g. a gyro bias that hides Earth rate [rad/s].
  double stillest_level = std::numeric_limits<double>::infinity();
};

/// The rest intervals of the data (one pass over `imu`, which is rewound before and after; the
/// statistics of the whole run are held in memory, 64 bytes a sample). `gravity` is the local
/// gravity magnitude [m/s^2]. Throws std::invalid_argument on a bad config, fewer than two samples
/// or time stamps that do not increase.
RestDetection detect_rest(ImuSource& imu, double gravity, const RestDetectionConfig& config);

/// True if t lies in one of the (sorted, disjoint) intervals; `hint` speeds up increasing t.
bool inside_rest(const std::vector<RestInterval>& intervals, double t, std::size_t& hint);

}  // namespace sinscal
