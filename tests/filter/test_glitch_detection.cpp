// The glitch tests of filter/glitch_detection.hpp on synthetic streams with a known answer: rate
// steps at every fractional position (never a spike), single spikes (found, exact size and
// replacement), a lever-arm impulse at a rate step (not a glitch), a rotated reference row
// (found, its angle) and a systematic gyro error (not a glitch).
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "sinscal/filter/glitch_detection.hpp"
#include "sinscal/mechanization/so3.hpp"

using namespace sinscal;

namespace {
constexpr double kDt = 0.01;              // [s] 100 Hz
constexpr double kGyroNoise = 3e-8;       // [rad] per sample (navigation grade ARW at 100 Hz)
constexpr double kAccelNoise = 5e-6;      // [m/s] per sample
constexpr double kTurnRate = 0.5;         // [rad/s] a fast table turn (29 deg/s)
// The reported size is x_k minus the mean of its noisy neighbours: exact to a few noise sigma
// (sigma of the size: 1.22 times the sample's noise).
constexpr double kSizeNoiseSigmas = 6.0;

// A turntable record: at rest, then a turn about z starting and stopping instantly at times that
// fall inside samples (fraction of the step's sample), gravity rotating in the accelerometers.
std::vector<ImuSample> turn_record(int samples, double start_fraction, std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<ImuSample> out;
  const double t_on = 1.0 + start_fraction * kDt;
  const double t_off = 3.0 + 0.37 * kDt;
  for (int k = 0; k < samples; ++k) {
    ImuSample s;
    s.t = (k + 1) * kDt;
    const double t0 = s.t - kDt;
    const double turning = std::max(0.0, std::min(s.t, t_off) - std::max(t0, t_on));
    s.dtheta = Vector3(gauss(rng), gauss(rng), gauss(rng)) * kGyroNoise;
    s.dtheta.z() += kTurnRate * turning;
    s.dv = Vector3(0.0, 0.0, 9.8 * kDt) + Vector3(gauss(rng), gauss(rng), gauss(rng)) * kAccelNoise;
    out.push_back(s);
  }
  return out;
}

ChannelThresholds thresholds_of(const std::vector<ImuSample>& data, const GlitchConfig& config) {
  std::array<RobustScale, 6> scales;
  for (std::size_t k = 1; k + 1 < data.size(); ++k) {
    const Eigen::Matrix<double, 6, 1> e = second_difference(data[k - 1], data[k], data[k + 1]);
    for (std::size_t c = 0; c < 6; ++c) scales[c].add(e(static_cast<Eigen::Index>(c)));
  }
  return spike_thresholds(scales, ChannelThresholds::Zero(), kDt, 9.8, config);
}

std::vector<ImuSpike> spikes_of(const std::vector<ImuSample>& data, const GlitchConfig& config) {
  SpikeDetector detector(thresholds_of(data, config), config.max_lever_arm);
  std::vector<ImuSpike> found;
  for (const ImuSample& s : data) detector.push(s, found);
  return found;
}
}  // namespace

TEST_CASE("RobustScale gives the sigma of Gaussian data from its median", "[filter][glitch]") {
  // The median of 20000 samples: sampling error 1.25 / sqrt(20000) = 0.9 %, the bins 1.2 %.
  constexpr double kRelativeTolerance = 0.03;
  std::mt19937 rng(5);
  for (const double sigma : {1e-9, 3e-6, 0.2}) {
    std::normal_distribution<double> gauss(0.0, sigma);
    RobustScale scale;
    for (int i = 0; i < 20000; ++i) scale.add(gauss(rng));
    CHECK(std::abs(scale.sigma() / sigma - 1.0) < kRelativeTolerance);
  }
  RobustScale empty;
  CHECK(empty.sigma() == 0.0);
}

