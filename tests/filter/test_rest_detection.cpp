// Rest detection against the exact dwell boundaries of simulated sequences, with the thresholds
// from the data (no tuning): PSINS's 19-position demo (smoothed turns), the compact 19-position
// sequence (turns that start instantly), navigation and tactical grade, with and without noise.
#include <catch2/catch.hpp>

#include "calibration_scenario.hpp"
#include "hand_session_scenario.hpp"
#include "psins19_scenario.hpp"
#include "sinscal/filter/no_reference.hpp"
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

/// The error terms of PSINS's demo plus navigation-grade noise (ARW 0.001 deg/sqrt(h), VRW 5 ug/sqrt(Hz)).
ImuSpec psins_demo_with_noise() {
  ImuSpec spec = psins_demo_spec();
  spec.gyro_noise.white_noise_density = 0.001 * kDeg / 60.0;
  spec.accelerometer_noise.white_noise_density = 5 * kMicroG;
  return spec;
}

// The part of a ramp below the noise-derived thresholds, added to the margin of two windows
// (rest_detection.hpp): a 20 deg/s^2 ramp's window mean exceeds the change threshold of a
// tactical-grade gyro (8 sqrt(2) 6.3e-5 rad/s over 0.21 s) 0.03 s into the ramp; an instant start
// at once. 0.05 s bounds both with room.
constexpr double kRampBelowThreshold = 0.05;  // [s]

struct Margins {
  double largest = 0.0;   // largest distance of a detected boundary from its dwell's boundary [s]
  double smallest = 1e9;  // smallest such distance at a boundary next to a turn [s]
};

// One detected interval per dwell, each inside its dwell (no turn sample in a rest interval) and
// short of the dwell's ends next to a turn by at most two windows plus kRampBelowThreshold; the
// ends of the data are not trimmed.
Margins check_against_dwells(const TurntableSequence& sequence, const ImuSpec& spec, std::uint64_t seed, bool noise,
                             const RestDetectionConfig& config = {}) {
  const TurntableTrajectory trajectory(sequence);
  const SimulatedRun run = simulate_run(sequence, spec, seed, noise);
  VectorImuSource imu(run.imu);
  const RestDetection detection = detect_rest(imu, trajectory.earth().g_n.norm(), config);
  const std::vector<RestInterval>& rest = detection.intervals;
  const double dt = trajectory.sample_interval();
  const double max_margin = 2.0 * detection.trim + kRampBelowThreshold;
  std::vector<const TurntableSegment*> dwells;
  for (const TurntableSegment& s : trajectory.segments()) {
    if (!s.rotating) dwells.push_back(&s);
  }
  REQUIRE(rest.size() == dwells.size());
  Margins margins;
  for (std::size_t k = 0; k < rest.size(); ++k) {
    const double begin = std::max(dwells[k]->t_start, dt);  // the data start at t = dt
    const double end = dwells[k]->t_end;
    INFO("dwell " << k << " [" << begin << ", " << end << "] detected [" << rest[k].t_begin << ", " << rest[k].t_end
                  << "], thresholds L " << detection.gyro_level_threshold << " G " << detection.gyro_change_threshold
                  << " A " << detection.accel_change_threshold);
    CHECK(rest[k].t_begin >= begin - 1e-9);
    CHECK(rest[k].t_end <= end + 1e-9);
    if (k == 0) {
      CHECK(rest[k].t_begin == Approx(begin));
    } else {
      CHECK(rest[k].t_begin - begin <= max_margin);
      margins.smallest = std::min(margins.smallest, rest[k].t_begin - begin);
    }
    if (k + 1 == rest.size()) {
      CHECK(rest[k].t_end == Approx(end));
    } else {
      CHECK(end - rest[k].t_end <= max_margin);
      margins.smallest = std::min(margins.smallest, end - rest[k].t_end);
    }
    margins.largest = std::max({margins.largest, rest[k].t_begin - begin, end - rest[k].t_end});
  }
  // Every end next to a turn lost at least the trim window.
  CHECK(margins.smallest >= detection.trim - 1e-9);
  // A new pass may ask from the start again.
  std::size_t hint = 0;
  CHECK(inside_rest(rest, rest[1].t_begin, hint));
  CHECK_FALSE(inside_rest(rest, rest[1].t_end + 0.5 * (rest[2].t_begin - rest[1].t_end), hint));
  CHECK(inside_rest(rest, rest[0].t_end, hint));
  return margins;
}

}  // namespace

