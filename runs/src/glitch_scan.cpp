#include "sinscal/runs/glitch_scan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <variant>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/mechanization/imu_axes.hpp"
#include "sinscal/mechanization/so3.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/runs/record_spool.hpp"

namespace sinscal::runs {

namespace {

using sinscal::units::kDeg;
using sinscal::units::kStandardGravity;
// The message of too many glitches lists at most this many.
constexpr std::size_t kMaxListedGlitches = 20;
// Fewer glitches than this are always accepted, whatever the fraction (a short run with one spike).
constexpr std::size_t kMinAllowedGlitches = 10;

std::string number_text(double x) { return io::format_significant(x, 6); }

// The result's "action" of a glitch.
const char* action_name(GlitchAction action) {
  switch (action) {
    case GlitchAction::replaced: return "replaced";
    case GlitchAction::excluded: return "excluded";
    case GlitchAction::reinitialised: return "reinitialised";
  }
  return "unknown";
}

std::string channel_name(int imu_channel) {
  const char* axes = "xyz";
  return std::string(imu_channel < 3 ? "dtheta_" : "dv_") + axes[imu_channel % 3];
}

// The IMU channel of a b channel, and the sign that maps a b value to it.
std::pair<int, double> imu_channel_of_b(const Matrix3& C_b_imu, int b_channel) {
  const auto [axis, sign] = imu_axis_along_b(C_b_imu, b_channel % 3);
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
       << (gyro ? range.max_rate / kDeg : range.max_specific_force / kStandardGravity)
       << (gyro ? " deg/s" : " g") << " (the sensor's range, calibration config \"imu_range\"), got an increment of "
       << value << (gyro ? " rad" : " m/s") << " over " << dt << " s";
  if (!files.layout.default_units()) what << " (converted from the file's units)";
  io::throw_input_error(files.imu_path, "line " + std::to_string(index + 2), what.str());
}

// An interval of ReferenceIntervals as kept between the scan's two reads (plain data for RecordSpool).
struct RecordedInterval {
  std::size_t row;
  double t_start;
  double t;
  double residual[3];
  double rotation;
};

// Intervals kept between the scan's reads: about 13 hours of 100 Hz reference rows (56 MiB); a
// longer reference is integrated again in the second read.
constexpr std::size_t kMaxRecordedIntervals = std::size_t{1} << 20;
using IntervalSpool = RecordSpool<RecordedInterval>;
// Gyro increments of one interval held back in the second read before they are integrated anyway
// (a sparse reference: memory bounded, 2 MiB).
constexpr std::size_t kMaxPendingIncrements = std::size_t{1} << 16;

// The intervals between consecutive reference rows inside the IMU data, each with the gyros'
// rotation over it and its residual d_j, from the IMU samples pushed in time order: a sample
// straddling a row is split in proportion to time (the rate constant over the sample); the first
// sample's increment precedes the data (its time is the start epoch). The rows are read as the
// samples reach them, so the reference file is read alongside the IMU file.
// The first read keeps its intervals in `record`; a later read of the same times given them as
// `replay` integrates the gyros only over the intervals with a sample pushed `changed` (a replaced
// spike, a rescaled increment) and takes the kept interval for the others, which would be computed
// from the same bytes by the same operations: the same interval bit for bit.
class ReferenceIntervals {
 public:
  using Visit = std::function<void(const ReferenceInterval&)>;
  ReferenceIntervals(ReferenceSource& reference, const Vector3& omega_ie_n, Visit visit,
                     IntervalSpool* record = nullptr, IntervalSpool* replay = nullptr)
      : reference_(reference), omega_ie_n_(omega_ie_n), visit_(std::move(visit)), record_(record), replay_(replay) {
    if (replay_ != nullptr) replay_->rewind();
  }

  void push(const ImuSample& s, bool changed = true) {
    if (!started_) {
      started_ = true;
      start_ = consumed_ = t_before_ = s.t;
      reference_.rewind();
      have_row_ = reference_.next(row_);
      take_rows_up_to(s.t);
      return;
    }
    const double length = s.t - t_before_;
    // A row inside the sample's interval takes the sample's share up to it.
    while (have_row_ && row_.t < s.t) {
      if (row_.t > consumed_) {
        integrate(s.dtheta, (row_.t - consumed_) / length, changed);
        consumed_ = row_.t;
      }
      take_row();
    }
    integrate(s.dtheta, (s.t - consumed_) / length, changed);
    consumed_ = s.t;
    t_before_ = s.t;
    take_rows_up_to(s.t);
  }

