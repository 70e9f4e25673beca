#include "sinscal/filter/rest_detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "sinscal/mechanization/earth.hpp"

namespace sinscal {

namespace {

constexpr double kGyroChangeFloor = 1e-3 * wgs84::kEarthRate;  // [rad/s]
constexpr double kAccelChangeFloorPerG = 1e-6;                // [-] times g

/// Prefix sums of the increments: the window means in O(1) each.
class PrefixSums {
 public:
  void push(const ImuSample& s) {
    dtheta_.push_back(dtheta_.back() + s.dtheta);
    dv_.push_back(dv_.back() + s.dv);
  }
  std::size_t size() const { return dtheta_.size() - 1; }
  /// Mean rate and specific force over samples [a, b] (inclusive, clipped to the data).
  Vector3 mean_rate(std::ptrdiff_t a, std::ptrdiff_t b, double dt) const { return mean(dtheta_, a, b, dt); }
  Vector3 mean_force(std::ptrdiff_t a, std::ptrdiff_t b, double dt) const { return mean(dv_, a, b, dt); }

 private:
  Vector3 mean(const std::vector<Vector3>& sums, std::ptrdiff_t a, std::ptrdiff_t b, double dt) const {
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(size());
    a = std::clamp<std::ptrdiff_t>(a, 0, n - 1);
    b = std::clamp<std::ptrdiff_t>(b, 0, n - 1);
    if (b < a) std::swap(a, b);
    return (sums[static_cast<std::size_t>(b + 1)] - sums[static_cast<std::size_t>(a)]) /
           (static_cast<double>(b - a + 1) * dt);
  }
  std::vector<Vector3> dtheta_{Vector3::Zero()};
  std::vector<Vector3> dv_{Vector3::Zero()};
};

double median_of(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// The thresholds of the detection: the config's, or from the data's own noise (kRestNoiseFactor).
void set_thresholds(const RestDetectionConfig& config, double gravity, RestDetection& result) {
  result.thresholds_from_data = !(config.gyro_threshold > 0.0) && !(config.accel_threshold > 0.0);
  if (config.gyro_threshold > 0.0) {
    result.gyro_level_threshold = config.gyro_threshold;
    result.gyro_change_threshold = config.gyro_threshold;
  } else {
    // The level's noise per axis: sigma_mean = sigma_d / sqrt(2), times sqrt(3) for a norm whose
    // direction is unknown (the noise of |omega_bar| exceeds one axis's when Omega_ie + bias is small).
    // From the still data: Earth rate in b differs between positions by up to 2 Omega_ie.
    const double floor = config.level_from_still_data ? 2.0 * wgs84::kEarthRate : wgs84::kEarthRate;
    result.gyro_level_threshold = floor + kRestNoiseFactor * std::sqrt(1.5) * result.gyro_noise;
    result.gyro_change_threshold = kRestNoiseFactor * result.gyro_noise + kGyroChangeFloor;
  }
  result.accel_change_threshold = config.accel_threshold > 0.0
                                      ? config.accel_threshold
                                      : kRestNoiseFactor * result.accel_noise + kAccelChangeFloorPerG * gravity;
}

// The level from the still data: per axis the median of the window means over the samples whose
// changes are at rest (bias plus Earth rate in b; the changes do not depend on it), then
// L_k = |omega_bar - it|.
void level_from_still_data(const PrefixSums& sums, std::ptrdiff_t h, double dt, const std::vector<double>& gyro_change,
                           const std::vector<double>& accel_change, RestDetection& result, std::vector<double>& level) {
  const std::size_t n = level.size();
  const std::ptrdiff_t last = static_cast<std::ptrdiff_t>(n) - 1;
  std::array<std::vector<double>, 3> still;
  std::vector<Vector3> means(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::ptrdiff_t k = static_cast<std::ptrdiff_t>(i);
    const std::ptrdiff_t centre = last >= 2 * h ? std::clamp(k, h, last - h) : k;
    means[i] = sums.mean_rate(centre - h, centre + h, dt);
    if (gyro_change[i] <= result.gyro_change_threshold && accel_change[i] <= result.accel_change_threshold) {
      for (int a = 0; a < 3; ++a) still[static_cast<std::size_t>(a)].push_back(means[i](a));
    }
  }
  if (!still[0].empty()) {
    for (int a = 0; a < 3; ++a) result.still_rate(a) = median_of(still[static_cast<std::size_t>(a)]);
  }
  for (std::size_t i = 0; i < n; ++i) level[i] = (means[i] - result.still_rate).norm();
}

// The runs of samples at rest, each trimmed by `trim` samples at a motion, at least `min_duration` long.
std::vector<RestInterval> rest_intervals(const std::vector<double>& times, const std::vector<double>& level,
                                         const std::vector<double>& gyro_change, const std::vector<double>& accel_change,
                                         const RestDetection& result, std::size_t trim, double min_duration) {
  std::vector<RestInterval> intervals;
  const std::size_t n = times.size();
  const auto at_rest = [&](std::size_t i) {
    return level[i] <= result.gyro_level_threshold && gyro_change[i] <= result.gyro_change_threshold &&
           accel_change[i] <= result.accel_change_threshold;
  };
  std::size_t i = 0;
  while (i < n) {
    if (!at_rest(i)) {
      ++i;
      continue;
    }
    std::size_t begin = i;
    while (i < n && at_rest(i)) ++i;
    std::size_t end = i - 1;  // last rest sample of the run
    if (begin > 0) begin += trim;
    if (end + 1 < n) end = end >= trim ? end - trim : 0;
    if (begin <= end && end < n && times[end] - times[begin] >= min_duration) {
      intervals.push_back(RestInterval{times[begin], times[end]});
    }
  }
  return intervals;
}

}  // namespace

RestDetection detect_rest(ImuSource& imu, double gravity, const RestDetectionConfig& config) {
  if (!(config.window > 0.0) || !(config.gyro_threshold >= 0.0) || !(config.accel_threshold >= 0.0) ||
      !(config.min_rest_duration >= 0.0)) {
    throw std::invalid_argument("rest detection: the window must be positive, thresholds and the minimum duration "
                                "not negative");
  }
  imu.rewind();
  PrefixSums sums;
  std::vector<double> times;
  ImuSample sample;
  while (imu.next(sample)) {
    if (!times.empty() && !(sample.t > times.back())) throw std::invalid_argument("IMU time stamps are not increasing");
    times.push_back(sample.t);
    sums.push(sample);
  }
  imu.rewind();
  if (times.size() < 2) throw std::invalid_argument("rest detection: fewer than two IMU samples");
  const std::size_t n = times.size();

  RestDetection result;
  const double dt = (times.back() - times.front()) / static_cast<double>(n - 1);
  const std::ptrdiff_t h = std::max<std::ptrdiff_t>(1, std::lround(0.5 * config.window / dt));
  const std::ptrdiff_t W = 2 * h + 1;
  result.sample_interval = dt;
  result.window_samples = static_cast<std::size_t>(W);
  result.trim = static_cast<double>(W) * dt;

  std::vector<double> level(n);
  std::vector<double> gyro_change(n);
  std::vector<double> accel_change(n);
  const std::ptrdiff_t last = static_cast<std::ptrdiff_t>(n) - 1;
  for (std::size_t i = 0; i < n; ++i) {
    const std::ptrdiff_t k = static_cast<std::ptrdiff_t>(i);
    // Near the ends of the data the windows are those of the nearest sample that has full ones
    // (a shorter window would be noisier than the thresholds assume).
    const std::ptrdiff_t centre = last >= 2 * h ? std::clamp(k, h, last - h) : k;
    level[i] = std::abs(sums.mean_rate(centre - h, centre + h, dt).norm() - wgs84::kEarthRate);
    const std::ptrdiff_t boundary = last + 1 >= 2 * W ? std::clamp(k, W, last + 1 - W) : std::clamp<std::ptrdiff_t>(k, 1, last);
    gyro_change[i] = (sums.mean_rate(boundary, boundary + W - 1, dt) - sums.mean_rate(boundary - W, boundary - 1, dt)).norm();
    accel_change[i] =
        (sums.mean_force(boundary, boundary + W - 1, dt) - sums.mean_force(boundary - W, boundary - 1, dt)).norm();
  }
  result.gyro_noise = median_of(gyro_change) / kMaxwellMedian;
  result.accel_noise = median_of(accel_change) / kMaxwellMedian;
  set_thresholds(config, gravity, result);
  if (config.level_from_still_data) level_from_still_data(sums, h, dt, gyro_change, accel_change, result, level);
  for (std::size_t i = 0; i < n; ++i) {
    if (gyro_change[i] <= result.gyro_change_threshold && accel_change[i] <= result.accel_change_threshold) {
      result.stillest_level = std::min(result.stillest_level, level[i]);
    }
  }

  result.intervals = rest_intervals(times, level, gyro_change, accel_change, result, static_cast<std::size_t>(W),
                                    config.min_rest_duration);
  return result;
}

bool inside_rest(const std::vector<RestInterval>& intervals, double t, std::size_t& hint) {
  // Invariant: every interval before `hint` ends before t.
  hint = std::min(hint, intervals.size());
  while (hint > 0 && intervals[hint - 1].t_end >= t) --hint;  // t went backwards (a new pass)
  while (hint < intervals.size() && intervals[hint].t_end < t) ++hint;
  return hint < intervals.size() && intervals[hint].t_begin <= t;
}

}  // namespace sinscal
