// Bad samples in a recording, found before the calibration passes (docs/formats.md "Glitches").
//
// Range: a sample whose rate |dtheta_i| / dt or specific force |dv_i| / dt on any axis exceeds the
// sensor's range (ImuRange) is no measurement at all: the caller rejects the file.
//
// IMU spike: one increment that leaves its neighbours and comes back. For channel x at sample k,
//   a = x_k - x_{k-1},  b = x_k - x_{k+1},  spike statistic s_k = sign(a) min(|a|, |b|) if a b > 0, else 0.
// A step of the rate (a rotation starting or stopping instantly, the SPEC's turntable) or a ramp
// gives s = 0 whatever its size: one of a, b is zero or they have opposite signs. A spike of size
// X gives s = X. The threshold per channel is the larger of
//   spike_threshold_sigma * sigma_c, sigma_c the robust scale (median absolute value / 0.6745) of the
//     second difference e_k = x_k - (x_{k-1} + x_{k+1}) / 2 over the whole file (the data's own noise,
//     quantisation included; rate steps are too few to move the median), and
//   the largest s the table's dynamics make in one sample, spike_dynamics_margin times: a rate
//     reversal at the table's angular acceleration alpha gives s = alpha dt^2 (gyro); a step of the
//     specific force against its trend (a ramp starting with an accelerometer off the axes) gives
//     up to the trend's change per sample, (omega_max g + alpha r_max) dt^2 (accelerometer), and
//   5 quanta of quantised data (counts flicker by one or two with the residue carried).
// An accelerometer spike at a sample where the gyros step (|dtheta_{k+1} - dtheta_{k-1}| above the
// gyro threshold) and no larger than the impulse omega x r of that step for r up to max_lever_arm
// (an accelerometer off the table's rotation centre, an instant start) is the table's motion,
// not a glitch; so is one of that size at the sample after it, whose neighbour the impulse is.
// (The rate step over the two intervals about the sample is bounded by twice its increment
// difference over their span, which is what the bound uses.)
// Motion's own dynamics (GlitchConfig::motion_dynamics_factor > 0, hand sessions): a candidate at
// sample k is a spike only if s_k also exceeds the factor times the largest |e_j| of its channel for
// 2 <= |j - k| <= kMotionWindow: a bit error stands out of its surroundings, a hand's jerk does not
// (measured on imucal's Ferraris session and imu_tk's xsens session at 20 robust sigma, rates over
// their own intervals: hand motion reaches at most 7.1 times its surroundings).
// A spike is replaced by the mean of its neighbours: a bit error carries no information about the
// motion, and the neighbours' mean is the increment of a rate smooth over the three samples.
//
// Reference row: the relative rotation between consecutive reference rows against the gyros'
// integrated increments over the same interval (with the Earth rate the reference frame n turns at):
//   d_j = log( C_n_b(j)^T exp(-[omega_ie_n x] (t_j - t_{j-1})) C_n_b(j-1) dC_gyro(j) )   [rad, in b(j)]
// A row rotated by delta gives d_j ~ -delta and d_{j+1} ~ +delta: two inconsistent intervals of
// opposite sign. Row j is flagged when |d_j| and |d_{j+1}| both exceed the threshold and their sum
// is less than half the smaller (a rotation the gyros did not see and then undid). The threshold:
// the larger of reference_threshold_sigma times the robust scale of the components of d,
// reference_floor, and reference_relative times the rotation over the intervals (the uncalibrated
// gyro's scale-factor and installation errors). A flagged row is excluded from the observations:
// no attitude observation between its neighbours (an interpolation across both intervals would
// assume one rate over them, wrong where a turn starts or stops inside them).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <variant>
#include <vector>

#include "sinscal/mechanization/imu_sample.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

/// The measurement range of the sensors, per axis.
struct ImuRange {
  double max_rate = 1000.0 * units::kDeg;                      // [rad/s]
  double max_specific_force = 50.0 * units::kStandardGravity;  // [m/s^2]
};

