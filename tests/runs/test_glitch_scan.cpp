// The glitch pre-scan (runs/glitch_scan.hpp): on a synthetic turn, a spike and a bad reference row
// next to it found in two reads of each stream; the sources: spikes replaced at their samples only,
// bad rows skipped, every rewind the same.
#include <catch2/catch.hpp>
#include <algorithm>
#include <nlohmann/json.hpp>
#include <random>
#include <variant>
#include <vector>

#include "sinscal/filter/vector_sources.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/mechanization/so3.hpp"
#include "sinscal/runs/glitch_scan.hpp"

using namespace sinscal;

namespace {
constexpr double kDt = 0.01;           // [s] IMU at 100 Hz
constexpr double kRate = 0.5;          // [rad/s] the turn about z, from 1 s to 4 s
constexpr double kTurnStart = 1.0;     // [s] (at a sample's end: every sample has one rate)
constexpr double kTurnLength = 3.0;    // [s]
constexpr double kRowOffset = 0.0037;  // [s] reference rows at 10 Hz, inside the samples

double turned(double t) { return kRate * std::clamp(t - kTurnStart, 0.0, kTurnLength); }

// Counts the reads of a stream to its end.
template <class Source, class Sample>
class CountingSource : public Source {
 public:
  explicit CountingSource(Source& source) : source_(source) {}
  bool next(Sample& sample) override {
    const bool more = source_.next(sample);
    if (!more) ++reads;
    return more;
  }
  void rewind() override { source_.rewind(); }
  int reads = 0;

 private:
  Source& source_;
};
}  // namespace

TEST_CASE("the scan finds a spike and the bad reference row beside it, reading each stream twice", "[runs][glitch]") {
  // White noise of a navigation-grade IMU at 100 Hz (without it the spike would be the data's quantum).
  constexpr double kGyroNoise = 3e-8;   // [rad] per sample
  constexpr double kAccelNoise = 5e-6;  // [m/s] per sample
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<ImuSample> samples(501);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].t = kDt * static_cast<double>(k);
    samples[k].dtheta = Vector3(0.0, 0.0, turned(samples[k].t) - turned(samples[k].t - kDt));
    samples[k].dv = Vector3(0.0, 0.0, 9.8 * kDt);
    for (int i = 0; i < 3; ++i) {
      samples[k].dtheta(i) += kGyroNoise * gauss(rng);
      samples[k].dv(i) += kAccelNoise * gauss(rng);
    }
  }
  std::vector<ReferenceSample> rows(50);
  for (std::size_t j = 0; j < rows.size(); ++j) {
    rows[j].t = kRowOffset + 0.1 * static_cast<double>(j);
    rows[j].q_n_b = Quaternion(exp_so3(Vector3(0.0, 0.0, turned(rows[j].t))));
  }
  // Sample 150 (t 1.49-1.50 s) lies in the interval ending at row 15 (1.5037 s), which is rotated:
  // d_15 is the spike minus the rotation, d_16 the rotation. Only with the spike replaced do the two
  // cancel (residue 0.01 rad against half the rotation, 4.4e-3 rad, otherwise).
  constexpr double kSpike = 0.01;  // [rad]
  const double kRowAngle = 0.5 * 3.14159265358979323846 / 180.0;  // [rad]
  samples[150].dtheta.x() += kSpike;
  rows[15].q_n_b = rows[15].q_n_b * Quaternion(exp_so3(Vector3(0.0, kRowAngle, 0.0)));
  // The row's angle is half the difference of its residuals: exact to the rotation over one interval
  // times the angle (0.05 rad * 8.7e-3 rad).
  constexpr double kAngleTolerance = 1e-3 * 0.5;  // [rad]

  VectorImuSource imu_vector(samples);
  VectorReferenceSource reference_vector(rows);
  CountingSource<ImuSource, ImuSample> imu(imu_vector);
  CountingSource<ReferenceSource, ReferenceSample> reference(reference_vector);
  runs::GlitchScanFiles files;
  files.imu_name = "imu.csv";
  files.reference_name = "reference.csv";
  files.nominal_interval = kDt;
  const std::vector<Glitch> found = runs::scan_glitches(imu, &reference, files, runs::GlitchScanSite{}, GlitchConfig{});
  REQUIRE(found.size() == 2);
  const auto* spike = std::get_if<ImuSpike>(&found[0]);
  REQUIRE(spike != nullptr);
  CHECK(spike->index == 150);
  CHECK(spike->channel == 0);
  CHECK(spike->replacement == 0.5 * (samples[149].dtheta.x() + samples[151].dtheta.x()));
  CHECK(spike->size == samples[150].dtheta.x() - spike->replacement);
  const auto* row = std::get_if<BadReferenceRow>(&found[1]);
  REQUIRE(row != nullptr);
  CHECK(row->index == 15);
  CHECK(row->t_before == rows[14].t);
  CHECK(row->t_after == rows[16].t);
  CHECK(row->size == Approx(kRowAngle).margin(kAngleTolerance));
  CHECK(imu.reads == 2);
  CHECK(reference.reads == 2);

  // Without the glitches: nothing found, in the same reads.
  samples[150].dtheta.x() -= kSpike;
  rows[15].q_n_b = Quaternion(exp_so3(Vector3(0.0, 0.0, turned(rows[15].t))));
  VectorImuSource clean_imu(samples);
  VectorReferenceSource clean_reference(rows);
  CHECK(runs::scan_glitches(clean_imu, &clean_reference, files, runs::GlitchScanSite{}, GlitchConfig{}).empty());
}

