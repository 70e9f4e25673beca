#include "sinscal/io/glitch_scan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/units.hpp"
#include "sinscal/mechanization/so3.hpp"

namespace sinscal::io {

namespace {

constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
// The message of too many glitches lists at most this many.
constexpr std::size_t kMaxListedGlitches = 20;
// Fewer glitches than this are always accepted, whatever the fraction (a short run with one spike).
constexpr std::size_t kMinAllowedGlitches = 10;

std::string number_text(double x) {
  std::ostringstream out;
  out.precision(6);
  out << x;
  return out.str();
}

// The IMU axis (and sign) of b axis `b`: C_b_imu is a signed permutation.
std::pair<int, double> imu_axis_of_b(const Matrix3& C_b_imu, int b) {
  int i = 0;
  while (C_b_imu(b, i) == 0.0) ++i;
  return {i, C_b_imu(b, i)};
}

std::string channel_name(int imu_channel) {
  const char* axes = "xyz";
  return std::string(imu_channel < 3 ? "dtheta_" : "dv_") + axes[imu_channel % 3];
}

// The IMU channel of a b channel, and the sign that maps a b value to it.
std::pair<int, double> imu_channel_of_b(const Matrix3& C_b_imu, int b_channel) {
  const auto [axis, sign] = imu_axis_of_b(C_b_imu, b_channel % 3);
  return {(b_channel < 3 ? 0 : 3) + axis, sign};
}

[[noreturn]] void fail_range(const GlitchScanFiles& files, std::size_t index, const ImuSample& s, double dt, int c,
                             const ImuRange& range) {
  const auto [imu_channel, sign] = imu_channel_of_b(files.layout.C_b_imu, c);
  const bool gyro = c < 3;
  const double value = sign * channel_value(s, c);
  std::ostringstream what;
  what.precision(6);
  what << "column " << imu_channel + 2 << " (" << channel_name(imu_channel) << "): expected "
       << (gyro ? "an angular rate within +-" : "a specific force within +-")
       << (gyro ? range.max_rate / kRadPerDeg : range.max_specific_force / kStandardGravity)
       << (gyro ? " deg/s" : " g") << " (the sensor's range, calibration config \"imu_range\"), got an increment of "
       << value << (gyro ? " rad" : " m/s") << " over " << dt << " s";
  if (!files.layout.default_units()) what << " (converted from the file's units)";
  throw_input_error(files.imu_path, "line " + std::to_string(index + 2), what.str());
}

// Pass 1: every sample against the range; the robust scale of each channel's second difference.
std::array<RobustScale, 6> range_and_scales(ImuSource& imu, const GlitchScanFiles& files, const GlitchConfig& config,
                                            double& nominal_dt, std::size_t& count, ChannelThresholds& quanta) {
  std::array<RobustScale, 6> scales;
  quanta.setConstant(std::numeric_limits<double>::infinity());
  imu.rewind();
  ImuSample before;
  ImuSample middle;
  ImuSample s;
  count = 0;
  std::optional<double> first_dt = files.nominal_interval;
  while (imu.next(s)) {
    if (count == 1) {
      if (!first_dt) first_dt = s.t - middle.t;
      if (const auto c = out_of_range_channel(middle, *first_dt, config.range)) fail_range(files, 0, middle, *first_dt, *c, config.range);
      nominal_dt = *first_dt;
    }
    if (count >= 1) {
      const double dt = s.t - middle.t;
      if (const auto c = out_of_range_channel(s, dt, config.range)) fail_range(files, count, s, dt, *c, config.range);
      for (int c = 0; c < 6; ++c) {
        const double change = std::abs(channel_value(s, c) - channel_value(middle, c));
        if (change > 0.0) quanta(c) = std::min(quanta(c), change);
      }
    }
    if (count >= 2) {
      const Eigen::Matrix<double, 6, 1> e = second_difference(before, middle, s);
      for (std::size_t c = 0; c < 6; ++c) scales[c].add(e(static_cast<Eigen::Index>(c)));
    }
    before = middle;
    middle = s;
    ++count;
  }
  if (count == 1) {
    const double dt = first_dt.value_or(0.0);
    if (const auto c = out_of_range_channel(middle, dt, config.range)) {
      if (dt > 0.0) fail_range(files, 0, middle, dt, *c, config.range);
    }
  }
  return scales;
}

// Pass 2: the spikes.
std::vector<Glitch> imu_spikes(ImuSource& imu, const ChannelThresholds& thresholds, double max_lever_arm) {
  std::vector<Glitch> found;
  SpikeDetector detector(thresholds, max_lever_arm);
  imu.rewind();
  ImuSample s;
  while (imu.next(s)) detector.push(s, found);
  return found;
}

// The gyros' rotation over (t_a, t_b] from a stream of samples, a sample straddling a bound split
// in proportion to time (the rate constant over the sample).
class GyroIntegrator {
 public:
  explicit GyroIntegrator(ImuSource& imu) : imu_(imu) {
    imu_.rewind();
    have_ = imu_.next(current_);
    start_ = current_.t;  // the first sample's increment precedes the data (the start epoch)
    consumed_ = current_.t;
    if (have_) advance();
  }
  double first_time() const { return start_; }
  /// C_b(from)_b(to) over (consumed, t]; false if the data end before t.
  bool rotate_to(double t, Matrix3& C) {
    C.setIdentity();
    while (have_ && current_.t <= t) {
      C = C * exp_so3(current_.dtheta * remaining_fraction());
      consumed_ = current_.t;
      advance();
    }
    if (!have_) return std::abs(t - consumed_) <= 1e-9 * std::max(1.0, std::abs(t));
    if (t > consumed_) {
      const double share = (t - consumed_) / (current_.t - t_before_);
      C = C * exp_so3(current_.dtheta * share);
      consumed_ = t;
    }
    return true;
  }

