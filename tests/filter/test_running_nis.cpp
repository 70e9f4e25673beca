// The running NIS of calibrate's history records (HistoryRecord's innovations, docs/formats.md
// "calibrate: INNOVATIONS.csv"): what `sinscal report --innovations` draws against its band.
#include <catch2/catch.hpp>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <vector>

#include "calibration_scenario.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {

// The two-sided band of the report (report.cpp kNisBandProbability).
constexpr double kBandProbability = 0.95;
// The share of windows inside the band of a consistent filter is binomial(N, 0.95): its standard
// deviation sqrt(0.95 0.05 / N) (the innovations of a consistent Kalman filter are white, so the
// windows are independent). Four standard deviations: a false alarm for about 1 seed in 16 000.
// Measured over seeds 1-8 of this scenario (last pass, 732 windows): 0.934-0.952 inside for the
// velocity (mean 0.945), 0.934-0.962 for the attitude (mean 0.946), the misses on both sides.
constexpr double kBinomialSigmas = 4.0;
constexpr double kExactVelocityObservation = 1e-6;  // [m/s], see below

struct BandCount {
  std::size_t windows = 0;
  std::size_t inside = 0;
  std::size_t innovations = 0;
};

/// Windows (records) of `pass` with innovations, and how many lie inside their chi-square band.
BandCount count_inside(const std::vector<HistoryRecord>& records, int pass, bool velocity) {
  BandCount count;
  const double tail = 0.5 * (1.0 - kBandProbability);
  for (const HistoryRecord& h : records) {
    if (h.pass != pass) continue;
    const std::size_t n = velocity ? h.velocity_innovations : h.attitude_innovations;
    const double nis = velocity ? h.velocity_nis : h.attitude_nis;
    count.innovations += n;
    if (n == 0) continue;
    const boost::math::chi_squared chi2(3.0 * static_cast<double>(n));
    ++count.windows;
    if (nis >= boost::math::quantile(chi2, tail) && nis <= boost::math::quantile(chi2, 1.0 - tail)) ++count.inside;
  }
  return count;
}

}  // namespace

TEST_CASE("running NIS of a simulated consistent run: inside its 95 % band for 95 % of the windows",
          "[calibrator][nis][slow]") {
  // The scenario whose attitude NIS per pass test_calibrator.cpp holds at 1 (navigation grade, the
  // noise the filter models, seed 7): 10 epochs per 1 s record, 30 degrees of freedom per window.
  const TurntableSequence seq = multi_position_sequence(30.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 7);
  CalibrationConfig config;
  config.site = seq.site;
  // The default zero-velocity noise (1e-4 m/s) allows for a real table's micro-motion, which the
  // simulator has none of: with it the velocity NIS per dof is ~0.08, below its band. A 1e-6 m/s
  // observation is exact next to the 1.6e-5 m/s the velocity random walk (5 ug/sqrt(Hz)) adds per
  // 0.1 s epoch, so the filter's model is then the simulation's.
  config.noise.velocity_observation = kExactVelocityObservation;
  std::vector<HistoryRecord> records;
  VectorImuSource imu(run.imu);
  VectorReferenceSource reference(run.reference);
  const CalibrationResult result = calibrate(config, imu, reference, [&](const HistoryRecord& h) { records.push_back(h); });
  REQUIRE(!result.passes.empty());
  for (const PassSummary& pass : result.passes) {
    for (const bool velocity : {true, false}) {
      const BandCount count = count_inside(records, pass.pass, velocity);
      // Every innovation of the pass is in exactly one record (accepted or not).
      CHECK(count.innovations == (velocity ? pass.velocity.updates + pass.velocity.rejected
                                           : pass.attitude.updates + pass.attitude.rejected));
      REQUIRE(count.windows > 300);
      const double share = static_cast<double>(count.inside) / static_cast<double>(count.windows);
      const double sd = std::sqrt(kBandProbability * (1.0 - kBandProbability) / static_cast<double>(count.windows));
      INFO("pass " << pass.pass << (velocity ? " velocity" : " attitude") << ": " << count.inside << " of "
                   << count.windows << " windows inside (" << share << "), sd " << sd);
      CHECK(std::abs(share - kBandProbability) < kBinomialSigmas * sd);
    }
  }
}