  /// The end of the data: rows at the last sample's time (to rounding) still close an interval.
  void finish() {
    while (have_row_ && (row_.t < start_ || std::abs(row_.t - consumed_) <= 1e-9 * std::max(1.0, std::abs(row_.t)))) {
      take_row();
    }
  }

 private:
  struct Increment {
    Vector3 dtheta;
    double fraction;
  };

  // C_gyro_ times the rotation of `fraction` of the increment; held back in a replay.
  void integrate(const Vector3& dtheta, double fraction, bool changed) {
    if (replay_ == nullptr) {
      C_gyro_ = C_gyro_ * exp_so3(dtheta * fraction);
      return;
    }
    pending_.push_back({dtheta, fraction});
    changed_ = changed_ || changed;
    if (pending_.size() == kMaxPendingIncrements) integrate_pending();
  }
  void integrate_pending() {
    for (const Increment& increment : pending_) C_gyro_ = C_gyro_ * exp_so3(increment.dtheta * increment.fraction);
    pending_.clear();
  }
  // Every row up to t, the data being integrated to t.
  void take_rows_up_to(double t) {
    while (have_row_ && row_.t <= t) take_row();
  }
  // Closes the interval ending at row_ (rows before the data are skipped) and reads the next row.
  void take_row() {
    if (row_.t >= start_) {
      if (previous_) visit_(close_interval());
      previous_ = row_;
      C_gyro_.setIdentity();
      pending_.clear();
      changed_ = false;
    }
    ++index_;
    have_row_ = reference_.next(row_);
  }
  // The interval from previous_ to row_: the replayed one if none of its samples changed.
  ReferenceInterval close_interval() {
    ReferenceInterval interval;
    RecordedInterval kept{};
    const bool have_kept = replay_ != nullptr && replay_->next(kept) && kept.row == index_;
    if (have_kept && !changed_) {
      interval.row = kept.row;
      interval.t_start = kept.t_start;
      interval.t = kept.t;
      interval.residual = Vector3(kept.residual[0], kept.residual[1], kept.residual[2]);
      interval.rotation = kept.rotation;
      previous_C_n_b_.reset();
      return interval;
    }
    integrate_pending();
    interval.row = index_;
    interval.t_start = previous_->t;
    interval.t = row_.t;
    interval.rotation = log_so3(C_gyro_).norm();
    const Matrix3 C_n_b0 = previous_C_n_b_ ? *previous_C_n_b_ : previous_->q_n_b.toRotationMatrix();
    const Matrix3 C_n_b1 = row_.q_n_b.toRotationMatrix();
    interval.residual = reference_residual(C_n_b0, C_n_b1, C_gyro_, earth_turn(row_.t - previous_->t));
    previous_C_n_b_ = C_n_b1;
    if (record_ != nullptr) {
      record_->append({interval.row, interval.t_start, interval.t,
                       {interval.residual.x(), interval.residual.y(), interval.residual.z()}, interval.rotation});
    }
    return interval;
  }

  // C_n1_n0 = exp(-[omega_ie_n x] dt) of reference_residual, the last one kept (regular rows
  // repeat a few interval lengths: the same bits, the same matrix).
  const Matrix3& earth_turn(double dt) {
    if (!(dt == turn_dt_)) {
      turn_dt_ = dt;
      turn_ = exp_so3(-omega_ie_n_ * dt);
    }
    return turn_;
  }