TEST_CASE("RobustScale bins a value where log10 puts it, also next to the bin edges", "[filter][glitch]") {
  // The histogram's definition (glitch_detection.cpp): bin floor((log10 |x| + 20) 200) of 6000,
  // clamped; the sigma of one value is its bin's geometric centre. Written out here with log10, the
  // definition the faster binning must match exactly.
  const auto sigma_of_one = [](double x) {
    const double position = (std::log10(std::abs(x)) + 20.0) * 200.0;
    const double bin = std::floor(std::clamp(position, 0.0, 5999.0));
    return std::pow(10.0, -20.0 + (bin + 0.5) / 200) * (1.0 / 0.6744897501960817);
  };
  const auto same_bin = [&](double x) {
    RobustScale scale;
    scale.add(x);
    return scale.sigma() == sigma_of_one(x);
  };
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> log_abs(-25.0, 12.0);
  int mismatches = 0;
  for (int i = 0; i < 20000; ++i) {
    const double x = std::pow(10.0, log_abs(rng));
    if (!same_bin(i % 2 == 0 ? x : -x)) ++mismatches;
  }
  // Every 7th edge and the doubles around it (within 4 ulp and within the 1e-9 margin).
  for (int k = 0; k <= 6000; k += 7) {
    const double edge = std::pow(10.0, -20.0 + k / 200.0);
    double below = edge;
    double above = edge;
    for (int u = 0; u < 4; ++u) {
      below = std::nextafter(below, 0.0);
      above = std::nextafter(above, 1.0e300);
      if (!same_bin(below) || !same_bin(above)) ++mismatches;
    }
    if (!same_bin(edge) || !same_bin(edge * (1.0 + 2e-9)) || !same_bin(edge * (1.0 - 2e-9))) ++mismatches;
    if (!same_bin(edge * (1.0 + 5e-10)) || !same_bin(edge * (1.0 - 5e-10))) ++mismatches;
  }
  // The binning splits each binary octave into 256 parts: their first values and the doubles below.
  for (int e = -70; e <= 36; ++e) {
    for (int j = 0; j < 256; j += 3) {
      const double first = std::ldexp(1.0 + j / 256.0, e);
      if (!same_bin(first) || !same_bin(std::nextafter(first, 0.0))) ++mismatches;
    }
  }
  CHECK(mismatches == 0);
}

TEST_CASE("rate steps at every position inside a sample are no spikes, single spikes are found exactly",
          "[filter][glitch]") {
  const GlitchConfig config;
  std::mt19937 rng(11);
  for (const double fraction : {0.0, 0.1, 0.5, 0.93}) {
    INFO("turn starting at fraction " << fraction << " of a sample");
    const std::vector<ImuSample> clean = turn_record(500, fraction, rng);
    CHECK(spikes_of(clean, config).empty());

    std::vector<ImuSample> corrupted = clean;
    corrupted[50].dtheta.x() += 0.003;  // at rest
    corrupted[200].dtheta.z() -= 0.01;  // while turning
    corrupted[350].dv.y() += 0.05;
    const std::vector<ImuSpike> found = spikes_of(corrupted, config);
    REQUIRE(found.size() == 3);
    const int channels[3] = {0, 2, 4};
    const std::size_t indices[3] = {50, 200, 350};
    const double sizes[3] = {0.003, -0.01, 0.05};
    for (int g = 0; g < 3; ++g) {
      CHECK(found[g].index == indices[g]);
      CHECK(found[g].channel == channels[g]);
      const double noise = channels[g] < 3 ? kGyroNoise : kAccelNoise;
      CHECK(found[g].size == Approx(sizes[g]).margin(kSizeNoiseSigmas * 1.22 * noise));
      CHECK(found[g].t == clean[indices[g]].t);
      const double mean = 0.5 * (channel_value(clean[indices[g] - 1], channels[g]) +
                                 channel_value(clean[indices[g] + 1], channels[g]));
      CHECK(found[g].replacement == mean);
    }
  }
}

TEST_CASE("a velocity impulse where the gyros step is the table's motion, not a glitch", "[filter][glitch]") {
  std::mt19937 rng(12);
  std::vector<ImuSample> data = turn_record(500, 0.0, rng);
  // omega x r for r = 0.1 m at the instant start (sample 100 holds the start at t = 1.0 s).
  data[100].dv.y() += kTurnRate * 0.1;
  CHECK(spikes_of(data, GlitchConfig()).empty());
  // 1 m/s is more than any lever arm's impulse (0.5 rad/s * max_lever_arm 0.5 m): a glitch.
  data[100].dv.x() += 1.0;
  const std::vector<ImuSpike> found = spikes_of(data, GlitchConfig());
  REQUIRE(found.size() == 1);
  CHECK(found[0].index == 100);
  CHECK(found[0].channel == 3);
}