/// Settings of the glitch detection (docs/formats.md "Glitches" justifies the defaults).
struct GlitchConfig {
  bool enabled = true;                    // false: range checks only
  ImuRange range;
  double spike_threshold_sigma = 20.0;    // [-] spike threshold in robust sigma of the second difference
  double table_angular_acceleration = 100.0 * units::kDeg;  // [rad/s^2] the table's largest
  double table_rate = 100.0 * units::kDeg;                // [rad/s] the table's largest rate
  double spike_dynamics_margin = 3.0;     // [-] times the largest s the table's dynamics make
  double max_lever_arm = 0.5;             // [m] largest distance of an accelerometer from the table's axes
  double reference_threshold_sigma = 20.0;  // [-] in robust sigma of the reference-gyro residual
  double reference_floor = 10.0 * units::kArcsec;  // [rad]
  double reference_relative = 0.01;       // [-] of the rotation over the interval
  double max_glitch_fraction = 1e-3;      // more glitches per sample than this: the data are rejected [-]
  // > 0: a spike must also exceed this times the motion's own dynamics, the largest |second
  // difference| of its channel over the kMotionWindow samples on each side beyond its neighbours
  // (a hand's motion, which no table bound describes); 0: off [-].
  double motion_dynamics_factor = 0.0;
};

/// The samples on each side of a spike candidate whose second differences are its motion's dynamics
/// (GlitchConfig::motion_dynamics_factor): those at distance 2 .. kMotionWindow (the neighbours at
/// distance 1 carry half the spike).
inline constexpr std::size_t kMotionWindow = 5;

/// An IMU spike: one increment that leaves its neighbours and comes back, replaced by their mean.
struct ImuSpike {
  std::size_t index = 0;     // 0-based IMU sample
  double t = 0.0;            // [s]
  int channel = 0;           // 0-2 dtheta x, y, z, 3-5 dv x, y, z (the source's axes)
  double size = 0.0;         // x_k - (x_{k-1} + x_{k+1}) / 2 [rad or m/s]
  double replacement = 0.0;  // the value used instead [rad or m/s]
};

/// A reference row rotated against its neighbours and the gyros, excluded from the observations.
struct BadReferenceRow {
  std::size_t index = 0;  // 0-based reference row
  double t = 0.0;         // [s]
  double size = 0.0;      // |delta| [rad]
  double t_before = 0.0;  // time of the row before it [s]
  double t_after = 0.0;   // time of the row after it [s]
};

/// The navigation states reinitialised from the reference by the replay after a streak of gated
/// observations whose forced update would have been a jump (result.hpp: kMaxForcedNisPerDof).
struct NavigationReset {
  std::size_t index = 0;     // 0-based IMU sample of the epoch
  double t = 0.0;            // [s]
  double nis_per_dof = 0.0;  // of the update the streak would have forced
  int pass = 0;              // 1-based
  bool velocity = false;     // the velocity observation's streak (else the attitude's)
};

/// One glitch of a run: found by the pre-scan (a spike, a bad reference row) or met by the replay
/// (a navigation reset).
using Glitch = std::variant<ImuSpike, BadReferenceRow, NavigationReset>;

/// The channel of a sample (0-2 dtheta, 3-5 dv).
inline double& channel_value(ImuSample& s, int c) { return c < 3 ? s.dtheta(c) : s.dv(c - 3); }
inline double channel_value(const ImuSample& s, int c) { return c < 3 ? s.dtheta(c) : s.dv(c - 3); }

/// The first channel of `sample` (interval dt) beyond the range, if any.
std::optional<int> out_of_range_channel(const ImuSample& sample, double dt, const ImuRange& range);

/// Median of |x| over a stream, to 1.2 % (a histogram of log10 |x| with 200 bins per decade over
/// [1e-20, 1e10]): memory independent of the stream's length.
class RobustScale {
 public:
  RobustScale();
  void add(double x);
  /// Median |x| / 0.6745: the standard deviation of Gaussian x (0 without data).
  double sigma() const;

 private:
  std::vector<std::size_t> bins_;
  std::size_t zeros_ = 0;
  std::size_t count_ = 0;
};

using ChannelThresholds = Eigen::Matrix<double, 6, 1>;

