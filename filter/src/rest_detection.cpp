#include "sinscal/filter/rest_detection.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>

#include "sinscal/mechanization/earth.hpp"

namespace sinscal {

std::vector<RestInterval> detect_rest_intervals(ImuSource& imu, double gravity, const RestDetectionConfig& config) {
  if (!(config.window > 0.0) || !(config.gyro_threshold > 0.0) || !(config.accel_threshold > 0.0) ||
      !(config.min_rest_duration >= 0.0)) {
    throw std::invalid_argument("rest detection: window and thresholds must be positive");
  }
  struct Item {
    double t;
    double dt;
    Vector3 dtheta;
    Vector3 dv;
  };
  imu.rewind();
  ImuSample first;
  ImuSample sample;
  if (!imu.next(first) || !imu.next(sample)) throw std::invalid_argument("rest detection: fewer than two IMU samples");
  const double dt0 = sample.t - first.t;
  if (!(dt0 > 0.0)) throw std::invalid_argument("IMU time stamps are not increasing");
  const std::size_t h = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(0.5 * config.window / dt0)));

  std::vector<RestInterval> intervals;
  bool in_run = false;
  RestInterval run;
  const auto emit = [&](double t, bool rest) {
    if (rest) {
      if (!in_run) run.t_begin = t;
      in_run = true;
      run.t_end = t;
    } else if (in_run) {
      in_run = false;
      if (run.duration() >= config.min_rest_duration) intervals.push_back(run);
    }
  };

  std::deque<Item> buffer;  // samples center - h .. center + h (fewer at the ends)
  std::size_t center = 0;
  const auto classify = [&](std::size_t c) {
    const std::size_t begin = c >= h ? c - h : 0;
    const std::size_t end = std::min(c + h, buffer.size() - 1);
    Vector3 dtheta = Vector3::Zero();
    Vector3 dv = Vector3::Zero();
    double span = 0.0;
    for (std::size_t i = begin; i <= end; ++i) {
      dtheta += buffer[i].dtheta;
      dv += buffer[i].dv;
      span += buffer[i].dt;
    }
    const Vector3 omega_bar = dtheta / span;
    const Vector3 f_bar = dv / span;
    return std::abs(omega_bar.norm() - wgs84::kEarthRate) <= config.gyro_threshold &&
           std::abs(f_bar.norm() - gravity) <= config.accel_threshold;
  };
  bool first_emitted = false;
  double t_prev = first.t;
  do {
    const double dt = sample.t - t_prev;
    if (!(dt > 0.0)) throw std::invalid_argument("IMU time stamps are not increasing");
    buffer.push_back(Item{sample.t, dt, sample.dtheta, sample.dv});
    t_prev = sample.t;
    while (center + h < buffer.size()) {
      const bool rest = classify(center);
      if (!first_emitted) {
        emit(first.t, rest);  // the first sample (no interval of its own) goes with the second
        first_emitted = true;
      }
      emit(buffer[center].t, rest);
      ++center;
      while (center > h) {
        buffer.pop_front();
        --center;
      }
    }
  } while (imu.next(sample));
  for (; center < buffer.size(); ++center) {
    const bool rest = classify(center);
    if (!first_emitted) {
      emit(first.t, rest);
      first_emitted = true;
    }
    emit(buffer[center].t, rest);
  }
  emit(0.0, false);  // close the last run
  imu.rewind();
  return intervals;
}

bool inside_rest(const std::vector<RestInterval>& intervals, double t, std::size_t& hint) {
  // Invariant: every interval before `hint` ends before t.
  hint = std::min(hint, intervals.size());
  while (hint > 0 && intervals[hint - 1].t_end >= t) --hint;  // t went backwards (a new pass)
  while (hint < intervals.size() && intervals[hint].t_end < t) ++hint;
  return hint < intervals.size() && intervals[hint].t_begin <= t;
}

}  // namespace sinscal