  ReferenceSource& reference_;
  Vector3 omega_ie_n_;
  double turn_dt_ = std::numeric_limits<double>::quiet_NaN();  // the interval of turn_ [s]
  Matrix3 turn_ = Matrix3::Identity();
  Visit visit_;
  IntervalSpool* record_;  // the first read's intervals are kept here (or null)
  IntervalSpool* replay_;  // a later read takes its unchanged intervals from here (or null)
  bool started_ = false;
  double start_ = 0.0;     // time of the first sample [s]
  double consumed_ = 0.0;  // time up to which the increments are integrated [s]
  double t_before_ = 0.0;  // time of the last sample pushed [s]
  Matrix3 C_gyro_ = Matrix3::Identity();  // C_b(previous row)_b(consumed)
  std::vector<Increment> pending_;  // a replay's increments of this interval not yet in C_gyro_
  bool changed_ = false;   // a sample of this interval was pushed changed (replay)
  ReferenceSample row_;    // the next row not yet taken (if have_row_)
  bool have_row_ = false;
  std::size_t index_ = 0;  // of row_
  std::optional<ReferenceSample> previous_;
  std::optional<Matrix3> previous_C_n_b_;  // previous_'s attitude as a matrix, once computed
};

// docs/formats.md "Gaps and clock jitter": the spike tests read each sample's increments as over
// the nominal interval (x dt_nominal / dt_k, the rate times the nominal step), so that a host clock's
// short or long rows (a 0.009 s row in a 0.01 s stream: 10 % less increment) are no spike. Steps
// within kIntervalRoundOff of the nominal (time stamps k / rate in floating point) are left as they are,
// and so are gaps bridged with --allow-gaps (beyond the jitter tolerance: the row may hold one sample's
// increments only, the missing ones lost).
constexpr double kIntervalRoundOff = 1e-6;
constexpr double kJitterTolerance = io::TimeSeriesOptions{}.gap_tolerance;

class NominalIntervals {
 public:
  /// The factor nominal / dt_k of the sample at t (1 for the first sample).
  double next(double t, double nominal) {
    double factor = 1.0;
    if (previous_t_ && nominal > 0.0) {
      const double dt = t - *previous_t_;
      const double off = std::abs(dt - nominal);
      if (dt > 0.0 && off > kIntervalRoundOff * nominal && off <= kJitterTolerance * nominal) factor = nominal / dt;
    }
    previous_t_ = t;
    return factor;
  }