 private:
  double remaining_fraction() const { return (current_.t - consumed_) / (current_.t - t_before_); }
  void advance() {
    t_before_ = current_.t;
    have_ = imu_.next(current_);
  }

  ImuSource& imu_;
  ImuSample current_;
  bool have_ = false;
  double start_ = 0.0;
  double consumed_ = 0.0;  // time up to which the increments are used
  double t_before_ = 0.0;  // start of current_'s interval
};

// Every interval between consecutive reference rows inside the IMU data, with its residual.
template <class Visit>
void for_each_reference_interval(ImuSource& imu, ReferenceSource& reference, const Vector3& omega_ie_n, Visit visit) {
  GyroIntegrator gyro(imu);
  reference.rewind();
  ReferenceSample row;
  std::optional<ReferenceSample> previous;
  std::size_t index = 0;
  Matrix3 C_gyro;
  for (; reference.next(row); ++index) {
    if (row.t < gyro.first_time()) continue;
    if (!gyro.rotate_to(row.t, C_gyro)) break;
    if (previous) {
      ReferenceInterval interval;
      interval.row = index;
      interval.t_start = previous->t;
      interval.t = row.t;
      interval.rotation = log_so3(C_gyro).norm();
      interval.residual = reference_residual(previous->q_n_b.toRotationMatrix(), row.q_n_b.toRotationMatrix(), C_gyro,
                                             row.t - previous->t, omega_ie_n);
      visit(interval);
    }
    previous = row;
  }
}

std::vector<Glitch> reference_rows(ImuSource& imu, ReferenceSource& reference, const GlitchScanSite& site,
                                   const GlitchConfig& config) {
  RobustScale scale;
  for_each_reference_interval(imu, reference, site.omega_ie_n, [&](const ReferenceInterval& interval) {
    for (int i = 0; i < 3; ++i) scale.add(interval.residual(i));
  });
  std::vector<Glitch> found;
  ReferenceRowDetector detector(scale.sigma(), config);
  for_each_reference_interval(imu, reference, site.omega_ie_n,
                              [&](const ReferenceInterval& interval) { detector.push(interval, found); });
  return found;
}

}  // namespace

std::vector<Glitch> scan_glitches(ImuSource& imu, ReferenceSource* reference, const GlitchScanFiles& files,
                                  const GlitchScanSite& site, const GlitchConfig& config) {
  double nominal_dt = 0.0;
  std::size_t samples = 0;
  ChannelThresholds quanta;
  const std::array<RobustScale, 6> scales = range_and_scales(imu, files, config, nominal_dt, samples, quanta);
  quanta = quanta.unaryExpr([](double q) { return std::isfinite(q) ? q : 0.0; });
  imu.rewind();
  if (!config.enabled || samples < 3) return {};
  std::vector<Glitch> glitches = imu_spikes(imu, spike_thresholds(scales, quanta, nominal_dt, site.gravity, config), config.max_lever_arm);
  if (reference != nullptr) {
    RepairedImuSource repaired(imu, glitches);
    const std::vector<Glitch> rows = reference_rows(repaired, *reference, site, config);
    glitches.insert(glitches.end(), rows.begin(), rows.end());
    reference->rewind();
  }
  imu.rewind();
  const auto allowed = std::max(kMinAllowedGlitches,
                                static_cast<std::size_t>(config.max_glitch_fraction * static_cast<double>(samples)));
  if (glitches.size() > allowed) {
    std::string list;
    for (std::size_t k = 0; k < std::min(glitches.size(), kMaxListedGlitches); ++k) {
      list += "\n  " + glitch_message(glitch_report(glitches[k], files));
    }
    if (glitches.size() > kMaxListedGlitches) {
      list += "\n  ... and " + std::to_string(glitches.size() - kMaxListedGlitches) + " more";
    }
    throw InputError(files.imu_path + ": " + std::to_string(glitches.size()) + " glitches in " + std::to_string(samples) +
                     " samples, more than " + std::to_string(allowed) + " (calibration config \"glitch_detection\": "
                     "\"max_fraction\" " + number_text(config.max_glitch_fraction) +
                     "): expected a recording with isolated bad samples; found:" + list);
  }
  return glitches;
}

std::vector<TimeSpan> attitude_exclusions(const std::vector<Glitch>& glitches) {
  std::vector<TimeSpan> spans;
  for (const Glitch& g : glitches) {
    if (g.kind != GlitchKind::reference_row) continue;
    if (!spans.empty() && g.t_before <= spans.back().t_end) {
      spans.back().t_end = std::max(spans.back().t_end, g.t_after);
    } else {
      spans.push_back({g.t_before, g.t_after});
    }
  }
  return spans;
}

// ---- the repaired sources ----

RepairedImuSource::RepairedImuSource(ImuSource& raw, const std::vector<Glitch>& glitches) : raw_(&raw) {
  for (const Glitch& g : glitches) {
    if (g.kind == GlitchKind::imu_spike) spikes_.push_back(g);
  }
  std::stable_sort(spikes_.begin(), spikes_.end(), [](const Glitch& a, const Glitch& b) { return a.index < b.index; });
}

bool RepairedImuSource::next(ImuSample& sample) {
  if (!raw_->next(sample)) return false;
  while (cursor_ < spikes_.size() && spikes_[cursor_].index == index_) {
    channel_value(sample, spikes_[cursor_].channel) = spikes_[cursor_].replacement;
    ++cursor_;
  }
  ++index_;
  return true;
}

void RepairedImuSource::rewind() {
  raw_->rewind();
  index_ = 0;
  cursor_ = 0;
}

ExcludingReferenceSource::ExcludingReferenceSource(ReferenceSource& raw, const std::vector<Glitch>& glitches)
    : raw_(&raw) {
  for (const Glitch& g : glitches) {
    if (g.kind == GlitchKind::reference_row) excluded_.push_back(g.index);
  }
  std::sort(excluded_.begin(), excluded_.end());
}

bool ExcludingReferenceSource::next(ReferenceSample& sample) {
  for (;;) {
    if (!raw_->next(sample)) return false;
    const std::size_t row = row_++;
    if (cursor_ < excluded_.size() && excluded_[cursor_] == row) {
      ++cursor_;
      continue;
    }
    return true;
  }
}

void ExcludingReferenceSource::rewind() {
  raw_->rewind();
  row_ = 0;
  cursor_ = 0;
}

// ---- reports ----

GlitchReport glitch_report(const Glitch& g, const GlitchScanFiles& files) {
  GlitchReport r;
  r.t = g.t;
  r.size = g.size;
  switch (g.kind) {
    case GlitchKind::imu_spike: {
      const auto [imu_channel, sign] = imu_channel_of_b(files.layout.C_b_imu, g.channel);
      r.file = files.imu_name;
      r.line = g.index + 2;
      r.channel = channel_name(imu_channel);
      r.size = sign * g.size;
      break;
    }
    case GlitchKind::reference_row:
      r.file = files.reference_name;
      r.line = g.index + 2;
      r.channel = "attitude";
      break;
    case GlitchKind::navigation_reset:
      r.file = files.imu_name;
      r.line = g.index + 2;
      r.channel = g.velocity ? "velocity" : "attitude";
      break;
  }
  switch (g.action) {
    case GlitchAction::replaced: r.action = "replaced"; break;
    case GlitchAction::excluded: r.action = "excluded"; break;
    case GlitchAction::reinitialised: r.action = "reinitialised"; break;
  }
  return r;
}

std::string glitch_message(const GlitchReport& r) {
  std::ostringstream out;
  out.precision(6);
  out << r.file << " line " << r.line << " (t = " << r.t << " s): ";
  if (r.action == "replaced") {
    out << r.channel << " spike of " << r.size << (r.channel.rfind("dtheta", 0) == 0 ? " rad" : " m/s")
        << " against its neighbours, replaced by their mean";
  } else if (r.action == "excluded") {
    out << "reference attitude inconsistent with its neighbours and the gyros by " << r.size / kRadPerDeg
        << " deg, excluded";
  } else {
    out << "the " << r.channel << " observations rejected in a streak (NIS per dof " << r.size
        << "): navigation states reinitialised from the reference, their covariance reset";
  }
  return out.str();
}

nlohmann::json glitches_to_json(const std::vector<GlitchReport>& reports) {
  nlohmann::json list = nlohmann::json::array();
  for (const GlitchReport& r : reports) {
    list.push_back({{"file", r.file}, {"line", r.line}, {"t", r.t}, {"channel", r.channel}, {"size", r.size},
                    {"action", r.action}});
  }
  return list;
}

void apply_glitch_config(const JsonView& root, GlitchConfig& config) {
  if (auto range = root.find("imu_range")) {
    // {"gyro": "1000 deg/s", "accelerometer": "50 g"}: the sensors' measurement range per axis.
    reject_unknown_members(*range, {"gyro", "accelerometer"});
    if (auto v = range->find("gyro")) config.range.max_rate = read_non_negative_quantity(*v, Dimension::angular_rate);
    if (auto v = range->find("accelerometer")) {
      config.range.max_specific_force = read_non_negative_quantity(*v, Dimension::acceleration);
    }
    if (!(config.range.max_rate > 0.0) || !(config.range.max_specific_force > 0.0)) {
      range->fail("expected positive ranges");
    }
  }
  if (auto detection = root.find("glitch_detection")) {
    reject_unknown_members(*detection, {"enabled", "threshold_sigma", "table_angular_acceleration", "table_rate",
                                        "max_lever_arm_m", "reference_floor", "reference_relative", "max_fraction"});
    if (auto v = detection->find("enabled")) config.enabled = v->boolean();
    if (auto v = detection->find("threshold_sigma")) {
      config.spike_threshold_sigma = v->number_in(3.0, 1e6);
      config.reference_threshold_sigma = config.spike_threshold_sigma;
    }
    // [rad/s^2] (no unit strings: the unit tables have no angular acceleration).
    if (auto v = detection->find("table_angular_acceleration")) config.table_angular_acceleration = v->number_in(0.0, 1e6);
    if (auto v = detection->find("max_lever_arm_m")) config.max_lever_arm = v->number_in(0.0, 100.0);
    if (auto v = detection->find("table_rate")) config.table_rate = read_non_negative_quantity(*v, Dimension::angular_rate);
    if (auto v = detection->find("reference_floor")) config.reference_floor = read_non_negative_quantity(*v, Dimension::angle);
    if (auto v = detection->find("reference_relative")) config.reference_relative = v->number_in(0.0, 1.0);
    if (auto v = detection->find("max_fraction")) config.max_glitch_fraction = v->number_in(0.0, 1.0);
  }
}

}  // namespace sinscal::io
