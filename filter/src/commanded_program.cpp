#include "sinscal/filter/commanded_program.hpp"

#include <cmath>
#include <sstream>

#include "sinscal/filter/commanded_transition.hpp"
#include "sinscal/filter/error_model.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

namespace {

std::string text(double x, int digits = 10) {
  std::ostringstream out;
  out.precision(digits);
  out << x;
  return out.str();
}

std::string degrees(double rad) { return text(rad / units::kDeg, 4) + " deg"; }

Vector3 unit_axis(RotationAxis axis) {
  switch (axis) {
    case RotationAxis::x: return Vector3::UnitX();
    case RotationAxis::y: return Vector3::UnitY();
    case RotationAxis::z: return Vector3::UnitZ();
  }
  return Vector3::UnitX();
}

// The program as rests and the motions between them: consecutive dwells are one rest.
struct ProgramRest {
  std::size_t first_step = 0;
  std::optional<double> duration;  // sum of the dwells, if every one is known [s]
};
struct ProgramMotion {
  std::size_t first_step = 0;
  std::vector<std::size_t> steps;  // rotations and repositions, in order
  bool reposition = false;
};

// The composed motion of `motion`'s rotations (commanded_transition.hpp).
CommandedTransition compose(const TableProgram& program, const ProgramMotion& motion) {
  CommandedTransition transition;
  transition.step = motion.first_step;
  for (std::size_t index : motion.steps) {
    const CommandedStep& s = program.steps[index];
    const Matrix3 rotation = exp_so3(s.angle * unit_axis(s.axis));
    if (s.frame == RotationFrame::body) {
      transition.R_b = transition.R_b * rotation;
    } else {
      transition.L_n = rotation * transition.L_n;
    }
  }
  // The angles' directions at the end, carried by the later rotations of the same frame.
  Matrix3 body_after = Matrix3::Identity();  // B_{i+1} ... B_m
  Matrix3 nav_after = Matrix3::Identity();   // N_k ... N_{j+1}
  for (auto it = motion.steps.rbegin(); it != motion.steps.rend(); ++it) {
    const CommandedStep& s = program.steps[*it];
    const Vector3 u = unit_axis(s.axis);
    const Matrix3 rotation = exp_so3(s.angle * u);
    if (s.frame == RotationFrame::body) {
      transition.angle_axes_b.push_back(body_after.transpose() * u);
      body_after = rotation * body_after;
    } else {
      transition.angle_axes_n.push_back(nav_after * u);
      nav_after = nav_after * rotation;
    }
  }
  return transition;
}

// The gyros' turn between the rests against the command: the angle between the commanded and the
// measured rotation, or between their sizes where the axis in b is not known here.
struct MeasuredTurn {
  double misfit = 0.0;     // [rad]
  double commanded = 0.0;  // size of the command [rad]
  std::string measured;    // what the gyros turned, for the message
  std::string command;     // what the program turns
};

std::string vector_text(const Vector3& v_rad) {
  return "(" + text(v_rad.x() / units::kDeg, 4) + ", " + text(v_rad.y() / units::kDeg, 4) + ", " +
         text(v_rad.z() / units::kDeg, 4) + ") deg";
}

const char* axis_name(RotationAxis axis) {
  switch (axis) {
    case RotationAxis::x: return "x";
    case RotationAxis::y: return "y";
    case RotationAxis::z: return "z";
  }
  return "x";
}

// Reads the samples up to transition.t_after: the specific force over the rest before (from
// rest_begin), the increments after t_before.
MeasuredTurn measured_turn(const TableProgram& program, const ProgramMotion& motion,
                           const CommandedTransition& transition, double rest_begin, ImuSource& imu,
                           const TriadErrors& gyro, double& t_prev, ImuSample& sample, bool& have) {
  Vector3 sum = Vector3::Zero();
  Vector3 dv_rest = Vector3::Zero();
  Matrix3 C_b0_b = Matrix3::Identity();
  double path = 0.0;
  while (have && sample.t <= transition.t_after) {
    if (sample.t > transition.t_before) {
      const Vector3 dtheta = compensate_increment(gyro, sample.dtheta, sample.t - t_prev);
      sum += dtheta;
      path += dtheta.norm();
      C_b0_b = C_b0_b * exp_so3(dtheta);
    } else if (sample.t >= rest_begin) {
      dv_rest += sample.dv;
    }
    t_prev = sample.t;
    have = imu.next(sample);
  }
  MeasuredTurn turn;
  bool navigation = false;
  std::string command;
  for (std::size_t index : motion.steps) {
    const CommandedStep& s = program.steps[index];
    navigation = navigation || s.frame == RotationFrame::navigation;
    if (!command.empty()) command += ", then ";
    command += degrees(s.angle) + " about the " + (s.frame == RotationFrame::body ? "body " : "navigation ") +
               axis_name(s.axis) + " axis";
    turn.commanded += std::abs(s.angle);
  }
  turn.command = command;
  if (motion.steps.size() == 1) {
    // One axis, fixed in b and in n during the turn: the increments sum to angle * u_b (a full
    // turn counts 360 deg). u_b is the axis for a body axis, the rest's specific force (up) for
    // the navigation z axis; about a horizontal navigation axis only the size is compared.
    const CommandedStep& s = program.steps[motion.steps.front()];
    const Vector3 u = unit_axis(s.axis);
    turn.measured = vector_text(sum) + " in b";
    if (s.frame == RotationFrame::body) {
      turn.misfit = (sum - s.angle * u).norm();
    } else if (s.axis == RotationAxis::z && dv_rest.norm() > 0.0) {
      turn.misfit = (sum - s.angle * dv_rest.normalized()).norm();
    } else {
      turn.misfit = std::abs(sum.norm() - std::abs(s.angle));
    }
  } else if (!navigation) {
    turn.misfit = log_so3(transition.R_b.transpose() * C_b0_b).norm();
    turn.measured = "a rotation of " + vector_text(log_so3(C_b0_b)) + " in b";
  } else {
    // Axes of both frames: the attitude between them is not known here; the path lengths.
    turn.misfit = std::abs(path - turn.commanded);
    turn.measured = "a path of " + degrees(path);
  }
  return turn;
}

}  // namespace