 private:
  std::optional<double> previous_t_;
};

ImuSample scaled_sample(const ImuSample& s, double factor) {
  if (factor == 1.0) return s;
  ImuSample out = s;
  out.dtheta *= factor;
  out.dv *= factor;
  return out;
}

// What pass 1 finds.
struct ScanStatistics {
  std::size_t count = 0;     // samples
  double nominal_dt = 0.0;   // [s]
  std::array<RobustScale, 6> scales;  // of each channel's second difference
  ChannelThresholds quanta;  // smallest nonzero change between consecutive samples (0: none)
  // Of the components of d_j over the raw gyros: the repaired ones differ in the few intervals with a
  // spike, which do not move a median; pass 2 checks that its decisions hold with the repaired scale.
  RobustScale reference_scale;
};

// Pass 1: every sample against the range; the robust scales of each channel's second difference and
// (reading `reference`, if not null, alongside) of the reference residuals, whose intervals are kept
// in `intervals_kept` for pass 2.
ScanStatistics statistics(ImuSource& imu, ReferenceSource* reference, const GlitchScanFiles& files,
                          const GlitchScanSite& site, const GlitchConfig& config, IntervalSpool& intervals_kept) {
  ScanStatistics out;
  ChannelThresholds& quanta = out.quanta;
  quanta.setConstant(std::numeric_limits<double>::infinity());
  std::optional<ReferenceIntervals> intervals;
  if (reference != nullptr) {
    intervals.emplace(
        *reference, site.omega_ie_n,
        [&out](const ReferenceInterval& interval) {
          for (int i = 0; i < 3; ++i) out.reference_scale.add(interval.residual(i));
        },
        &intervals_kept);
  }
  imu.rewind();
  ImuSample before;        // scaled to the nominal interval
  ImuSample middle;        // raw
  ImuSample middle_scaled;
  ImuSample s;
  std::size_t& count = out.count;
  std::optional<double> first_dt = files.nominal_interval;
  NominalIntervals intervals_to_nominal;
  while (imu.next(s)) {
    if (count == 1) {
      if (!first_dt) first_dt = s.t - middle.t;
      if (const auto c = out_of_range_channel(middle, *first_dt, config.range)) fail_range(files, 0, middle, *first_dt, *c, config.range);
      out.nominal_dt = *first_dt;
    }
    if (count >= 1) {
      const double dt = s.t - middle.t;
      if (const auto c = out_of_range_channel(s, dt, config.range)) fail_range(files, count, s, dt, *c, config.range);
      for (int c = 0; c < 6; ++c) {
        const double change = std::abs(channel_value(s, c) - channel_value(middle, c));
        if (change > 0.0) quanta(c) = std::min(quanta(c), change);
      }
    }
    const ImuSample s_scaled = scaled_sample(s, intervals_to_nominal.next(s.t, first_dt.value_or(0.0)));
    if (count >= 2) {
      const Eigen::Matrix<double, 6, 1> e = second_difference(before, middle_scaled, s_scaled);
      for (std::size_t c = 0; c < 6; ++c) out.scales[c].add(e(static_cast<Eigen::Index>(c)));
    }
    if (intervals) intervals->push(s);
    before = middle_scaled;
    middle = s;
    middle_scaled = s_scaled;
    ++count;
  }
  if (count == 1) {
    const double dt = first_dt.value_or(0.0);
    if (const auto c = out_of_range_channel(middle, dt, config.range)) {
      if (dt > 0.0) fail_range(files, 0, middle, dt, *c, config.range);
    }
  }
  if (intervals) intervals->finish();
  intervals_kept.finish();
  quanta = quanta.unaryExpr([](double q) { return std::isfinite(q) ? q : 0.0; });
  return out;
}

// What pass 2 finds.
struct ScanFindings {
  std::vector<ImuSpike> spikes;
  std::vector<BadReferenceRow> rows;
  double repaired_sigma = 0.0;  // robust scale of d_j over the repaired gyros [rad]
  bool rows_hold = true;        // the rows' decisions are the same with repaired_sigma
};

// Pass 2: the spikes; the bad reference rows (reading `reference`, if not null, alongside) from
// the samples as the spike detector releases them repaired, one sample behind (the intervals of
// pass 1 in `intervals_kept` for those whose samples are unchanged).
ScanFindings spikes_and_rows(ImuSource& imu, ReferenceSource* reference, const ChannelThresholds& thresholds,
                             double nominal_dt, double reference_sigma, const GlitchScanSite& site,
                             const GlitchConfig& config, IntervalSpool& intervals_kept) {
  ScanFindings out;
  SpikeDetector spikes(thresholds, config.max_lever_arm);
  ReferenceRowDetector rows(reference_sigma, config);
  RobustScale repaired_scale;
  std::optional<ReferenceIntervals> intervals;
  if (reference != nullptr) {
    intervals.emplace(
        *reference, site.omega_ie_n,
        [&](const ReferenceInterval& interval) {
          for (int i = 0; i < 3; ++i) repaired_scale.add(interval.residual(i));
          rows.push(interval, out.rows);
        },
        nullptr, intervals_kept.usable() ? &intervals_kept : nullptr);
  }
  imu.rewind();
  ImuSample s;
  std::size_t count = 0;
  NominalIntervals intervals_to_nominal;
  // The factors of the last two samples pushed: [0] the one before the last, [1] the last.
  std::array<double, 2> factors{1.0, 1.0};
  // `scaled`: the sample's increments over the nominal interval (factor = nominal / its own).
  const auto push = [&](const ImuSample& scaled, double factor, const ChannelThresholds* motion_level) {
    const std::size_t found_before = out.spikes.size();
    spikes.push(scaled, out.spikes, motion_level);
    factors = {factors[1], factor};
    // The spikes found are of the sample before this one: back to its own interval.
    for (std::size_t k = found_before; k < out.spikes.size(); ++k) {
      out.spikes[k].size /= factors[0];
      out.spikes[k].replacement /= factors[0];
    }
    // The sample differs from pass 1's where a spike was replaced or its increments were rescaled.
    const bool changed = out.spikes.size() > found_before || factors[0] != 1.0;
    if (intervals && ++count >= 2) intervals->push(scaled_sample(spikes.repaired(), 1.0 / factors[0]), changed);
  };
  if (config.motion_dynamics_factor > 0.0) {
    // Pushing sample i decides on its middle one, i - 1, whose motion's dynamics need the samples up
    // to i - 1 + kMotionWindow + 1: sample i is pushed once sample i + kMotionWindow has been read.
    // `window` holds the scaled samples from base on (2 kMotionWindow + 3 at most: the second
    // differences from middle - kMotionWindow to middle + kMotionWindow), `window_factors` their factors.
    std::vector<ImuSample> window;
    std::vector<double> window_factors;
    std::size_t base = 0;
    std::size_t next = 0;  // the next sample to push
    const auto push_next = [&]() {
      const std::size_t middle = next > 0 ? next - 1 - base : 0;
      const ChannelThresholds level = config.motion_dynamics_factor * motion_dynamics_level(window, middle);
      push(window[next - base], window_factors[next - base], &level);
      ++next;
      while (next > base + kMotionWindow + 2) {
        window.erase(window.begin());
        window_factors.erase(window_factors.begin());
        ++base;
      }
    };
    std::size_t read = 0;
    while (imu.next(s)) {
      const double factor = intervals_to_nominal.next(s.t, nominal_dt);
      window.push_back(scaled_sample(s, factor));
      window_factors.push_back(factor);
      if (++read > kMotionWindow) push_next();
    }
    while (next < read) push_next();  // the last samples: their windows end with the data
  } else {
    while (imu.next(s)) {
      const double factor = intervals_to_nominal.next(s.t, nominal_dt);
      push(scaled_sample(s, factor), factor, nullptr);
    }
  }
  if (intervals && count >= 1) {
    intervals->push(scaled_sample(spikes.last(), 1.0 / factors[1]), factors[1] != 1.0);
    intervals->finish();
  }
  out.repaired_sigma = repaired_scale.sigma();
  out.rows_hold = rows.same_decisions(out.repaired_sigma);
  return out;
}

// The bad reference rows from the repaired samples with the repaired robust scale (pass 3, only
// when a row's decision in pass 2 depended on which scale).
std::vector<BadReferenceRow> reference_rows(ImuSource& repaired, ReferenceSource& reference, double sigma,
                                            const GlitchScanSite& site, const GlitchConfig& config) {
  std::vector<BadReferenceRow> found;
  ReferenceRowDetector detector(sigma, config);
  ReferenceIntervals intervals(reference, site.omega_ie_n,
                               [&](const ReferenceInterval& interval) { detector.push(interval, found); });
  repaired.rewind();
  ImuSample s;
  while (repaired.next(s)) intervals.push(s);
  intervals.finish();
  return found;
}

}  // namespace

std::vector<Glitch> scan_glitches(ImuSource& imu, ReferenceSource* reference, const GlitchScanFiles& files,
                                  const GlitchScanSite& site, const GlitchConfig& config) {
  // Without detection the reference is not read: the range checks only.
  ReferenceSource* scanned_reference = config.enabled ? reference : nullptr;
  IntervalSpool intervals_kept(kMaxRecordedIntervals);  // of pass 1, for pass 2
  const ScanStatistics stats = statistics(imu, scanned_reference, files, site, config, intervals_kept);
  imu.rewind();
  if (scanned_reference != nullptr) scanned_reference->rewind();
  if (!config.enabled || stats.count < 3) return {};
  const ChannelThresholds thresholds = spike_thresholds(stats.scales, stats.quanta, stats.nominal_dt, site.gravity, config);
  ScanFindings found =
      spikes_and_rows(imu, scanned_reference, thresholds, stats.nominal_dt, stats.reference_scale.sigma(), site, config,
                      intervals_kept);
  std::vector<Glitch> glitches(found.spikes.begin(), found.spikes.end());
  if (scanned_reference != nullptr) {
    if (!found.rows_hold) {
      RepairedImuSource repaired(imu, glitches);
      found.rows = reference_rows(repaired, *scanned_reference, found.repaired_sigma, site, config);
    }
    glitches.insert(glitches.end(), found.rows.begin(), found.rows.end());
    scanned_reference->rewind();
  }
  imu.rewind();
  const auto allowed = std::max(kMinAllowedGlitches,
                                static_cast<std::size_t>(config.max_glitch_fraction * static_cast<double>(stats.count)));
  if (glitches.size() > allowed) {
    std::string list;
    for (std::size_t k = 0; k < std::min(glitches.size(), kMaxListedGlitches); ++k) {
      list += "\n  " + glitch_message(glitch_report(glitches[k], files));
    }
    if (glitches.size() > kMaxListedGlitches) {
      list += "\n  ... and " + std::to_string(glitches.size() - kMaxListedGlitches) + " more";
    }
    throw io::InputError(files.imu_path + ": " + std::to_string(glitches.size()) + " glitches in " + std::to_string(stats.count) +
                     " samples, more than " + std::to_string(allowed) + " (calibration config \"glitch_detection\": "
                     "\"max_fraction\" " + number_text(config.max_glitch_fraction) +
                     "): expected a recording with isolated bad samples" +
                     // Hand or table motion that no table bound describes reads as spikes unless each is judged
                     // against the motion's own dynamics (off by default; mems_grade sets 10).
                     (config.motion_dynamics_factor > 0.0
                          ? std::string()
                          : std::string("; if hand or table motion is read as spikes, judge each against the motion's "
                                        "own dynamics: calibration config \"glitch_detection\": "
                                        "{\"motion_dynamics_factor\": 10} (as mems_grade)")) +
                     "; found:" + list);
  }
  return glitches;
}

std::vector<TimeSpan> attitude_exclusions(const std::vector<Glitch>& glitches) {
  std::vector<TimeSpan> spans;
  for (const Glitch& glitch : glitches) {
    const auto* g = std::get_if<BadReferenceRow>(&glitch);
    if (g == nullptr) continue;
    if (!spans.empty() && g->t_before <= spans.back().t_end) {
      spans.back().t_end = std::max(spans.back().t_end, g->t_after);
    } else {
      spans.push_back({g->t_before, g->t_after});
    }
  }
  return spans;
}

// ---- the repaired sources ----

RepairedImuSource::RepairedImuSource(ImuSource& raw, const std::vector<Glitch>& glitches) : raw_(&raw) {
  for (const Glitch& g : glitches) {
    if (const auto* spike = std::get_if<ImuSpike>(&g)) spikes_.push_back(*spike);
  }
  std::stable_sort(spikes_.begin(), spikes_.end(), [](const ImuSpike& a, const ImuSpike& b) { return a.index < b.index; });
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
    if (const auto* row = std::get_if<BadReferenceRow>(&g)) excluded_.push_back(row->index);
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

GlitchReport glitch_report(const ImuSpike& g, const GlitchScanFiles& files) {
  const auto [imu_channel, sign] = imu_channel_of_b(files.layout.C_b_imu, g.channel);
  return {files.imu_name, g.index + 2, g.t, channel_name(imu_channel), sign * g.size, GlitchAction::replaced};
}

GlitchReport glitch_report(const BadReferenceRow& g, const GlitchScanFiles& files) {
  return {files.reference_name, g.index + 2, g.t, "attitude", g.size, GlitchAction::excluded};
}

GlitchReport glitch_report(const NavigationReset& g, const GlitchScanFiles& files) {
  return {files.imu_name, g.index + 2, g.t, g.velocity ? "velocity" : "attitude", g.nis_per_dof,
          GlitchAction::reinitialised};
}

GlitchReport glitch_report(const Glitch& g, const GlitchScanFiles& files) {
  return std::visit([&](const auto& kind) { return glitch_report(kind, files); }, g);
}

std::string glitch_message(const GlitchReport& r) {
  std::ostringstream out;
  out.precision(6);
  out << r.file << " line " << r.line << " (t = " << r.t << " s): ";
  if (r.action == GlitchAction::replaced) {
    out << r.channel << " spike of " << r.size << (r.channel.rfind("dtheta", 0) == 0 ? " rad" : " m/s")
        << " against its neighbours, replaced by their mean";
  } else if (r.action == GlitchAction::excluded) {
    out << "reference attitude inconsistent with its neighbours and the gyros by " << r.size / kDeg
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
                    {"action", action_name(r.action)}});
  }
  return list;
}

}  // namespace sinscal::runs
