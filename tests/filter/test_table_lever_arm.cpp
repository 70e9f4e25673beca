// The table lever arm: the zero-velocity observation of an IMU off the table's rotation
// centre, v_n = C_n_b (omega_nb_b x r). Its H columns against central differences of the
// nonlinear observation; simulated with a known r, the calibrator with r known recovers every
// parameter within 3 sigma, with r estimated recovers r within 3 sigma; left out, a large r stops
// the run with a message that names the table lever arm and a small r visibly biases the others.
#include <catch2/catch.hpp>

#include <string>

#include "calibration_scenario.hpp"
#include "sinscal/io/misfit_text.hpp"
#include "sinscal/io/term_names.hpp"
#include "sinscal/filter/table_lever_arm.hpp"
#include "sinscal/mechanization/so3.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
// The acceptance criterion for a consistent filter.
constexpr double kThreeSigma = 3.0;
// "Visibly biased": some other parameter more than 5 sigma off when the lever arm is left out.
constexpr double kVisibleBias = 5.0;
// The observation is linear in r: central differences are exact up to rounding of |v| ~ 0.02 m/s.
constexpr double kJacobianTolerance = 1e-12;  // [m/s per m]
// Step of the central differences [m].
constexpr double kStep = 1e-3;

// The example lever arm of docs/calibration.md [m].
const Vector3 kLeverArm(0.05, -0.08, 0.12);

/// The 19 positions of multi_position_sequence, 10 s dwells, 30 deg/s rotations with 60 deg/s^2
/// ramps (the short ramped run of the CLI tests): 0.2-0.5 rad/s move the IMU point at 17-80 mm/s.
TurntableSequence ramped_sequence() {
  TurntableSequence seq = multi_position_sequence(10.0);
  for (TurntableStep& step : seq.steps) {
    if (step.kind == TurntableStep::Kind::rotate) {
      step.rate = 30.0 * kDeg;
      step.accel = 60.0 * kDeg;
    }
  }
  return seq;
}

struct Worst {
  double error_sigma = 0.0;  // largest |estimate - truth| / sigma of the triad parameters
  std::string name;
};

Worst worst_triad_error(const CalibrationResult& result, const SimulatedRun& run) {
  const Eigen::VectorXd err = parameter_error(result, run.truth);
  const Eigen::VectorXd sigma = result.covariance.diagonal().tail(result.layout.parameter_size()).cwiseSqrt();
  Worst w;
  const int triads = result.layout.groups_offset() - NavIdx::size;  // the triads' states only
  for (int i = 0; i < triads; ++i) {
    const double z = std::abs(err(i)) / sigma(i);
    if (z > w.error_sigma) {
      w.error_sigma = z;
      w.name = result.layout.names()[static_cast<std::size_t>(i + NavIdx::size)];
    }
  }
  return w;
}

SimulatedRun simulate_with_lever_arm(const Vector3& r, std::uint64_t seed) {
  ImuSpec spec = navigation_grade_spec();
  spec.table_lever_arm = r;
  return simulate_run(ramped_sequence(), spec, seed);
}

CalibrationConfig base_config() {
  CalibrationConfig config;
  config.site = ramped_sequence().site;
  return config;
}
}  // namespace

TEST_CASE("table lever arm: H columns match central differences of the observation", "[filter][table_lever_arm]") {
  const Matrix3 C_n_b = exp_so3(Vector3(0.3, -1.1, 2.0));
  const Vector3 omega_nb_b(0.2, -0.45, 0.31);  // [rad/s]
  const Vector3 r_true(0.04, -0.07, 0.11);
  // Numerical Jacobian of v_n(r).
  Matrix3 J_fd;
  for (int j = 0; j < 3; ++j) {
    const Vector3 e = Vector3::Unit(j) * kStep;
    J_fd.col(j) = (table_lever_arm_velocity(C_n_b, omega_nb_b, r_true + e) -
                   table_lever_arm_velocity(C_n_b, omega_nb_b, r_true - e)) / (2.0 * kStep);
  }
  const Matrix3 J = table_lever_arm_jacobian(C_n_b, omega_nb_b);
  CHECK((J - J_fd).cwiseAbs().maxCoeff() < kJacobianTolerance);
  // Sign with the error convention (estimate minus truth): the measured error of a still
  // navigation solution (dv = 0) at the true velocity, z = v_true - v(r_est), is H_r (r_est - r_true)
  // with H_r = -J.
  const Vector3 dr(1e-3, -2e-3, 1.5e-3);
  const Vector3 z = table_lever_arm_velocity(C_n_b, omega_nb_b, r_true) -
                    table_lever_arm_velocity(C_n_b, omega_nb_b, r_true + dr);
  CHECK((z - (-J * dr)).cwiseAbs().maxCoeff() < kJacobianTolerance);
  // Closed form: omega x r.
  CHECK((table_lever_arm_velocity(Matrix3::Identity(), Vector3(0, 0, 0.5), Vector3(0.1, 0, 0)) - Vector3(0, 0.05, 0))
            .cwiseAbs()
            .maxCoeff() < kJacobianTolerance);
}