Observation3 commanded_rotation_observation(const CommandedTransition& transition, const Matrix3& C_n_b_clone,
                                            const Matrix3& C_n_b_estimate, const StateGroup& clone,
                                            double angle_sigma, double axis_sigma) {
  Observation3 o;
  o.offset = NavIdx::att;
  o.block_offset = clone.offset;
  o.H_block = -transition.L_n;
  const Matrix3 C_n_b_predicted = transition.L_n * C_n_b_clone * transition.R_b;
  o.residual = attitude_residual(C_n_b_predicted, C_n_b_estimate);
  Matrix3 R = Matrix3::Identity() * (axis_sigma * axis_sigma);
  const double var = angle_sigma * angle_sigma;
  for (const Vector3& d_n : transition.angle_axes_n) R.noalias() += var * d_n * d_n.transpose();
  for (const Vector3& d_b : transition.angle_axes_b) {
    const Vector3 d_n = C_n_b_estimate * d_b;
    R.noalias() += var * d_n * d_n.transpose();
  }
  o.covariance = R;
  o.sigma = std::sqrt(R.trace() / 3.0);
  return o;
}

bool observes_common_misalignment(const CommandedProgramSettings& program) {
  // A body rotation of the program is exactly I or a turn of at least an arcsecond's size.
  constexpr double kIdentityAngle = 1e-9;  // [rad]
  for (const CommandedTransition& transition : program.transitions) {
    if (log_so3(transition.R_b).norm() > kIdentityAngle) return true;
  }
  return false;
}