/// The spike thresholds of the six channels from their robust scales, their quanta (the smallest
/// nonzero change between consecutive samples: the pulse weight of counts) and the nominal interval.
ChannelThresholds spike_thresholds(const std::array<RobustScale, 6>& scales, const ChannelThresholds& quanta, double dt,
                                   double gravity, const GlitchConfig& config);

/// Streaming spike detection over a sequence of samples (one look-ahead sample).
class SpikeDetector {
 public:
  SpikeDetector(const ChannelThresholds& thresholds, double max_lever_arm)
      : thresholds_(thresholds), max_lever_arm_(max_lever_arm) {}
  /// Feeds the next sample; appends the spikes of the sample before it to `found`. `motion_level`
  /// (optional): per channel the motion's dynamics about the sample before it times the config's
  /// factor (motion_dynamics_level), which a spike must exceed too.
  void push(const ImuSample& sample, std::vector<ImuSpike>& found, const ChannelThresholds* motion_level = nullptr);
  /// After two pushes or more: the sample before the last one pushed, its spikes replaced (final).
  const ImuSample& repaired() const { return before_; }
  /// The last sample pushed (the last of the data is never a spike: it has no look-ahead).
  const ImuSample& last() const { return middle_; }

 private:
  ChannelThresholds thresholds_;
  double max_lever_arm_;  // [m]
  std::size_t count_ = 0;
  ImuSample before_;  // sample count_-2 (repaired)
  ImuSample middle_;  // sample count_-1
  double impulse_before_ = 0.0;  // [m/s] the impulse bound of the sample before the middle one
};

/// The second difference of each channel at the middle of three samples (for RobustScale).
Eigen::Matrix<double, 6, 1> second_difference(const ImuSample& before, const ImuSample& middle, const ImuSample& after);

/// Per channel the largest |second difference| at distance 2 .. kMotionWindow from samples[centre]
/// (within the samples given), the motion's dynamics about it.
ChannelThresholds motion_dynamics_level(const std::vector<ImuSample>& samples, std::size_t centre);

/// One interval between consecutive reference rows with the gyros' rotation over it.
struct ReferenceInterval {
  std::size_t row = 0;       // index of the row ending the interval
  double t_start = 0.0;      // time of the row starting it [s]
  double t = 0.0;            // time of the row ending it [s]
  Vector3 residual = Vector3::Zero();  // d_j [rad]
  double rotation = 0.0;     // |log dC_gyro| [rad]
};

/// d_j of the interval from row (t0, C_n_b0) to row (t1, C_n_b1) with the gyros' rotation dC_gyro (b0 to b1).
Vector3 reference_residual(const Matrix3& C_n_b0, const Matrix3& C_n_b1, const Matrix3& C_b0_b1_gyro, double dt,
                           const Vector3& omega_ie_n);
/// The same with the turn of n over the interval given, C_n1_n0 = exp(-[omega_ie_n x] dt).
Vector3 reference_residual(const Matrix3& C_n_b0, const Matrix3& C_n_b1, const Matrix3& C_b0_b1_gyro,
                           const Matrix3& C_n1_n0);

/// Streaming detection of bad reference rows from consecutive intervals.
class ReferenceRowDetector {
 public:
  ReferenceRowDetector(double sigma, const GlitchConfig& config);
  /// Feeds the next interval; appends the row between it and the previous interval if bad.
  void push(const ReferenceInterval& interval, std::vector<BadReferenceRow>& found);
  /// Whether every row pushed so far would have been decided the same with robust scale `sigma`
  /// (a row is flagged iff the smaller of its two |d| exceeds the sigma term, given the other terms).
  bool same_decisions(double sigma) const;

 private:
  double sigma_threshold_;
  const GlitchConfig& config_;
  std::optional<ReferenceInterval> previous_;
  // The rows' critical sigma terms nearest to sigma_threshold_: the largest at or below it, the smallest above.
  double critical_below_ = -std::numeric_limits<double>::infinity();
  double critical_above_ = std::numeric_limits<double>::infinity();
};

}  // namespace sinscal
