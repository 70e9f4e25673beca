#include "sinscal/filter/glitch_detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "sinscal/mechanization/so3.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

namespace {
using sinscal::units::kDeg;
using sinscal::units::kStandardGravity;
// RobustScale's histogram: log10 |x| in [kLogMin, kLogMax) at kBinsPerDecade (10^(1/200) = 1.2 %).
constexpr double kLogMin = -20.0;
constexpr double kLogMax = 10.0;
constexpr int kBinsPerDecade = 200;
constexpr double kMadToSigma = 1.0 / 0.6744897501960817;  // Gaussian: median |x| = 0.6745 sigma
// A bad row's two residuals cancel to within (I - dC_gyro) delta; more than this fraction of the
// smaller one left over is a rotation the gyros saw (a systematic error), not one row's.
constexpr double kMaxCancellationResidue = 0.5;
// Quantised data (pulse counts) flicker by a count or two from sample to sample with the residue
// carried: a spike must exceed this many quanta.
constexpr double kQuantumMargin = 5.0;
constexpr std::size_t kBins = static_cast<std::size_t>((kLogMax - kLogMin) * kBinsPerDecade);
// A value this close (relative) to a bin edge is binned by log10 itself; farther away its bin
// from the edges is certain: 1e-9 relative is 8.7e-8 of a bin (200 / ln 10 bins per unit of ln),
// the rounding of log10, of the position and of the edges (std::pow) below 1e-11 of a bin.
constexpr double kEdgeMargin = 1e-9;

// The histogram bin of a = |x| > 0: (log10 a - kLogMin) kBinsPerDecade, clamped.
std::size_t log10_bin(double a) {
  const double position = (std::log10(a) - kLogMin) * kBinsPerDecade;
  return static_cast<std::size_t>(std::clamp(position, 0.0, static_cast<double>(kBins - 1)));
}

// The bins' lower edges 10^(kLogMin + k / kBinsPerDecade), k = 0 .. kBins.
const std::array<double, kBins + 1>& bin_edges() {
  static const std::array<double, kBins + 1> edges = [] {
    std::array<double, kBins + 1> e{};
    for (std::size_t k = 0; k <= kBins; ++k) {
      e[k] = std::pow(10.0, kLogMin + static_cast<double>(k) / kBinsPerDecade);
    }
    return e;
  }();
  return edges;
}

// The top bits of the mantissa that split a binary octave into parts narrower than a bin: 1/256
// of an octave is 0.34 of a bin (10^(1/200) = 2^(1/60.2)).
constexpr int kOctaveBits = 8;

int binary_exponent(double a) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &a, sizeof bits);
  return static_cast<int>((bits >> 52) & 0x7ff) - 1023;
}

// For each part of a binary octave from edge 1's to edge kBins - 1's, the bin of its lowest value
// (the largest k with edge[k] <= it, 0 if none): a value of the part is in that bin or the next.
struct OctaveParts {
  int first_exponent = 0;
  std::vector<std::uint16_t> bins;
};

const OctaveParts& octave_parts() {
  static const OctaveParts parts = [] {
    const std::array<double, kBins + 1>& edge = bin_edges();
    OctaveParts p;
    p.first_exponent = binary_exponent(edge[1]);
    const int last_exponent = binary_exponent(edge[kBins - 1]);
    std::size_t k = 0;
    for (int e = p.first_exponent; e <= last_exponent; ++e) {
      for (int j = 0; j < (1 << kOctaveBits); ++j) {
        const double lowest = std::ldexp(1.0 + j / static_cast<double>(1 << kOctaveBits), e);  // exact
        while (k + 1 <= kBins && edge[k + 1] <= lowest) ++k;
        p.bins.push_back(static_cast<std::uint16_t>(std::min(k, kBins - 1)));
      }
    }
    return p;
  }();
  return parts;
}

