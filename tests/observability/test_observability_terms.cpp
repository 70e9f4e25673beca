// The observability analysis with the real-data terms (calibration_layout with
// config.extra_terms, their F_np columns from add_imu_extra_columns): which terms a sequence makes
// observable, and the predicted sigma of the terms against calibrate's.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/vector_sources.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/term_names.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/observability/observability.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kPi;
using sinscal::units::kDeg;
using sinscal::units::kDegPerHour;
using sinscal::units::kStandardGravity;
// The rank decision must be clear-cut (as test_observability.cpp): smallest kept singular value at
// least 100 times the largest dropped one.
constexpr double kMinimumGap = 1e2;
// The agreement of predicted and calibrate sigma (test_observability.cpp) for every state.
constexpr double kSigmaAgreement = 0.01;
// The terms, tighter: with attitude observations both are linearised within the sensor errors of
// the truth (nominal zero vs calibrate's estimates), a relative change of the columns of ~1e-3;
// measured 0.7 % (seed 11).
constexpr double kTermSigmaAgreement = 0.03;
// Participation (share of a state's normalised prior in the unobservable subspace) from which the
// CLI reports a state "unobservable" (cmd_observability.cpp kUnobservableParticipation).
constexpr double kUnobservableParticipation = 0.99;

std::string sequence_path(const std::string& name) {
  return std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/" + name;
}

CalibrationConfig config_for(const TurntableSequence& sequence, Observation observe, const std::string& terms) {
  CalibrationConfig config;
  config.site = sequence.site;
  config.gravity = sequence.gravity;
  config.observe = observe;
  config.extra_terms = io::parse_imu_extra_terms(terms);
  return config;
}

ObservabilityReport analyse(const TurntableTrajectory& trajectory, const CalibrationConfig& config,
                            bool covariance = false) {
  ObservabilityOptions options;
  options.pwcs = false;
  options.covariance_analysis = covariance;
  return analyse_observability(trajectory, config, options);
}

int index_of(const StateLayout& layout, const std::string& name) {
  const auto it = std::find(layout.names().begin(), layout.names().end(), name);
  REQUIRE(it != layout.names().end());
  return static_cast<int>(it - layout.names().begin());
}

// The terms' values of tests/filter/test_calibrator_extra.cpp (a few mm, tens of ug/g^2, 0.03-0.1
// deg/h/g, 0.5 ms).
ImuExtraErrors extra_truth() {
  ImuExtraErrors e;
  e.accel_lever_arm.col(1) = Vector3(0.012, -0.008, 0.01);  // [m]
  e.accel_lever_arm.col(2) = Vector3(-0.009, 0.011, 0.007);
  e.accel_quadratic_scale_factor = Vector3(30e-6, -20e-6, 25e-6) / kStandardGravity;
  e.gyro_g_sensitivity << 0.08, -0.06, 0.04, 0.05, 0.1, -0.04, -0.03, 0.06, 0.08;
  e.gyro_g_sensitivity *= kDegPerHour / kStandardGravity;
  e.time_offset = 0.5e-3;  // [s]
  return e;
}

}  // namespace

TEST_CASE("imupos19_ramped with every real-data term: full rank with attitude, velocity only exactly the common misalignment",
          "[observability][terms]") {
  const TurntableTrajectory trajectory = io::load_trajectory(sequence_path("imupos19_ramped.json"));
  const CalibrationConfig va = config_for(trajectory.sequence(), Observation::velocity_attitude, "all");
  const ObservabilityReport r = analyse(trajectory, va);
  REQUIRE(r.layout.size() == 30 + 19);
  CHECK(r.information.rank == r.layout.size());

  const CalibrationConfig v = config_for(trajectory.sequence(), Observation::velocity, "all");
  const ObservabilityReport rv = analyse(trajectory, v);
  CHECK(rv.information.rank == rv.layout.size() - 3);
  CHECK(rv.information.decision.gap > kMinimumGap);
  CHECK(rv.information.matches_coupling);
  // No term takes part in the null space.
  for (const StateGroup& group : rv.layout.groups()) {
    for (int k = 0; k < group.size; ++k) {
      INFO(group.names[static_cast<std::size_t>(k)]);
      CHECK(rv.information.participation(group.offset + k) < 1e-6);
    }
  }
}