TEST_CASE("rest detection: PSINS's 19-position demo, every dwell found inside and covered up to the trim",
          "[rest_detection]") {
  const ImuSpec error_free;
  const Margins exact = check_against_dwells(psins19_sequence(), error_free, 1, false);
  const Margins with_terms = check_against_dwells(psins19_sequence(), psins_demo_spec(), 1, false);
  const Margins with_noise = check_against_dwells(psins19_sequence(), psins_demo_with_noise(), 3, true);
  const Margins tactical = check_against_dwells(psins19_sequence(), tactical_grade_spec(), 4, true);
  WARN("PSINS 19-position: margins at the turns " << exact.smallest << " to " << exact.largest << " s (error-free), "
       << with_terms.smallest << " to " << with_terms.largest << " s (PSINS terms), " << with_noise.smallest << " to "
       << with_noise.largest << " s (navigation-grade noise), " << tactical.smallest << " to " << tactical.largest
       << " s (tactical grade)");
}

TEST_CASE("rest detection: turns that start instantly, navigation and tactical grade", "[rest_detection]") {
  (void)check_against_dwells(multi_position_sequence(10.0), navigation_grade_spec(), 5, true);
  (void)check_against_dwells(multi_position_sequence(10.0), tactical_grade_spec(), 6, true);
}

TEST_CASE("rest detection: given thresholds replace the data's", "[rest_detection]") {
  RestDetectionConfig config;
  config.gyro_threshold = 0.1 * kDeg;  // 0.1 deg/s
  config.accel_threshold = 0.01 * 9.80665;
  const TurntableSequence sequence = multi_position_sequence(10.0);
  const SimulatedRun run = simulate_run(sequence, navigation_grade_spec(), 5);
  VectorImuSource imu(run.imu);
  const RestDetection detection = detect_rest(imu, TurntableTrajectory(sequence).earth().g_n.norm(), config);
  CHECK_FALSE(detection.thresholds_from_data);
  CHECK(detection.gyro_level_threshold == config.gyro_threshold);
  CHECK(detection.accel_change_threshold == config.accel_threshold);
  CHECK(detection.intervals.size() == 19);
}

TEST_CASE("rest detection: trapezoidal turns about the vertical, short dwells dropped", "[rest_detection]") {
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
  const RestDetection detection = detect_rest(imu, trajectory.earth().g_n.norm(), RestDetectionConfig{});
  const std::vector<RestInterval>& rest = detection.intervals;
  REQUIRE(rest.size() == 2);
  const double max_margin = 2.0 * detection.trim + kRampBelowThreshold;
  CHECK(trajectory.segments()[0].t_end - rest[0].t_end <= max_margin);
  CHECK(rest[0].t_end <= trajectory.segments()[0].t_end - detection.trim);
  CHECK(rest[1].t_begin - trajectory.segments()[4].t_start <= max_margin);
  CHECK(rest[1].t_begin >= trajectory.segments()[4].t_start + detection.trim);
  CHECK(rest[1].t_end == Approx(trajectory.duration()));
}

