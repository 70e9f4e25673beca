// The program reference (commanded_program.hpp, commanded_transition.hpp): the observation model of
// a commanded motion against central differences, the matching of a program to the rests of the
// data, and a calibration from the program alone.
#include <catch2/catch.hpp>

#include "calibration_scenario.hpp"
#include "sinscal/filter/commanded_program.hpp"
#include "sinscal/filter/replay.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
// Central differences of a smooth residual: the O(h^2) truncation at h = 1e-6 rad is ~1e-12, the
// round-off of log/exp ~1e-16 / h = 1e-10; the linearisation error at phi = 0 is zero.
constexpr double kJacobianTolerance = 1e-7;
constexpr double kStep = 1e-6;  // [rad]
constexpr double kThreeSigma = 3.0;
// io::kWeakRatio: a direction whose posterior over prior sigma is below it is observable.
constexpr double kObservableRatio = 0.1;

CommandedStep dwell(std::optional<double> duration) {
  CommandedStep s;
  s.duration = duration;
  return s;
}

CommandedStep rotation(RotationAxis axis, RotationFrame frame, double angle_deg) {
  CommandedStep s;
  s.kind = CommandedStep::Kind::rotate;
  s.axis = axis;
  s.frame = frame;
  s.angle = angle_deg * kDeg;
  return s;
}

// The program of a simulated sequence, with what a user would write: durations, angles.
TableProgram program_of(const TurntableSequence& seq, double sigma) {
  TableProgram program;
  program.angle_sigma = sigma;
  for (const TurntableStep& step : seq.steps) {
    if (step.kind == TurntableStep::Kind::dwell) {
      program.steps.push_back(dwell(step.duration));
    } else {
      program.steps.push_back(rotation(step.axis, step.frame, step.angle / kDeg));
    }
  }
  return program;
}

// A motion of three rotations about axes of both frames, and its transition.
CommandedTransition mixed_transition() {
  TableProgram program;
  program.steps = {dwell(10.0), rotation(RotationAxis::x, RotationFrame::body, 90.0),
                   rotation(RotationAxis::z, RotationFrame::navigation, 90.0),
                   rotation(RotationAxis::y, RotationFrame::body, -90.0), dwell(10.0)};
  // No data: build the transition through the observation's definition, as match_program composes it.
  CommandedTransition t;
  t.R_b = exp_so3(90.0 * kDeg * Vector3::UnitX()) * exp_so3(-90.0 * kDeg * Vector3::UnitY());
  t.L_n = exp_so3(90.0 * kDeg * Vector3::UnitZ());
  t.angle_axes_b = {Vector3::UnitY(), exp_so3(-90.0 * kDeg * Vector3::UnitY()).transpose() * Vector3::UnitX()};
  t.angle_axes_n = {Vector3::UnitZ()};
  return t;
}

StateGroup clone_group() {
  StateGroup g;
  g.offset = kSpecFullModelStates;
  g.size = 3;
  return g;
}
}  // namespace

TEST_CASE("commanded rotation: r = phi1 - L_n phi0 against central differences", "[commanded_program]") {
  const CommandedTransition t = mixed_transition();
  const Matrix3 C_true0 = exp_so3(Vector3(0.3, -1.1, 2.0));
  const Matrix3 C_true1 = t.L_n * C_true0 * t.R_b;
  // C_est = exp(-[phi x]) C_true (the filter's convention, exact).
  const auto residual = [&](const Vector3& phi1, const Vector3& phi0) {
    return commanded_rotation_observation(t, exp_so3(-phi0) * C_true0, exp_so3(-phi1) * C_true1, clone_group(),
                                          1.0 * kArcsec, 1.0 * kArcsec)
        .residual;
  };
  CHECK(residual(Vector3::Zero(), Vector3::Zero()).norm() < 1e-12);
  const Observation3 o = commanded_rotation_observation(t, C_true0, C_true1, clone_group(), kArcsec, kArcsec);
  REQUIRE(o.offset == NavIdx::att);
  REQUIRE(o.block_offset == kSpecFullModelStates);
  Matrix3 J_r_phi1;
  Matrix3 J_r_phi0;
  for (int k = 0; k < 3; ++k) {
    const Vector3 h = kStep * Vector3::Unit(k);
    J_r_phi1.col(k) = (residual(h, Vector3::Zero()) - residual(-h, Vector3::Zero())) / (2.0 * kStep);
    J_r_phi0.col(k) = (residual(Vector3::Zero(), h) - residual(Vector3::Zero(), -h)) / (2.0 * kStep);
  }
  INFO("d r / d phi1\n" << J_r_phi1 << "\nd r / d phi0\n" << J_r_phi0 << "\nH_block\n" << o.H_block);
  CHECK((J_r_phi1 - Matrix3::Identity()).cwiseAbs().maxCoeff() < kJacobianTolerance);
  CHECK((J_r_phi0 - o.H_block).cwiseAbs().maxCoeff() < kJacobianTolerance);
}