TEST_CASE("a static dwell: the time offset and the lever arms are reported unobservable", "[observability][terms]") {
  TurntableSequence sequence = io::load_sequence(sequence_path("imupos19.json"));
  sequence.steps = {TurntableStep::dwell(600.0)};
  const TurntableTrajectory trajectory(sequence);
  // Attitude observed: without rotations the time offset (it multiplies the change of the specific
  // force in b) and the lever arms (omega x (omega x r) at the Earth rate: 3e-8 ug per mm) have no
  // signal at all.
  const CalibrationConfig config = config_for(sequence, Observation::velocity_attitude, "size-effect,time-offset");
  const ObservabilityReport r = analyse(trajectory, config);
  CHECK(r.information.rank < r.layout.size());
  for (const StateGroup& group : r.layout.groups()) {
    for (int k = 0; k < group.size; ++k) {
      INFO(group.names[static_cast<std::size_t>(k)] << " participation " << r.information.participation(group.offset + k));
      CHECK(r.information.participation(group.offset + k) >= kUnobservableParticipation);
    }
  }
  // The same terms on the ramped 19 positions are observable.
  const TurntableTrajectory ramped = io::load_trajectory(sequence_path("imupos19_ramped.json"));
  const ObservabilityReport rr =
      analyse(ramped, config_for(ramped.sequence(), Observation::velocity_attitude, "size-effect,time-offset"));
  CHECK(rr.information.rank == rr.layout.size());
}

TEST_CASE("predicted sigma of the real-data terms agree with calibrate's", "[observability][terms][calibrate]") {
  // short.json with 20 deg/s^2 ramps (the size effect needs angular acceleration), every term in
  // the data and in the filter, velocity + attitude, noise as the default config assumes.
  TurntableSequence sequence = io::load_sequence(sequence_path("short.json"));
  for (TurntableStep& step : sequence.steps) {
    if (step.kind == TurntableStep::Kind::rotate) step.accel = 20.0 * kDeg;
  }
  const TurntableTrajectory trajectory(sequence);
  const CalibrationConfig config = config_for(sequence, Observation::velocity_attitude, "all");
  ImuSpec spec;
  spec.gyro.sigma.bias = Vector3::Constant(0.01 * kDegPerHour);
  spec.accelerometer.sigma.bias = Vector3::Constant(50e-6 * kStandardGravity);
  spec.gyro_noise.white_noise_density = config.noise.gyro_arw(0);
  spec.accelerometer_noise.white_noise_density = config.noise.accel_vrw(0);
  spec.reference_attitude_noise = config.noise.attitude_observation;
  spec.extra = extra_truth();
  SimulationOptions options;
  options.seed = 11;
  const TurntableSimulator simulator(trajectory, draw_parameters(spec, options.seed), spec, options);
  std::vector<ImuSample> imu;
  std::vector<ReferenceSample> reference;
  simulator.run([&](const ImuSample& s) { imu.push_back(s); }, [&](const ReferenceSample& s) { reference.push_back(s); });
  VectorImuSource imu_source(imu);
  VectorReferenceSource reference_source(reference);
  const CalibrationResult result = calibrate(config, imu_source, reference_source);

  const ObservabilityReport report = analyse(trajectory, config, true);
  REQUIRE(report.layout.names() == result.layout.names());
  const Eigen::VectorXd actual = result.covariance.diagonal().cwiseSqrt();
  const Eigen::VectorXd& predicted = report.covariance.predicted_sigma;
  double worst_term = 0.0;
  for (Eigen::Index i = 0; i < actual.size(); ++i) {
    const double ratio = predicted(i) / actual(i);
    INFO(report.layout.names()[static_cast<std::size_t>(i)] << ": predicted " << predicted(i) << ", calibrate "
                                                           << actual(i) << ", ratio " << ratio);
    CHECK(std::abs(ratio - 1.0) < kSigmaAgreement);
    if (i >= report.layout.groups_offset()) worst_term = std::max(worst_term, std::abs(ratio - 1.0));
  }
  // The terms' SI sigma as the report gives them.
  CHECK(report.covariance.extra_sigma.time_offset == Approx(predicted(index_of(report.layout, "time_offset"))));
  INFO("worst |predicted / calibrate - 1| over the terms: " << worst_term);
  CHECK(worst_term < kTermSigmaAgreement);
}