TEST_CASE("rest detection: the coarse alignment over PSINS's first dwell is as good as error-free data allow",
          "[rest_detection]") {
  // PSINS's ramps (20 deg/s^2) and slow ones (2 deg/s^2, 5 s to full rate): a fixed 0.1 deg/s rate
  // threshold took the slow ramp's first 0.04 s into the first interval, and the alignment over it
  // was 1365 arcsec off in heading on error-free data.
  for (const double ramp : {kPsinsRampAccel, 2.0 * kDeg}) {
    const TurntableSequence sequence = psins19_sequence(ramp);
    const TurntableTrajectory trajectory(sequence);
    CalibrationConfig config;
    config.site = sequence.site;
    config.gravity = sequence.gravity;
    const ImuSpec error_free;
    const SimulatedRun run = simulate_run(sequence, error_free, 1, false);
    VectorImuSource imu(run.imu);
    const NoReferenceAlignment alignment = align_without_reference(config, imu);
    // The attitude error of the coarse alignment, per n axis: C_est = (I - [phi x]) C_true.
    const Matrix3 C_true = sequence.q_n_b0.toRotationMatrix();
    const Vector3 phi = -log_so3(alignment.q_n_b0.toRotationMatrix() * C_true.transpose());
    // Error-free increments of a still IMU: the TRIAD of f and omega is exact up to the
    // simulator's integration and the round-off of the sums of 6934 increments (measured 2e-10
    // arcsec). 1e-6 arcsec (5e-12 rad) bounds that.
    constexpr double kErrorFreeAlignment = 1e-6 * kArcsec;
    WARN("ramps of " << ramp / kDeg << " deg/s^2: coarse alignment over [" << alignment.alignment_interval.t_begin
         << ", " << alignment.alignment_interval.t_end << "] s on error-free PSINS data: attitude error E/N/U "
         << phi.x() / kArcsec << " / " << phi.y() / kArcsec << " / " << phi.z() / kArcsec << " arcsec");
    CHECK(std::abs(phi.z()) <= kErrorFreeAlignment);
    CHECK(std::abs(phi.x()) <= kErrorFreeAlignment);
    CHECK(std::abs(phi.y()) <= kErrorFreeAlignment);
    CHECK(alignment.alignment_interval.t_end <= trajectory.segments()[0].t_end - alignment.detection.trim);
  }
}

TEST_CASE("rest detection: a MEMS gyro's bias hides Earth rate, the level from the still data finds every rest",
          "[rest_detection]") {
  // hand_session_scenario.hpp: 24 rests of 3 s, biases of 3 deg/s; MEMS noise (ARW 0.5 deg/sqrt(h),
  // VRW 200 ug/sqrt(Hz))
  HandSessionOptions options;
  options.seed = 5;
  options.gyro_arw = 0.5 * kDeg / 60.0;
  options.accel_vrw = 200.0 * kMicroG;
  const HandSession session = simulate_hand_session(mems_gyro_truth(), mems_accel_truth(), options);
  VectorImuSource imu(session.samples);
  RestDetectionConfig config;
  const RestDetection earth_level = detect_rest(imu, kHandGravity, config);
  // | |omega| - Omega_ie | is the bias at every rest: against Earth rate nothing is at rest
  CHECK(earth_level.intervals.empty());
  config.level_from_still_data = true;
  const RestDetection still = detect_rest(imu, kHandGravity, config);
  REQUIRE(still.intervals.size() == session.rests.size());
  // The turns start at once: a boundary next to a turn is trimmed by at least one window W and at
  // most two (rest_detection.hpp), plus one sample of the turn's window edge.
  const double max_margin = 2.0 * still.trim + 2.0 * kHandDt;
  for (std::size_t k = 0; k < still.intervals.size(); ++k) {
    const RestInterval& found = still.intervals[k];
    const RestInterval& truth = session.rests[k];
    INFO("rest " << k << " [" << truth.t_begin << ", " << truth.t_end << "] found [" << found.t_begin << ", "
                 << found.t_end << "]");
    CHECK(found.t_begin >= truth.t_begin - 1e-9);
    CHECK(found.t_end <= truth.t_end + 1e-9);
    if (k > 0) CHECK(found.t_begin - truth.t_begin <= max_margin);
    if (k + 1 < still.intervals.size()) CHECK(truth.t_end - found.t_end <= max_margin);
  }
  // the still rate is the bias (plus Earth rate in b, scaled): within a few Omega_ie of it
  CHECK((still.still_rate - mems_gyro_truth().bias).norm() < 5.0 * wgs84::kEarthRate);
}