TEST_CASE("table lever arm: the term's group and its names", "[filter][table_lever_arm]") {
  CalibrationConfig config;
  config.extra_terms = io::parse_imu_extra_terms("table-lever-arm");
  CHECK(io::to_string(config.extra_terms) == "table-lever-arm");
  CHECK_FALSE(io::parse_imu_extra_terms("all").table_lever_arm);  // "all": the IMU's terms only
  config.table_lever_arm = kLeverArm;
  const StateLayout layout = calibration_layout(config);
  const StateGroup* g = layout.find_group(kTableLeverArmGroup);
  REQUIRE(g != nullptr);
  CHECK(g->size == 3);
  CHECK(g->names[2] == "table_lever_arm[2]");
  CHECK(g->prior_sigma(0) == config.prior.extra.table_lever_arm);
  CHECK(g->initial.isApprox(kLeverArm));
}

TEST_CASE("calibrator: table lever arm known, estimated and left out", "[calibrator][table_lever_arm]") {
  const SimulatedRun run = simulate_with_lever_arm(kLeverArm, 6);

  SECTION("known: every parameter within 3 sigma") {
    CalibrationConfig config = base_config();
    config.table_lever_arm = kLeverArm;
    const CalibrationResult result = calibrate_run(run, config);
    const Worst w = worst_triad_error(result, run);
    INFO("worst " << w.name << " at " << w.error_sigma << " sigma");
    CHECK(w.error_sigma < kThreeSigma);
    CHECK(result.table_lever_arm == kLeverArm);
    CHECK(result.table_lever_arm_sigma.isZero(0.0));
  }
  SECTION("estimated: r and every parameter within 3 sigma") {
    CalibrationConfig config = base_config();
    config.extra_terms.table_lever_arm = true;
    const CalibrationResult result = calibrate_run(run, config);
    const Worst w = worst_triad_error(result, run);
    INFO("worst " << w.name << " at " << w.error_sigma << " sigma");
    CHECK(w.error_sigma < kThreeSigma);
    const Vector3 error = result.table_lever_arm - kLeverArm;
    const Vector3 sigma = result.table_lever_arm_sigma;
    INFO("r error [mm] " << error.transpose() * 1e3 << ", sigma [mm] " << sigma.transpose() * 1e3);
    CHECK((error.cwiseAbs().array() < kThreeSigma * sigma.array()).all());
    // Estimated, not left at the prior (0.1 m): sigma well below 1 mm.
    CHECK(sigma.maxCoeff() < 1e-3);
    CHECK(group_sigma(result, kTableLeverArmGroup).isApprox(sigma));
  }
  SECTION("left out: the run stops with a message naming the table lever arm") {
    std::string message;
    try {
      (void)calibrate_run(run, base_config());
    } catch (const CalibrationMisfit& e) {
      message = io::misfit_message(e.diagnosis());  // the sentence the command line prints
    } catch (const FilterDivergence& e) {
      message = e.what();
    }
    INFO(message);
    CHECK_THAT(message, Catch::Contains("largest while the table turns"));
    CHECK_THAT(message, Catch::Contains("table_lever_arm"));
    CHECK_THAT(message, Catch::Contains("table-lever-arm"));
  }
}

TEST_CASE("calibrator: a small table lever arm left out biases the accelerometer", "[calibrator][table_lever_arm]") {
  // r / 20 (7.6 mm): the run completes, the zero velocity rejects the turning epochs' innovations
  // and the accelerometer biases and scale factors absorb the rest.
  const Vector3 r = kLeverArm / 20.0;
  const SimulatedRun run = simulate_with_lever_arm(r, 6);
  const CalibrationResult without = calibrate_run(run, base_config());
  const Worst off = worst_triad_error(without, run);
  INFO("left out: worst " << off.name << " at " << off.error_sigma << " sigma");
  CHECK(off.error_sigma > kVisibleBias);
  // The gate rejects the turning epochs' innovations (far more than 1 - gate_probability of them):
  // the biased result is returned as not converged, naming the table lever arm.
  INFO((without.misfit ? io::not_converged_explanation(*without.misfit) : std::string()));
  CHECK_FALSE(without.converged);
  REQUIRE(without.misfit);
  CHECK(without.misfit->cause == MisfitCause::table_lever_arm);
  CalibrationConfig known = base_config();
  known.table_lever_arm = r;
  const Worst on = worst_triad_error(calibrate_run(run, known), run);
  INFO("known: worst " << on.name << " at " << on.error_sigma << " sigma");
  CHECK(on.error_sigma < kThreeSigma);
}