TEST_CASE("commanded rotation: the noise of each commanded angle lies along its direction at the end",
          "[commanded_program]") {
  const CommandedTransition t = mixed_transition();
  const Matrix3 C_true0 = exp_so3(Vector3(-0.7, 0.4, 1.3));
  const double angle_sigma = 10.0 * kArcsec;
  const double axis_sigma = 1.0 * kArcsec;
  // The true motion with angle i off by delta: each rotation in turn, as the table would run it.
  const auto end_attitude = [&](int perturbed, double delta) {
    const Vector3 axes[3] = {Vector3::UnitX(), Vector3::UnitZ(), Vector3::UnitY()};
    const double angles[3] = {90.0 * kDeg, 90.0 * kDeg, -90.0 * kDeg};
    const bool body[3] = {true, false, true};
    Matrix3 C = C_true0;
    for (int i = 0; i < 3; ++i) {
      const Matrix3 rotation = exp_so3((angles[i] + (i == perturbed ? delta : 0.0)) * axes[i]);
      C = body[i] ? Matrix3(C * rotation) : Matrix3(rotation * C);
    }
    return C;
  };
  const Matrix3 C_true1 = end_attitude(-1, 0.0);
  REQUIRE((C_true1 - t.L_n * C_true0 * t.R_b).cwiseAbs().maxCoeff() < 1e-12);
  // The residual of an estimate at the truth when angle i was off: d_i delta (to first order).
  Matrix3 R_expected = Matrix3::Identity() * (axis_sigma * axis_sigma);
  for (int i = 0; i < 3; ++i) {
    const Vector3 d = (commanded_rotation_observation(t, C_true0, end_attitude(i, kStep), clone_group(), 0.0, 0.0).residual -
                       commanded_rotation_observation(t, C_true0, end_attitude(i, -kStep), clone_group(), 0.0, 0.0).residual) /
                      (2.0 * kStep);
    CHECK(std::abs(d.norm() - 1.0) < kJacobianTolerance);
    R_expected += angle_sigma * angle_sigma * d * d.transpose();
  }
  const Observation3 o = commanded_rotation_observation(t, C_true0, C_true1, clone_group(), angle_sigma, axis_sigma);
  REQUIRE(o.covariance);
  CHECK((*o.covariance - R_expected).cwiseAbs().maxCoeff() < kJacobianTolerance * angle_sigma * angle_sigma);
}

