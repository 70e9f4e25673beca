// The program reference of a Ferraris-like session (issue 30; imucal's real session in
// tests/cli/test_real_sessions_calibrate_cli.cpp): faces reached by repositions (unmeasured moves
// that observe nothing) and three full turns about the vertical. Full turns leave the common
// misalignment unobservable, which is then kept as without a reference (observes_common_misalignment).
// Shown: the run converges, every gyro scale factor has a sigma below its prior, every parameter
// is within 3 sigma of the truth (accelerometer frame), and each full turn, integrated with the
// estimated gyro errors, closes as the true gyro errors close it within 3 sigma of the closure's
// spread from the estimate's covariance. And the clone of a loose attitude (a MEMS session's
// heading known to a radian) keeps the covariance positive definite (the loss of positive definiteness on
// imucal's session).
#include <catch2/catch.hpp>

#include "calibration_scenario.hpp"
#include "sinscal/filter/commanded_program.hpp"
#include "sinscal/filter/replay.hpp"
#include "sinscal/mechanization/so3.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
constexpr double kThreeSigma = 3.0;
// Central differences of the closure with respect to a gyro parameter: the closure is smooth, the
// O(h^2) truncation at h = 1e-7 is far below the turn's sigma (~1e-4 rad).
constexpr double kStep = 1e-7;
// A scale factor is observed when its posterior sigma is below this fraction of the prior.
constexpr double kObservedRatio = 0.5;

const RotationAxis X = RotationAxis::x;
const RotationAxis Y = RotationAxis::y;
const RotationAxis Z = RotationAxis::z;

// The faces: the 19 positions of multi_position_sequence (20 s rests), each reached by a move the
// program calls a reposition; then full turns about the vertical, each placed by a reposition.
TurntableSequence ferraris_sequence() {
  TurntableSequence seq = multi_position_sequence(20.0);
  seq.site = Geodetic{49.6 * kDeg, 11.0 * kDeg, 280.0};
  const double rate = 30.0 * kDeg;
  const auto dwell = [&] { seq.steps.push_back(TurntableStep::dwell(20.0)); };
  const auto full_turn = [&] {
    seq.steps.push_back(TurntableStep::rotate(Z, RotationFrame::navigation, -360.0 * kDeg, rate));
    dwell();
  };
  full_turn();
  seq.steps.push_back(TurntableStep::rotate(Y, RotationFrame::body, 90.0 * kDeg, rate));
  dwell();
  full_turn();
  seq.steps.push_back(TurntableStep::rotate(X, RotationFrame::body, 90.0 * kDeg, rate));
  dwell();
  full_turn();
  return seq;
}

// The program a user writes: body turns between faces are hand repositions.
TableProgram ferraris_program(const TurntableSequence& seq, double sigma) {
  TableProgram program;
  program.angle_sigma = sigma;
  for (const TurntableStep& step : seq.steps) {
    CommandedStep s;
    if (step.kind == TurntableStep::Kind::dwell) {
      s.kind = CommandedStep::Kind::dwell;
    } else if (step.frame == RotationFrame::body) {
      s.kind = CommandedStep::Kind::reposition;
    } else {
      s.kind = CommandedStep::Kind::rotate;
      s.axis = step.axis;
      s.frame = step.frame;
      s.angle = step.angle;
    }
    program.steps.push_back(s);
  }
  return program;
}

// The rotation the gyros, compensated with `gyro`, measure between t0 and t1: log(prod exp(dtheta)).
Vector3 closure(const std::vector<ImuSample>& imu, const TriadErrors& gyro, double t0, double t1) {
  Matrix3 C_b0_b = Matrix3::Identity();
  for (std::size_t k = 1; k < imu.size(); ++k) {
    if (imu[k].t <= t0 || imu[k].t > t1) continue;
    C_b0_b = C_b0_b * exp_so3(compensate_increment(gyro, imu[k].dtheta, imu[k].t - imu[k - 1].t));
  }
  return log_so3(C_b0_b);
}
}  // namespace