// log10_bin(a) without a logarithm away from the edges: the bin between the edges, from the
// octave part's bin and one comparison.
std::size_t histogram_bin(double a) {
  const std::array<double, kBins + 1>& edge = bin_edges();
  if (!(a > edge[1] * (1.0 + kEdgeMargin) && a < edge[kBins - 1] * (1.0 - kEdgeMargin))) return log10_bin(a);
  const OctaveParts& parts = octave_parts();
  std::uint64_t bits = 0;
  std::memcpy(&bits, &a, sizeof bits);
  const auto part = (static_cast<std::size_t>(binary_exponent(a) - parts.first_exponent) << kOctaveBits) |
                    static_cast<std::size_t>((bits >> (52 - kOctaveBits)) & ((1u << kOctaveBits) - 1));
  std::size_t bin = parts.bins[part];
  bin += static_cast<std::size_t>(a >= edge[bin + 1]);
  if (a < edge[bin] * (1.0 + kEdgeMargin) || a > edge[bin + 1] * (1.0 - kEdgeMargin)) return log10_bin(a);
  return bin;
}
}  // namespace

std::optional<int> out_of_range_channel(const ImuSample& sample, double dt, const ImuRange& range) {
  for (int c = 0; c < 6; ++c) {
    const double limit = (c < 3 ? range.max_rate : range.max_specific_force) * dt;
    // Written so that NaN is out of range too.
    if (!(std::abs(channel_value(sample, c)) <= limit)) return c;
  }
  return std::nullopt;
}

RobustScale::RobustScale() : bins_(kBins, 0) {}

void RobustScale::add(double x) {
  ++count_;
  const double a = std::abs(x);
  if (!(a > 0.0)) {
    ++zeros_;
    return;
  }
  ++bins_[histogram_bin(a)];
}

double RobustScale::sigma() const {
  if (count_ == 0) return 0.0;
  const std::size_t half = count_ / 2;
  std::size_t seen = zeros_;
  if (seen > half) return 0.0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen > half) {
      // The bin's geometric centre.
      const double log_abs = kLogMin + (static_cast<double>(b) + 0.5) / kBinsPerDecade;
      return std::pow(10.0, log_abs) * kMadToSigma;
    }
  }
  return std::pow(10.0, kLogMax) * kMadToSigma;
}

ChannelThresholds spike_thresholds(const std::array<RobustScale, 6>& scales, const ChannelThresholds& quanta, double dt,
                                   double gravity, const GlitchConfig& config) {
  // The largest spike statistic the table's motion makes in one sample (see the header).
  const double alpha = config.table_angular_acceleration;
  const double omega = config.table_rate;
  const double gyro_dynamics = alpha * dt * dt;
  const double accel_dynamics = (omega * gravity + alpha * config.max_lever_arm) * dt * dt;
  ChannelThresholds thresholds;
  for (int c = 0; c < 6; ++c) {
    const auto k = static_cast<std::size_t>(c);
    const double dynamics = c < 3 ? gyro_dynamics : accel_dynamics;
    thresholds(c) = std::max({config.spike_threshold_sigma * scales[k].sigma(), config.spike_dynamics_margin * dynamics,
                              kQuantumMargin * quanta[k]});
  }
  return thresholds;
}

Eigen::Matrix<double, 6, 1> second_difference(const ImuSample& before, const ImuSample& middle, const ImuSample& after) {
  Eigen::Matrix<double, 6, 1> e;
  for (int c = 0; c < 6; ++c) {
    e(c) = channel_value(middle, c) - 0.5 * (channel_value(before, c) + channel_value(after, c));
  }
  return e;
}

ChannelThresholds motion_dynamics_level(const std::vector<ImuSample>& samples, std::size_t centre) {
  ChannelThresholds level = ChannelThresholds::Zero();
  const std::size_t n = samples.size();
  for (std::size_t d = 2; d <= kMotionWindow; ++d) {
    for (const bool after : {false, true}) {
      if (!after && centre < d) continue;
      const std::size_t j = after ? centre + d : centre - d;
      if (j < 1 || j + 1 >= n) continue;
      const Eigen::Matrix<double, 6, 1> e = second_difference(samples[j - 1], samples[j], samples[j + 1]);
      level = level.cwiseMax(e.cwiseAbs());
    }
  }
  return level;
}

