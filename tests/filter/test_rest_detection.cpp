// Static detection against the exact dwell boundaries of a simulated sequence.
#include <catch2/catch.hpp>

#include "calibration_scenario.hpp"
#include "sinscal/filter/rest_detection.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {

ImuSpec tactical_grade_spec() {
  ImuSpec spec;
  const auto triad = [](double bias, double scale, double installation) {
    TriadErrorSpec t;
    t.sigma.bias = Vector3::Constant(bias);
    t.sigma.scale_factor_error = Vector3::Constant(scale);
    for (const auto& [i, j] : kInstallationEntries) t.sigma.installation(i, j) = installation;
    return t;
  };
  // data/imus/tactical_grade.json
  spec.gyro = triad(1.0 * kDegPerHour, 300 * kPpm, 1e-2);
  spec.accelerometer = triad(1000 * kMicroG, 500 * kPpm, 1e-2);
  spec.gyro_noise.white_noise_density = 0.1 * kDeg / 60.0;     // 0.1 deg/sqrt(h)
  spec.accelerometer_noise.white_noise_density = 50 * kMicroG; // 50 ug/sqrt(Hz)
  return spec;
}

// Checks the detected intervals against the dwell segments of the sequence: one interval per
// dwell, each inside its dwell and short of its ends by at most the stated tolerance.
void check_against_dwells(const TurntableSequence& sequence, const ImuSpec& spec, std::uint64_t seed,
                          const RestDetectionConfig& config) {
  const TurntableTrajectory trajectory(sequence);
  const SimulatedRun run = simulate_run(sequence, spec, seed);
  VectorImuSource imu(run.imu);
  const double g = trajectory.earth().g_n.norm();
  const std::vector<RestInterval> rest = detect_rest_intervals(imu, g, config);
  const double dt = trajectory.sample_interval();
  // rest_detection.hpp: boundaries within window/2 + 1 sample of the dwell's, on the inside; the
  // first sample t = dt (the data start at t = dt) and the last sample end the outer dwells.
  const double tolerance = 0.5 * config.window + 1.5 * dt;
  std::vector<const TurntableSegment*> dwells;
  for (const TurntableSegment& s : trajectory.segments()) {
    if (!s.rotating) dwells.push_back(&s);
  }
  REQUIRE(rest.size() == dwells.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < rest.size(); ++k) {
    const double begin = std::max(dwells[k]->t_start, dt);  // first sample of the data
    const double end = dwells[k]->t_end;
    INFO("dwell " << k << " [" << begin << ", " << end << "] detected [" << rest[k].t_begin << ", " << rest[k].t_end << "]");
    CHECK(rest[k].t_begin >= begin - 1e-9);
    CHECK(rest[k].t_end <= end + 1e-9);
    CHECK(rest[k].t_begin - begin <= tolerance);
    CHECK(end - rest[k].t_end <= tolerance);
    worst = std::max({worst, rest[k].t_begin - begin, end - rest[k].t_end});
  }
  WARN("largest distance of a detected boundary from the dwell's: " << worst << " s (tolerance " << tolerance << " s)");
  // A new pass may ask from the start again.
  std::size_t hint = 0;
  CHECK(inside_rest(rest, rest[1].t_begin, hint));
  CHECK_FALSE(inside_rest(rest, rest[1].t_end + 0.5 * (rest[2].t_begin - rest[1].t_end), hint));
  CHECK(inside_rest(rest, rest[0].t_end, hint));
}

}  // namespace

TEST_CASE("static detection finds the 19 dwells of the multi-position sequence: navigation grade", "[rest_detection]") {
  check_against_dwells(multi_position_sequence(10.0), navigation_grade_spec(), 5, RestDetectionConfig{});
}

TEST_CASE("static detection finds the 19 dwells of the multi-position sequence: tactical grade", "[rest_detection]") {
  check_against_dwells(multi_position_sequence(10.0), tactical_grade_spec(), 6, RestDetectionConfig{});
}

TEST_CASE("static detection: trapezoidal turns about the vertical, short dwells dropped", "[rest_detection]") {
  TurntableSequence seq;
  seq.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  seq.rate_hz = 100.0;
  seq.steps = {TurntableStep::dwell(5.0),
               TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, 90 * kDeg, 20 * kDeg, 40 * kDeg),
               TurntableStep::dwell(1.0),  // shorter than min_rest_duration (2 s): not an interval
               TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, -90 * kDeg, 20 * kDeg, 40 * kDeg),
               TurntableStep::dwell(5.0)};
  const TurntableTrajectory trajectory(seq);
  const SimulatedRun run = simulate_run(seq, tactical_grade_spec(), 8);
  VectorImuSource imu(run.imu);
  const std::vector<RestInterval> rest = detect_rest_intervals(imu, trajectory.earth().g_n.norm(), RestDetectionConfig{});
  REQUIRE(rest.size() == 2);
  // A ramp at 40 deg/s^2 reaches the 0.1 deg/s threshold after 2.5 ms: the window dominates.
  const double tolerance = 0.5 * RestDetectionConfig{}.window + 1.5 / seq.rate_hz;
  CHECK(trajectory.segments()[0].t_end - rest[0].t_end <= tolerance);
  CHECK(rest[0].t_end <= trajectory.segments()[0].t_end);
  CHECK(rest[1].t_begin - trajectory.segments()[4].t_start <= tolerance);
  CHECK(rest[1].t_begin >= trajectory.segments()[4].t_start);
  CHECK(rest[1].t_end == Approx(trajectory.duration()));
}
