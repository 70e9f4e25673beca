// The calibrator with the real-data terms: each term simulated with a known value
// is recovered within 3 sigma with every other parameter; left out of the filter it visibly
// biases the other estimates.
#include <catch2/catch.hpp>

#include "calibration_scenario.hpp"
#include "sinscal/io/term_names.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
// The acceptance criterion for a consistent filter.
constexpr double kThreeSigma = 3.0;
// "Visibly biased": some other parameter more than 5 sigma off when the term is left out.
constexpr double kVisibleBias = 5.0;

/// The 19 positions of multi_position_sequence with trapezoidal rotations (20 deg/s^2 ramps): the
/// size effect needs angular accelerations, and a rate jump of an instant rotation is an impulse
/// the zero-phase difference spreads over two samples.
TurntableSequence ramp_sequence(double dwell_s) {
  TurntableSequence seq = multi_position_sequence(dwell_s);
  for (TurntableStep& step : seq.steps) {
    if (step.kind == TurntableStep::Kind::rotate) step.accel = 20.0 * kDeg;
  }
  return seq;
}

ImuExtraErrors extra_truth() {
  ImuExtraErrors e;
  e.accel_lever_arm.col(1) = Vector3(0.012, -0.008, 0.01);   // [m]
  e.accel_lever_arm.col(2) = Vector3(-0.009, 0.011, 0.007);
  e.accel_quadratic_scale_factor = Vector3(30e-6, -20e-6, 25e-6) / 9.80665;  // 30 ug/g^2 ...
  e.gyro_g_sensitivity << 0.08, -0.06, 0.04, 0.05, 0.1, -0.04, -0.03, 0.06, 0.08;
  e.gyro_g_sensitivity *= kDegPerHour / 9.80665;            // 0.03 .. 0.1 deg/h/g
  e.time_offset = 0.5e-3;                                   // [s]
  return e;
}

struct Outcome {
  double worst_error_sigma = 0.0;   // largest |error| / sigma over every estimated parameter
  std::string worst_name;
};

Outcome check(const CalibrationResult& result, const SimulatedRun& run, const ImuExtraErrors& truth) {
  const Eigen::VectorXd err = parameter_error(result, run.truth, truth);
  const Eigen::VectorXd sigma = result.covariance.diagonal().tail(result.layout.parameter_size()).cwiseSqrt();
  Outcome o;
  for (int i = 0; i < err.size(); ++i) {
    const double z = std::abs(err(i)) / sigma(i);
    if (z > o.worst_error_sigma) {
      o.worst_error_sigma = z;
      o.worst_name = result.layout.names()[static_cast<std::size_t>(i + NavIdx::size)];
    }
  }
  return o;
}

ImuExtraErrors only(const ImuExtraErrors& all, const ImuExtraTerms& terms) {
  ImuExtraErrors e;
  if (terms.size_effect) e.accel_lever_arm = all.accel_lever_arm;
  if (terms.quadratic_scale_factor) e.accel_quadratic_scale_factor = all.accel_quadratic_scale_factor;
  if (terms.g_sensitivity) e.gyro_g_sensitivity = all.gyro_g_sensitivity;
  if (terms.time_offset) e.time_offset = all.time_offset;
  return e;
}

void recovered_and_needed(const std::string& term_list) {
  const ImuExtraTerms terms = io::parse_imu_extra_terms(term_list);
  const TurntableSequence seq = ramp_sequence(20.0);
  ImuSpec spec = navigation_grade_spec();
  spec.extra = only(extra_truth(), terms);
  const SimulatedRun run = simulate_run(seq, spec, 21);
  CalibrationConfig config;
  config.site = seq.site;
  config.extra_terms = terms;
  const CalibrationResult with = calibrate_run(run, config);
  const Outcome on = check(with, run, spec.extra);
  INFO(term_list << " on: worst " << on.worst_name << " at " << on.worst_error_sigma << " sigma");
  CHECK(on.worst_error_sigma < kThreeSigma);
  // The term is estimated, not left at its prior: its sigma is well below the prior.
  for (const StateGroup& g : with.layout.groups()) {
    const Eigen::VectorXd s = group_sigma(with, g.name);
    INFO(g.name << " sigma / prior " << (s.cwiseQuotient(g.prior_sigma)).maxCoeff());
    CHECK((s.cwiseQuotient(g.prior_sigma)).maxCoeff() < 0.5);
  }

  config.extra_terms = ImuExtraTerms{};
  Outcome off;
  try {
    const CalibrationResult without = calibrate_run(run, config);
    off = check(without, run, ImuExtraErrors{});
  } catch (const FilterDivergence&) {
    off.worst_error_sigma = std::numeric_limits<double>::infinity();  // refused: also visible
    off.worst_name = "(the filter refused the result)";
  }
  INFO(term_list << " off: worst " << off.worst_name << " at " << off.worst_error_sigma << " sigma");
  CHECK(off.worst_error_sigma > kVisibleBias);
}
}  // namespace

TEST_CASE("calibrator: size effect recovered within 3 sigma and needed", "[calibrator][imu_extra][slow]") {
  recovered_and_needed("size-effect");
}

TEST_CASE("calibrator: quadratic scale factor recovered within 3 sigma and needed", "[calibrator][imu_extra][slow]") {
  recovered_and_needed("quadratic-scale-factor");
}

TEST_CASE("calibrator: gyro g-sensitivity recovered within 3 sigma and needed", "[calibrator][imu_extra][slow]") {
  recovered_and_needed("g-sensitivity");
}

TEST_CASE("calibrator: time offset recovered within 3 sigma and needed", "[calibrator][imu_extra][slow]") {
  recovered_and_needed("time-offset");
}

TEST_CASE("calibrator: every real-data term at once", "[calibrator][imu_extra][slow]") {
  const TurntableSequence seq = ramp_sequence(20.0);
  ImuSpec spec = navigation_grade_spec();
  spec.extra = extra_truth();
  const SimulatedRun run = simulate_run(seq, spec, 22);
  CalibrationConfig config;
  config.site = seq.site;
  config.extra_terms = io::parse_imu_extra_terms("all");
  const CalibrationResult result = calibrate_run(run, config);
  const Outcome o = check(result, run, spec.extra);
  INFO("worst " << o.worst_name << " at " << o.worst_error_sigma << " sigma");
  CHECK(o.worst_error_sigma < kThreeSigma);
  CHECK(result.converged);
}