TEST_CASE("a sample beyond the range is found on any axis, NaN included", "[filter][glitch]") {
  const ImuRange range;
  ImuSample s;
  s.dtheta = Vector3::Constant(range.max_rate * kDt);
  s.dv = Vector3::Constant(range.max_specific_force * kDt);
  CHECK_FALSE(out_of_range_channel(s, kDt, range));
  s.dv.z() = 1e308;
  CHECK(out_of_range_channel(s, kDt, range) == 5);
  s.dtheta.y() = std::numeric_limits<double>::quiet_NaN();
  CHECK(out_of_range_channel(s, kDt, range) == 1);
}

namespace {
// Reference rows of a turn about a tilted axis with the gyros' exact increments (Earth rate off).
struct ReferenceRecord {
  std::vector<Matrix3> C_n_b;
  std::vector<Matrix3> C_gyro;  // interval j: from row j-1 to row j
};

ReferenceRecord reference_record(int rows, double gyro_scale_error) {
  ReferenceRecord r;
  const Vector3 axis = Vector3(0.3, -0.5, 0.8).normalized();
  Matrix3 C = Matrix3::Identity();
  r.C_n_b.push_back(C);
  r.C_gyro.push_back(Matrix3::Identity());
  for (int j = 1; j < rows; ++j) {
    // Forward for the first half, back for the second: a systematic error changes sign with the turn.
    const double sign = j < rows / 2 ? 1.0 : -1.0;
    const Vector3 dtheta = axis * (sign * kTurnRate * kDt);
    C = C * exp_so3(dtheta);
    r.C_n_b.push_back(C);
    r.C_gyro.push_back(exp_so3(dtheta * (1.0 + gyro_scale_error)));
  }
  return r;
}

// The record's intervals through `detector`: the rows it flags.
std::vector<BadReferenceRow> push_rows(const ReferenceRecord& r, ReferenceRowDetector& detector) {
  std::vector<BadReferenceRow> found;
  for (std::size_t j = 1; j < r.C_n_b.size(); ++j) {
    ReferenceInterval interval;
    interval.row = j;
    interval.t = static_cast<double>(j) * kDt;
    interval.rotation = log_so3(r.C_gyro[j]).norm();
    interval.residual = reference_residual(r.C_n_b[j - 1], r.C_n_b[j], r.C_gyro[j], kDt, Vector3::Zero());
    detector.push(interval, found);
  }
  return found;
}

std::vector<BadReferenceRow> bad_rows(const ReferenceRecord& r, const GlitchConfig& config) {
  ReferenceRowDetector detector(0.0, config);  // no noise: the floors decide
  return push_rows(r, detector);
}
}  // namespace

TEST_CASE("a reference row rotated away from its neighbours and the gyros is found with its angle", "[filter][glitch]") {
  // The angle is half the difference of the two residuals, exact to the rotation over one
  // interval times the angle (5e-3 rad * 0.5 deg).
  constexpr double kAngleTolerance = 1e-4;  // [rad]
  const GlitchConfig config;
  // A scale-factor error below reference_relative, reversing with the turn: not a glitch.
  ReferenceRecord record = reference_record(200, 0.005);
  CHECK(bad_rows(record, config).empty());
  const double angle = 0.5 * 3.14159265358979323846 / 180.0;
  record.C_n_b[77] = record.C_n_b[77] * exp_so3(Vector3(0.0, angle, 0.0));
  const std::vector<BadReferenceRow> found = bad_rows(record, config);
  REQUIRE(found.size() == 1);
  CHECK(found[0].index == 77);
  CHECK(found[0].size == Approx(angle).margin(kAngleTolerance));
}

