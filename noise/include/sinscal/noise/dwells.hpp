// Still segments (dwells) of a recording, found from the data alone.
//
// The increments are averaged over blocks of B = max(1, round(block_duration / dt)) samples; for
// block i, omega_i = sum dtheta / (B dt) and f_i = sum dv / (B dt). Its distances from rest,
//   r_i = | |omega_i| - Omega_ie |,     a_i = | |f_i| - g |,   g = median_i |f_i|,
// are compared with thresholds derived from the data: median + k * 1.4826 MAD (a robust mean and
// 1-sigma of the block values, which are at rest for most blocks of a static recording or of a
// turntable run), but at least the floors and at most the ceilings (when the turns take more of
// the run than the dwells, the median is a turning block: the ceiling still keeps the turns out). A block is still when both tests pass; runs of still
// blocks are dwells, each shortened by `edge_blocks` blocks at every end where it meets motion (the
// blocks that straddle the start or stop of a rotation), and kept if at least min_dwell_duration
// long. A turn at a constant rate about an axis through the IMU keeps |f| unchanged: the gyro test
// finds it; the accelerometer test finds the table's accelerations and lever-arm forces.
// A gyro bias larger than the ceiling (MEMS: degrees per second) hides the Earth rate: with
// remove_bias the distance is taken from the data's own still rate instead, the bias removed:
// r_i = |omega_i - omega_still|, omega_still the per-axis median of the block rates (a hand session
// or a static recording is at rest for most blocks). From the data alone a constant turn about the
// vertical cannot be told from such a bias: noise/imu_noise.hpp uses it only when the Earth-rate
// test finds no dwell at all.
// The user may give the still levels (gyro_still_level, accel_still_level > 0): those thresholds
// then replace the data's.
#pragma once

#include <vector>

#include "sinscal/mechanization/imu_sample.hpp"
#include "sinscal/noise/allan.hpp"

namespace sinscal::noise {

struct DwellDetectionConfig {
  double block_duration = 1.0;       // averaging block [s]
  double mad_factor = 10.0;          // threshold = median + mad_factor * 1.4826 MAD [-]
  double gyro_floor = 1.0e-5;        // smallest gyro threshold [rad/s] (2 deg/h; turns are >= 0.1 deg/s)
  double accel_floor = 1.0e-4;       // smallest accelerometer threshold [m/s^2] (10 ug)
  double gyro_ceiling = 1.7453292519943295e-2;  // largest gyro threshold [rad/s] (1 deg/s: above a MEMS bias)
  double accel_ceiling = 0.490332;   // largest accelerometer threshold [m/s^2] (0.05 g)
  std::size_t edge_blocks = 1;       // blocks dropped where a dwell meets motion [-]
  double min_dwell_duration = 10.0;  // shorter still runs are left out [s]
  double gyro_still_level = 0.0;     // > 0: the gyro threshold given [rad/s] (replaces the data's)
  double accel_still_level = 0.0;    // > 0: the accelerometer threshold given [m/s^2]
  bool remove_bias = false;          // r_i from the data's own still rate (see above)
};

/// The dwells and how they were found.
struct DwellDetection {
  std::vector<Dwell> dwells;
  double gyro_threshold = 0.0;   // [rad/s] on r_i
  double accel_threshold = 0.0;  // [m/s^2] on a_i
  bool bias_removed = false;     // r_i from the data's still rate (config remove_bias)
  Vector3 still_rate = Vector3::Zero();  // omega_still [rad/s] (bias_removed)
  double still_fraction = 0.0;   // of the blocks that pass both tests [-]
};

/// detect_dwells with the thresholds and the reference used.
DwellDetection find_dwells(const std::vector<ImuSample>& samples, double dt, const DwellDetectionConfig& config = {});

/// The dwells of the series (sample interval dt [s] > 0). A static recording gives one dwell of
/// all its samples. Throws std::invalid_argument on a bad config or fewer than two blocks.
std::vector<Dwell> detect_dwells(const std::vector<ImuSample>& samples, double dt,
                                 const DwellDetectionConfig& config = {});

}  // namespace sinscal::noise