TEST_CASE("program reference: a Ferraris-like session of repositions and full turns, its turns closing",
          "[commanded_program][calibrator]") {
  const TurntableSequence seq = ferraris_sequence();
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 11);
  CalibrationConfig config;
  config.site = seq.site;
  VectorImuSource imu(run.imu);
  NoReferenceAlignment alignment;
  std::vector<CommandedTransition> transitions;
  const double program_sigma = 2.0 * kArcsec;  // a table's full turn
  const CalibrationResult result =
      calibrate_with_program(config, imu, ferraris_program(seq, program_sigma), &alignment, &transitions);
  REQUIRE(alignment.rest.size() == 24);
  REQUIRE(transitions.size() == 3);
  INFO((result.misfit ? static_cast<int>(result.misfit->cause) : -1));  // the likely cause, when not converged
  CHECK(result.converged);
  CHECK(result.passes.back().attitude.updates == 3);
  CHECK_FALSE(result.commanded_program);  // full turns only: the common misalignment stays unobservable
  // Every parameter within 3 sigma of the truth in the accelerometer frame (the common rotation
  // unobservable, as without a reference).
  const AccelerometerFrameComparison frame = in_accelerometer_frame(result, run.truth);
  for (const auto& [estimate, sigma, truth, name] :
       {std::tuple{frame.estimate.gyro, frame.sigma.gyro, frame.truth->gyro, "gyro"},
        std::tuple{frame.estimate.accelerometer, frame.sigma.accelerometer, frame.truth->accelerometer, "accel"}}) {
    const TriadParamVector e = pack(estimate) - pack(truth);
    const TriadParamVector s = pack(sigma);
    for (int i = 0; i < TriadParam::size; ++i) {
      if (!(s(i) > 0.0)) continue;  // the accelerometer frame's upper entries
      INFO(name << " parameter " << i << ": error/sigma " << e(i) / s(i));
      CHECK(std::abs(e(i)) < kThreeSigma * s(i));
    }
  }
  for (int i = 0; i < 3; ++i) {
    INFO("gyro scale factor " << i << ": sigma " << result.sigma.gyro.scale_factor_error(i));
    CHECK(result.sigma.gyro.scale_factor_error(i) > 0.0);
    CHECK(result.sigma.gyro.scale_factor_error(i) < kObservedRatio * config.prior.gyro.scale_factor_error);
  }
  // Each full turn: the estimated gyro errors close it as the true ones do, within 3 sigma of the
  // closure's spread from the gyro parameters' covariance (central differences).
  const TriadStateBlock& gb = result.layout.gyro();
  const Eigen::MatrixXd P_state = result.covariance.block(gb.offset, gb.offset, gb.size, gb.size);
  const Eigen::MatrixXd P_param = gb.J_param_state * P_state * gb.J_param_state.transpose();
  for (const CommandedTransition& t : transitions) {
    const Vector3 estimated = closure(run.imu, result.estimate.gyro, t.t_before, t.t_after);
    const Vector3 truth = closure(run.imu, run.truth.gyro, t.t_before, t.t_after);
    Eigen::Matrix<double, 3, TriadParam::size> J = Eigen::Matrix<double, 3, TriadParam::size>::Zero();
    for (int i = 0; i < TriadParam::size; ++i) {
      TriadParamVector plus = pack(result.estimate.gyro);
      TriadParamVector minus = plus;
      plus(i) += kStep;
      minus(i) -= kStep;
      J.col(i) = (closure(run.imu, unpack(plus), t.t_before, t.t_after) -
                  closure(run.imu, unpack(minus), t.t_before, t.t_after)) / (2.0 * kStep);
    }
    const Matrix3 S = J * P_param * J.transpose();
    for (int k = 0; k < 3; ++k) {
      INFO("turn at t = " << t.t_before << " s, axis " << k << ": closure " << estimated(k) / kDeg << " deg, true "
                          << truth(k) / kDeg << " deg, sigma " << std::sqrt(S(k, k)) / kDeg << " deg");
      CHECK(std::abs(estimated(k) - truth(k)) < kThreeSigma * std::sqrt(S(k, k)));
    }
  }
}

TEST_CASE("program reference: the clone of an attitude known to a radian keeps the covariance positive definite",
          "[commanded_program]") {
  CalibrationConfig config;
  config.observe = Observation::velocity;
  FilterModelOptions program;
  program.program_angle_sigma = 0.01 * kDeg;
  const FilterModel model = filter_model(config, program);
  const CommandedProgramSettings settings;
  Replay replay(config, model, false, &settings);
  Eigen::MatrixXd P = model.prior;
  // imucal's session: a tilt prior of 23000 arcsec (0.11 rad) per horizontal axis (mems_grade), the
  // heading gyrocompassed with a MEMS gyro known to a radian.
  P.block<3, 3>(NavIdx::att, NavIdx::att) = Vector3(0.11 * 0.11, 0.11 * 0.11, 1.0).asDiagonal();
  replay.begin_pass(1, P);
  replay.clone_attitude(Matrix3::Identity());
  CHECK(replay.filter().health().positive_definite);
}