TEST_CASE("a reference row's decision holds for exactly the scales on its side of the flip", "[filter][glitch]") {
  // Row 77 rotated by 0.5 deg: both its residuals are 8.7e-3 rad, so with threshold_sigma 20 it
  // is flagged iff sigma < 8.7e-3 / 20 = 4.4e-4 rad (the floors are near 5e-5 rad).
  const GlitchConfig config;
  ReferenceRecord record = reference_record(200, 0.0);
  const double angle = 0.5 * 3.14159265358979323846 / 180.0;
  record.C_n_b[77] = record.C_n_b[77] * exp_so3(Vector3(0.0, angle, 0.0));
  const double flip = angle / config.reference_threshold_sigma;
  {
    ReferenceRowDetector detector(0.5 * flip, config);
    CHECK(push_rows(record, detector).size() == 1);
    CHECK(detector.same_decisions(0.5 * flip));
    CHECK(detector.same_decisions(0.9 * flip));
    CHECK(detector.same_decisions(0.0));
    CHECK_FALSE(detector.same_decisions(1.1 * flip));
  }
  {
    ReferenceRowDetector detector(2.0 * flip, config);
    CHECK(push_rows(record, detector).empty());
    CHECK(detector.same_decisions(1.1 * flip));
    CHECK(detector.same_decisions(100.0 * flip));
    CHECK_FALSE(detector.same_decisions(0.9 * flip));
  }
  // Clean rows never come near the sigma term: any scale decides them the same.
  ReferenceRowDetector clean(0.5 * flip, config);
  CHECK(push_rows(reference_record(200, 0.0), clean).empty());
  CHECK(clean.same_decisions(0.0));
  CHECK(clean.same_decisions(1e3 * flip));
}

namespace {

/// A hand's shake: a still IMU, then 2 s of a jerky rate about x (sum of sines up to 8 Hz, 2 rad/s)
/// with the specific force shaking alike (3 m/s^2), the table bounds of the config far exceeded.
std::vector<ImuSample> hand_shake_record(std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<ImuSample> out;
  for (int k = 0; k < 400; ++k) {
    ImuSample s;
    s.t = (k + 1) * kDt;
    const double t = s.t;
    const double on = (t > 1.0 && t < 3.0) ? 1.0 : 0.0;
    const double rate = on * (1.2 * std::sin(2.0 * units::kPi * 3.1 * t) + 0.8 * std::sin(2.0 * units::kPi * 7.7 * t + 0.4));
    const double force = on * (2.0 * std::sin(2.0 * units::kPi * 5.3 * t) + 1.0 * std::sin(2.0 * units::kPi * 8.1 * t + 1.1));
    s.dtheta = Vector3(gauss(rng), gauss(rng), gauss(rng)) * kGyroNoise + Vector3(rate * kDt, 0.0, 0.0);
    s.dv = Vector3(force * kDt, 0.0, 9.8 * kDt) + Vector3(gauss(rng), gauss(rng), gauss(rng)) * kAccelNoise;
    out.push_back(s);
  }
  return out;
}

/// spikes_of with the motion's dynamics (the glitch scan's order: sample k pushed with the level
/// about its middle sample k - 1 from the whole record).
std::vector<ImuSpike> spikes_with_motion(const std::vector<ImuSample>& data, const GlitchConfig& config) {
  SpikeDetector detector(thresholds_of(data, config), config.max_lever_arm);
  std::vector<ImuSpike> found;
  for (std::size_t k = 0; k < data.size(); ++k) {
    const ChannelThresholds level = config.motion_dynamics_factor * motion_dynamics_level(data, k > 0 ? k - 1 : 0);
    detector.push(data[k], found, &level);
  }
  return found;
}

}  // namespace

TEST_CASE("glitches: a hand's shake is the motion's own dynamics, a bit error inside it still a spike", "[glitch]") {
  std::mt19937 rng(17);
  std::vector<ImuSample> data = hand_shake_record(rng);
  GlitchConfig config;  // the table bounds: 100 deg/s^2, 100 deg/s
  // Against the table's dynamics the shake is full of spikes ...
  CHECK(spikes_of(data, config).size() > 10);
  // ... against its own dynamics none (measured on real hand sessions: at most 7.1 times the
  // surroundings; mems_grade's factor 10)
  config.motion_dynamics_factor = 10.0;
  CHECK(spikes_with_motion(data, config).empty());
  // A bit error in the middle of the shake: 0.5 rad on gyro x, 2 m/s on accelerometer z.
  data[200].dtheta.x() += 0.5;
  data[250].dv.z() += 2.0;
  const std::vector<ImuSpike> found = spikes_with_motion(data, config);
  REQUIRE(found.size() == 2);
  CHECK(found[0].index == 200);
  CHECK(found[0].channel == 0);
  CHECK(found[1].index == 250);
  CHECK(found[1].channel == 5);
}