void SpikeDetector::push(const ImuSample& sample, std::vector<ImuSpike>& found, const ChannelThresholds* motion_level) {
  ++count_;
  if (count_ >= 3) {
    // The gyros step at the middle sample: the table started or stopped turning there.
    const Vector3 gyro_step = sample.dtheta - before_.dtheta;
    const bool gyro_steps = (gyro_step.cwiseAbs() - thresholds_.head<3>()).maxCoeff() > 0.0;
    // The largest impulse omega x r of the rate step, r up to max_lever_arm (0 without a step).
    const double span = sample.t - before_.t;
    const double impulse = gyro_steps && span > 0.0 ? 2.0 * gyro_step.norm() / span * max_lever_arm_ : 0.0;
    // The sample after a kept impulse has it for a neighbour: it is tested against that bound too.
    const double accel_exempt = std::max(impulse, impulse_before_);
    impulse_before_ = impulse;
    for (int c = 0; c < 6; ++c) {
      const double x = channel_value(middle_, c);
      const double a = x - channel_value(before_, c);
      const double b = x - channel_value(sample, c);
      const double statistic = std::min(std::abs(a), std::abs(b));
      if (!(a * b > 0.0) || statistic <= thresholds_(c)) continue;
      if (c >= 3 && statistic <= accel_exempt) continue;
      if (motion_level && statistic <= (*motion_level)(c)) continue;  // the motion's own dynamics
      ImuSpike g;
      g.index = count_ - 2;
      g.t = middle_.t;
      g.channel = c;
      g.replacement = 0.5 * (channel_value(before_, c) + channel_value(sample, c));
      g.size = x - g.replacement;
      found.push_back(g);
      // The next sample's neighbour is the repaired value.
      channel_value(middle_, c) = g.replacement;
    }
  }
  if (count_ >= 2) before_ = middle_;
  middle_ = sample;
}

Vector3 reference_residual(const Matrix3& C_n_b0, const Matrix3& C_n_b1, const Matrix3& C_b0_b1_gyro, double dt,
                           const Vector3& omega_ie_n) {
  // n turns at omega_ie_n with respect to i (position held): C_n1_n0 = exp(-[omega_ie_n x] dt).
  return reference_residual(C_n_b0, C_n_b1, C_b0_b1_gyro, exp_so3(-omega_ie_n * dt));
}

Vector3 reference_residual(const Matrix3& C_n_b0, const Matrix3& C_n_b1, const Matrix3& C_b0_b1_gyro,
                           const Matrix3& C_n1_n0) {
  const Matrix3 C_b1ref_b1gyro = C_n_b1.transpose() * C_n1_n0 * C_n_b0 * C_b0_b1_gyro;
  return log_so3(C_b1ref_b1gyro);
}

ReferenceRowDetector::ReferenceRowDetector(double sigma, const GlitchConfig& config)
    : sigma_threshold_(config.reference_threshold_sigma * sigma), config_(config) {}

void ReferenceRowDetector::push(const ReferenceInterval& interval, std::vector<BadReferenceRow>& found) {
  if (previous_) {
    const ReferenceInterval& p = *previous_;
    const double other_terms =
        std::max(config_.reference_floor, config_.reference_relative * std::max(p.rotation, interval.rotation));
    const double threshold = std::max(sigma_threshold_, other_terms);
    const double first = p.residual.norm();
    const double second = interval.residual.norm();
    const double smaller = std::min(first, second);
    const double residue = (p.residual + interval.residual).norm();
    // With the residue test passed and `smaller` above the other terms, the row is flagged iff
    // smaller > the sigma term: `smaller` is where the decision flips.
    if (residue < kMaxCancellationResidue * smaller && smaller > other_terms) {
      if (smaller > sigma_threshold_) {
        critical_above_ = std::min(critical_above_, smaller);
      } else {
        critical_below_ = std::max(critical_below_, smaller);
      }
    }
    if (first > threshold && second > threshold && residue < kMaxCancellationResidue * smaller) {
      BadReferenceRow g;
      g.index = p.row;
      g.t = p.t;
      g.t_before = p.t_start;
      g.t_after = interval.t;
      g.size = 0.5 * (interval.residual - p.residual).norm();
      found.push_back(g);
      // The row is excluded: the next interval starts at the row before it. The caller pushes
      // intervals between the rows it keeps, so nothing pairs with this one.
      previous_.reset();
      return;
    }
  }
  previous_ = interval;
}

bool ReferenceRowDetector::same_decisions(double sigma) const {
  const double sigma_threshold = config_.reference_threshold_sigma * sigma;
  return !(critical_above_ <= sigma_threshold) && !(critical_below_ > sigma_threshold);
}

}  // namespace sinscal
