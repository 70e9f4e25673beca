// Noise on what real recordings give: the short rests of a hand session of a MEMS IMU whose gyro
// bias hides the Earth rate (dwells found from the data's own still rate, pooled), the fallback to
// 2 s dwells, and the still levels given by the user.
#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "sinscal/mechanization/units.hpp"
#include "sinscal/noise/imu_noise.hpp"
#include "sinscal/simulator/hand_session.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;
using namespace sinscal::noise;

namespace {

using sinscal::units::kDeg;
using sinscal::units::kMicroG;
// A correct estimate lies within 3 of its stated 1-sigma with probability 99.7 % (fixed seeds).
constexpr double kSigmas = 3.0;
constexpr double kRateHz = 100.0;

/// A MEMS IMU: gyro biases of degrees per second, ARW 1.5 deg/sqrt(h), VRW 100 ug/sqrt(Hz).
ImuSpec mems_spec() {
  ImuSpec spec;
  spec.gyro.fixed.bias = Vector3(2.5, -1.8, 3.0) * kDeg;
  spec.gyro.fixed.scale_factor_error = Vector3(0.01, -0.02, 0.015);
  spec.accelerometer.fixed.bias = Vector3(0.2, -0.1, 0.3);
  spec.gyro_noise.white_noise_density = 1.5 * kDeg / 60.0;
  spec.accelerometer_noise.white_noise_density = 100.0 * kMicroG;
  return spec;
}

struct Run {
  TurntableTrajectory trajectory;
  std::vector<ImuSample> samples;
};

Run simulate(std::vector<TurntableStep> steps, const ImuSpec& spec, std::uint64_t seed) {
  TurntableSequence q;
  q.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  q.rate_hz = kRateHz;
  q.steps = std::move(steps);
  Run run{TurntableTrajectory(q), {}};
  const TurntableSimulator simulator(run.trajectory, draw_parameters(spec, seed), spec, SimulationOptions{true, seed, {}});
  simulator.run([&](const ImuSample& s) { run.samples.push_back(s); }, {});
  return run;
}

/// Every dwell lies inside one true rest (samples k in (sample_begin, sample_end] of a static segment).
bool inside_true_rests(const Run& run, const std::vector<Dwell>& dwells) {
  for (const Dwell& d : dwells) {
    bool inside = false;
    for (const TurntableSegment& s : run.trajectory.segments()) {
      // Sample index i (0-based) is sample k = i + 1.
      if (!s.rotating && d.begin + 1 > s.sample_begin && d.end <= s.sample_end) inside = true;
    }
    if (!inside) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("a MEMS hand session: short rests found with the bias removed, pooled, ARW within its sigma", "[noise][mems]") {
  HandSessionSpec session;
  session.first_rest = 8.0;  // no rest of 10 s: the 2 s fallback is used
  session.positions = 30;
  session.rest_min = 3.0;
  session.rest_max = 9.0;
  session.seed = 4;
  const Run run = simulate(hand_session_steps(session, kRateHz), mems_spec(), 3);
  const ImuNoise result = analyse_imu_noise(run.samples, 1.0 / kRateHz);
  CHECK(result.detection.bias_removed);
  CHECK(result.min_dwell_duration == 2.0);
  CHECK(result.dwells.size() >= 20);
  CHECK(inside_true_rests(run, result.dwells));
  // The still rate is the gyro bias (plus the Earth rate's projection, 1e-4 of it).
  CHECK((result.detection.still_rate - mems_spec().gyro.fixed.bias).norm() < 0.05 * kDeg);
  const double arw = 1.5 * kDeg / 60.0;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const TermEstimate& n = result.terms[axis].white_noise;
    INFO("gyro axis " << axis << ": " << n.value << " +- " << n.relative_sigma * n.value << " against " << arw);
    REQUIRE(n.identified);
    CHECK(std::abs(n.value - arw) <= kSigmas * n.relative_sigma * n.value);
  }
}

TEST_CASE("the still levels and the shortest dwell are the user's when given", "[noise][mems]") {
  const Run run = simulate({TurntableStep::dwell(30.0)}, mems_spec(), 5);
  NoiseConfig config;
  // A gyro still level below the noise of a 1 s block (ARW 1.5 deg/sqrt(h): 4e-4 rad/s rms): nothing is still.
  config.dwells.gyro_still_level = 1e-6;
  CHECK_THROWS_WITH(analyse_imu_noise(run.samples, 1.0 / kRateHz, config),
                    Catch::Contains("no still segment") && Catch::Contains("--still-level"));
  // A level above it, and a shortest dwell longer than the recording: nothing either.
  config.dwells.gyro_still_level = 0.1 * kDeg;
  config.dwells.min_dwell_duration = 40.0;
  config.short_dwell_duration = 40.0;
  CHECK_THROWS_WITH(analyse_imu_noise(run.samples, 1.0 / kRateHz, config), Catch::Contains("40 s"));
  // The level with a shorter dwell: the whole recording.
  config.dwells.min_dwell_duration = 20.0;
  const ImuNoise result = analyse_imu_noise(run.samples, 1.0 / kRateHz, config);
  REQUIRE(result.dwells.size() == 1);
  CHECK(result.dwells[0].size() == run.samples.size());
  CHECK(result.detection.gyro_threshold == 0.1 * kDeg);
}