namespace {

// The program as rests and motions: consecutive dwells are one rest, motions[j] between rests[j]
// and rests[j + 1]. Throws ProgramMismatch for a program that starts with a motion.
struct ProgramShape {
  std::vector<ProgramRest> rests;
  std::vector<ProgramMotion> motions;
};

ProgramShape program_shape(const TableProgram& program, const std::vector<RestInterval>& rest) {
  ProgramShape shape;
  std::optional<ProgramMotion> trailing;
  for (std::size_t i = 0; i < program.steps.size(); ++i) {
    const CommandedStep& s = program.steps[i];
    if (s.kind == CommandedStep::Kind::dwell) {
      if (trailing || shape.rests.empty()) {
        if (trailing) shape.motions.push_back(*trailing);
        trailing.reset();
        shape.rests.push_back({i, s.duration});
      } else if (shape.rests.back().duration && s.duration) {
        *shape.rests.back().duration += *s.duration;
      } else {
        shape.rests.back().duration.reset();
      }
      continue;
    }
    if (shape.rests.empty()) {
      throw ProgramMismatch(i, rest.empty() ? 0.0 : rest.front().t_begin,
                            "the program starts with a motion: expected a dwell first (the data must start at rest "
                            "for the alignment)");
    }
    if (!trailing) trailing = ProgramMotion{i, {}, false};
    trailing->steps.push_back(i);
    if (s.kind == CommandedStep::Kind::reposition) trailing->reposition = true;
  }
  if (shape.rests.empty()) throw std::invalid_argument("the program has no dwell");
  return shape;
}

// A dwell with a duration against the rest found for it.
void check_dwell(const ProgramRest& dwell, const RestInterval& found_rest, double trim) {
  if (!dwell.duration) return;
  const double expected = *dwell.duration;
  const double found = found_rest.duration();
  const double shortest = expected - 2.0 * trim - kDwellSlack - kDwellFraction * expected;
  if (found > expected + kDwellSlack || found < shortest) {
    throw ProgramMismatch(dwell.first_step, found_rest.t_begin,
                          "the program's dwell of " + text(expected) + " s matches the rest from t = " +
                              text(found_rest.t_begin) + " s to " + text(found_rest.t_end) + " s in the data, " +
                              text(found) + " s long: expected " + text(std::max(shortest, 0.0)) + " to " +
                              text(expected + kDwellSlack) + " s (a missing or extra rest, or the wrong program)");
  }
}

// As many rests in the data as in the program, else the first that differs.
void check_rest_count(const std::vector<ProgramRest>& rests, const std::vector<RestInterval>& rest) {
  if (rest.size() > rests.size()) {
    const RestInterval& extra = rest[rests.size()];
    throw ProgramMismatch(rests.back().first_step, extra.t_begin,
                          "the data hold " + std::to_string(rest.size()) + " rests, the program " +
                              std::to_string(rests.size()) + " (consecutive dwells count as one): an extra rest "
                              "from t = " + text(extra.t_begin) + " s to " + text(extra.t_end) +
                              " s after the program's last dwell");
  }
  if (rest.size() < rests.size()) {
    throw ProgramMismatch(rests[rest.size()].first_step, rest.back().t_end,
                          "the program holds " + std::to_string(rests.size()) + " rests (consecutive dwells count "
                          "as one), the data " + std::to_string(rest.size()) + ": this dwell has no rest in the "
                          "data, whose last rest ends at t = " + text(rest.back().t_end) + " s");
  }
}

}  // namespace