TEST_CASE("RepairedImuSource replaces the spikes at their samples on every pass", "[runs][glitch]") {
  std::vector<ImuSample> samples(6);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].t = 0.01 * static_cast<double>(k + 1);
    samples[k].dtheta = Vector3::Constant(static_cast<double>(k));
    samples[k].dv = Vector3::Constant(-static_cast<double>(k));
  }
  VectorImuSource raw(samples);
  ImuSpike spike;
  spike.index = 3;
  spike.channel = 4;  // dv_y
  spike.replacement = 42.0;
  BadReferenceRow row;  // another kind: ignored by the IMU source
  row.index = 1;
  runs::RepairedImuSource repaired(raw, {spike, row});
  for (int pass = 0; pass < 2; ++pass) {
    repaired.rewind();
    ImuSample s;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      REQUIRE(repaired.next(s));
      CHECK(s.dv.y() == (k == 3 ? 42.0 : -static_cast<double>(k)));
      CHECK(s.dtheta == samples[k].dtheta);
    }
    CHECK_FALSE(repaired.next(s));
  }
}

TEST_CASE("ExcludingReferenceSource skips the excluded rows on every pass", "[runs][glitch]") {
  std::vector<ReferenceSample> rows(5);
  for (std::size_t k = 0; k < rows.size(); ++k) rows[k].t = static_cast<double>(k);
  VectorReferenceSource raw(rows);
  BadReferenceRow bad;
  bad.index = 2;
  ImuSpike spike;  // another kind at the same index: ignored by the reference source
  spike.index = 3;
  runs::ExcludingReferenceSource kept(raw, {bad, spike});
  for (int pass = 0; pass < 2; ++pass) {
    kept.rewind();
    std::vector<double> times;
    ReferenceSample s;
    while (kept.next(s)) times.push_back(s.t);
    CHECK(times == std::vector<double>{0.0, 1.0, 3.0, 4.0});
  }
}

TEST_CASE("a host clock's jitter is no spike, a spike in a jittered stream is found and sized in its own row",
          "[runs][glitch][clock]") {
  // imu_tk's xsens clock (docs/formats.md "Gaps and clock jitter"): 0.01 s steps, 0.0099 s once a
  // second, 0.009 s every ten; a MEMS gyro at rest reading 3 deg/s, each increment the rate times the
  // row's own interval (what io::BodyAxesImuSource makes of rates).
  constexpr double kGyroNoise = 4e-6;   // [rad] per sample (ARW 1.5 deg/sqrt(h) at 100 Hz)
  constexpr double kAccelNoise = 1e-4;  // [m/s] per sample
  const Vector3 rate(0.05, -0.03, 0.04);  // [rad/s]
  const Vector3 force(0.3, -0.2, 9.8);    // [m/s^2]
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<ImuSample> samples(3000);
  double t = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double dt = k % 1000 == 999 ? 0.009 : k % 100 == 99 ? 0.0099 : 0.01;
    t += dt;
    samples[k].t = t;
    samples[k].dtheta = rate * dt;
    samples[k].dv = force * dt;
    for (int i = 0; i < 3; ++i) {
      samples[k].dtheta(i) += kGyroNoise * gauss(rng);
      samples[k].dv(i) += kAccelNoise * gauss(rng);
    }
  }
  runs::GlitchScanFiles files;
  files.imu_name = "imu.csv";
  files.nominal_interval = kDt;
  VectorImuSource clean(samples);
  CHECK(runs::scan_glitches(clean, nullptr, files, runs::GlitchScanSite{}, GlitchConfig{}).empty());

  // A bit error in a short row (0.009 s, k = 1999): found, sized and replaced in that row's units.
  constexpr double kSpike = 0.05;  // [m/s]
  samples[1999].dv.y() += kSpike;
  VectorImuSource spiked(samples);
  const std::vector<Glitch> found = runs::scan_glitches(spiked, nullptr, files, runs::GlitchScanSite{}, GlitchConfig{});
  REQUIRE(found.size() == 1);
  const auto* spike = std::get_if<ImuSpike>(&found[0]);
  REQUIRE(spike != nullptr);
  CHECK(spike->index == 1999);
  CHECK(spike->channel == 4);
  // The neighbours' mean rate over the row's own 0.009 s: within the noise of the two neighbours.
  constexpr double kNoiseMargin = 5.0 * kAccelNoise;
  CHECK(spike->replacement == Approx(force.y() * 0.009).margin(kNoiseMargin));
  CHECK(spike->size == Approx(kSpike).margin(kNoiseMargin));
}