TEST_CASE("program reference: 19 positions from the program alone, every parameter within 3 sigma in the table frame",
          "[commanded_program][calibrator]") {
  const TurntableSequence seq = multi_position_sequence(30.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 7);
  CalibrationConfig config;
  config.site = seq.site;
  VectorImuSource imu(run.imu);
  NoReferenceAlignment alignment;
  std::vector<CommandedTransition> transitions;
  const CalibrationResult result =
      calibrate_with_program(config, imu, program_of(seq, 1.0 * kArcsec), &alignment, &transitions);
  CHECK(alignment.rest.size() == 19);
  CHECK(transitions.size() == 18);
  CHECK(result.converged);
  CHECK(result.layout.size() == kSpecFullModelStates);
  const Eigen::VectorXd err = parameter_error(result, run.truth);
  const Eigen::VectorXd sigma = result.covariance.diagonal().tail(result.layout.parameter_size()).cwiseSqrt();
  for (int i = 0; i < err.size(); ++i) {
    INFO(result.layout.names()[static_cast<std::size_t>(i + NavIdx::size)] << " error/sigma " << err(i) / sigma(i));
    CHECK(std::abs(err(i)) < kThreeSigma * sigma(i));
  }
  // The common misalignment, unobservable from the zero velocity alone, is observed.
  const Eigen::MatrixXd P0 = prior_covariance(result.layout, config);
  for (int k = 0; k < 3; ++k) {
    const Eigen::VectorXd c = misalignment_functional(result.layout, MisalignmentCombination::common, k);
    const double ratio = std::sqrt(c.dot(result.covariance * c) / c.dot(P0 * c));
    INFO("common misalignment " << k << ": posterior/prior sigma " << ratio);
    CHECK(ratio < kObservableRatio);
  }
  CHECK(result.passes.back().attitude.updates == 18);
}

TEST_CASE("program reference: a program that does not fit the data names the step and the time",
          "[commanded_program]") {
  const TurntableSequence seq = multi_position_sequence(30.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 3);
  CalibrationConfig config;
  config.site = seq.site;
  VectorImuSource imu(run.imu);
  const NoReferenceAlignment alignment = align_without_reference(config, imu);
  REQUIRE(alignment.rest.size() == 19);
  const TableProgram right = program_of(seq, kArcsec);
  CHECK(match_program(right, alignment.rest, alignment.detection.trim, imu, config.initial.gyro).size() == 18);
  const auto mismatch = [&](const TableProgram& program) -> std::optional<ProgramMismatch> {
    try {
      match_program(program, alignment.rest, alignment.detection.trim, imu, config.initial.gyro);
    } catch (const ProgramMismatch& e) {
      return e;
    }
    return std::nullopt;
  };
  SECTION("a turn of the wrong size") {
    TableProgram wrong = right;
    wrong.steps[5].angle = 180.0 * kDeg;  // the third rotation
    const std::optional<ProgramMismatch> e = mismatch(wrong);
    REQUIRE(e);
    CHECK(e->step() == 5);
    CHECK(std::abs(e->t() - alignment.rest[2].t_end) < 1e-9);
    CHECK_THAT(e->what(), Catch::Contains("180 deg about the body x axis"));
  }
  SECTION("a missing rest: the program omits a turn and a dwell") {
    TableProgram missing = right;
    missing.steps.erase(missing.steps.begin() + 3, missing.steps.begin() + 5);
    const std::optional<ProgramMismatch> e = mismatch(missing);
    REQUIRE(e);
    // All turns are 90 deg: the shift shows where the axis differs (the fourth motion, about y).
    CHECK(e->step() == 7);
  }
  SECTION("an extra rest in the program") {
    TableProgram extra = right;
    extra.steps.push_back(rotation(RotationAxis::x, RotationFrame::body, 90.0));
    extra.steps.push_back(dwell(30.0));
    const std::optional<ProgramMismatch> e = mismatch(extra);
    REQUIRE(e);
    CHECK(e->step() == right.steps.size() + 1);
    CHECK_THAT(e->what(), Catch::Contains("no rest in the data"));
  }
  SECTION("a dwell of the wrong length") {
    TableProgram longer = right;
    longer.steps[4].duration = 100.0;
    const std::optional<ProgramMismatch> e = mismatch(longer);
    REQUIRE(e);
    CHECK(e->step() == 4);
  }
  SECTION("partial knowledge: dwells without durations, a reposition instead of a turn") {
    TableProgram partial = right;
    for (CommandedStep& s : partial.steps) {
      if (s.kind == CommandedStep::Kind::dwell) s.duration.reset();
    }
    partial.steps[3] = CommandedStep{};
    partial.steps[3].kind = CommandedStep::Kind::reposition;
    CHECK(match_program(partial, alignment.rest, alignment.detection.trim, imu, config.initial.gyro).size() == 17);
  }
}