std::vector<CommandedTransition> match_program(const TableProgram& program, const std::vector<RestInterval>& rest,
                                               double trim, ImuSource& imu, const TriadErrors& gyro) {
  const ProgramShape shape = program_shape(program, rest);
  std::vector<CommandedTransition> transitions;
  imu.rewind();
  ImuSample sample;
  bool have = imu.next(sample);
  double t_prev = have ? sample.t : 0.0;
  const std::size_t matched = std::min(shape.rests.size(), rest.size());
  for (std::size_t j = 0; j < matched; ++j) {
    check_dwell(shape.rests[j], rest[j], trim);
    if (j + 1 >= matched) break;
    const ProgramMotion& motion = shape.motions[j];
    CommandedTransition transition = compose(program, motion);
    transition.t_before = rest[j].t_end;
    transition.t_after = rest[j + 1].t_begin;
    const MeasuredTurn turn =
        measured_turn(program, motion, transition, rest[j].t_begin, imu, gyro, t_prev, sample, have);
    if (motion.reposition) continue;
    const double tolerance = std::max(kTurnAngleTolerance * turn.commanded, kTurnAngleFloor);
    if (turn.misfit > tolerance) {
      imu.rewind();
      throw ProgramMismatch(motion.first_step, transition.t_before,
                            "the program turns by " + turn.command + " between the rests ending at t = " +
                                text(transition.t_before) + " s and starting at t = " + text(transition.t_after) +
                                " s; the gyros turn by " + turn.measured + ", " + degrees(turn.misfit) +
                                " off: expected within " + degrees(tolerance) +
                                " (a missing or extra rest, or a turn of the wrong size)");
    }
    transitions.push_back(transition);
  }
  imu.rewind();
  check_rest_count(shape.rests, rest);
  return transitions;
}

TableProgram program_of_sequence(const TurntableSequence& sequence, double angle_sigma) {
  TableProgram program;
  program.angle_sigma = angle_sigma;
  for (const TurntableStep& step : sequence.steps) {
    CommandedStep s;
    if (step.kind == TurntableStep::Kind::dwell) {
      s.duration = step.duration;
    } else {
      s.kind = CommandedStep::Kind::rotate;
      s.axis = step.axis;
      s.frame = step.frame;
      s.angle = step.angle;
      s.rate = step.rate;
    }
    program.steps.push_back(s);
  }
  return program;
}

std::vector<CommandedTransition> program_transitions(const TableProgram& program, const std::vector<RestInterval>& rest) {
  const ProgramShape shape = program_shape(program, rest);
  if (rest.size() != shape.rests.size()) {
    throw std::invalid_argument("the program holds " + std::to_string(shape.rests.size()) + " rests, " +
                                std::to_string(rest.size()) + " given");
  }
  std::vector<CommandedTransition> transitions;
  for (std::size_t j = 0; j + 1 < rest.size(); ++j) {
    if (shape.motions[j].reposition) continue;
    CommandedTransition transition = compose(program, shape.motions[j]);
    transition.t_before = rest[j].t_end;
    transition.t_after = rest[j + 1].t_begin;
    transitions.push_back(transition);
  }
  return transitions;
}

CommandedProgramSettings program_observations(const TableProgram& program,
                                              const std::vector<CommandedTransition>& transitions) {
  CommandedProgramSettings settings;
  settings.transitions = transitions;
  settings.angle_sigma = program.angle_sigma;
  // The table's axes are known as well as its angles (one number for the program's accuracy).
  settings.axis_sigma = program.angle_sigma;
  return settings;
}

CalibrationResult calibrate_with_program(const CalibrationConfig& config, ImuSource& imu,
                                         const TableProgram& program, NoReferenceAlignment* alignment,
                                         std::vector<CommandedTransition>* transitions,
                                         const std::function<void(const HistoryRecord&)>& on_history) {
  if (!(program.angle_sigma > 0.0)) throw std::invalid_argument("the program's angle sigma must be positive");
  const NoReferenceAlignment aligned = align_without_reference(config, imu);
  if (alignment) *alignment = aligned;
  const std::vector<CommandedTransition> matched =
      match_program(program, aligned.rest, aligned.detection.trim, imu, config.initial.gyro);
  if (transitions) *transitions = matched;
  ImuSourceFrom filter_imu(imu, aligned.alignment_interval.t_end);
  filter_imu.rewind();
  ImuSample first;
  if (!filter_imu.next(first)) throw std::invalid_argument("the IMU data end with the alignment interval");
  filter_imu.rewind();
  return calibrate(no_reference_filter_config(config, aligned), filter_imu,
                   CommandedProgram{aligned, program_observations(program, matched)}, on_history);
}

}  // namespace sinscal
