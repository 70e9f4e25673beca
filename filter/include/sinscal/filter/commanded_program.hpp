// Runs whose reference is the known program (docs/reference_formats.md, the program reference):
// no recorded attitude, but the program the table or a hand executed.
//   1. the rest intervals of the data (rest_detection.hpp) and the coarse alignment over the first
//      (no_reference.hpp), as for a run without a reference;
//   2. match_program: the rests are matched in order to the program's dwells (consecutive dwells
//      are one rest), and each motion between two rests is checked against the data: the
//      gyros' integrated rotation (the compensation of the config's initial estimate) must turn by
//      the commanded angle within kTurnAngleTolerance (a single rotation: |sum of dtheta|, so a full
//      turn counts 360 degrees; several: the angle of the composed rotation), and a dwell with a
//      duration must have a rest of about that length. A missing or extra rest, or a turn of the
//      wrong size, is a ProgramMismatch naming the step and the time;
//   3. calibrate() with the CommandedProgram attitude input (attitude_input.hpp): velocity updates
//      inside the rests and each commanded motion without a
//      reposition as an observation of the attitude change (commanded_transition.hpp). Repositions
//      (a hand placing the IMU on its next face) observe nothing. The common misalignment of both
//      triads is then observable (a body-axis turn about a known axis), so the result is in the
//      table's frame, as with a recorded reference; the covariance is not constrained to a null
//      direction and the common misalignment is not held. Without a body-axis turn among the
//      observed motions (observes_common_misalignment) both are, as without a reference.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sinscal/filter/attitude_input.hpp"
#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/no_reference.hpp"
#include "sinscal/mechanization/turntable.hpp"

namespace sinscal {

/// One step of a program, with what is known of it.
struct CommandedStep {
  enum class Kind { dwell, rotate, reposition };
  Kind kind = Kind::dwell;
  std::optional<double> duration;            // dwell: [s], if known
  RotationAxis axis = RotationAxis::x;       // rotate: coordinate axis of `frame`
  RotationFrame frame = RotationFrame::body;  // rotate
  double angle = 0.0;                        // rotate: signed angle [rad]
  std::optional<double> rate;                // rotate: cruise rate [rad/s], if known
};

/// A commanded program: its steps in order, and the 1-sigma of each commanded angle.
struct TableProgram {
  std::vector<CommandedStep> steps;
  double angle_sigma = 0.0;  // [rad]
};

/// A measured turn fits a commanded one when |measured - commanded| <= max(this fraction of
/// |commanded|, kTurnAngleFloor): far above any scale factor error of a calibrated IMU (per cent
/// for MEMS) and a hand's full turn, far below the 90 degrees of a missing or extra turn.
inline constexpr double kTurnAngleTolerance = 0.1;  // [-]
inline constexpr double kTurnAngleFloor = 0.08726646259971647;  // 5 deg [rad]
/// A dwell with a duration fits a rest no longer than it plus kDwellSlack, and no shorter than it
/// minus the rest detection's trim at both ends and kDwellSlack plus kDwellFraction of it (a ramp
/// the detection refuses) [s, -].
inline constexpr double kDwellSlack = 2.0;
inline constexpr double kDwellFraction = 0.1;

/// A program that does not fit the data: the program step, the time, and what differs.
class ProgramMismatch : public std::invalid_argument {
 public:
  ProgramMismatch(std::size_t step, double t, const std::string& what)
      : std::invalid_argument(what), step_(step), t_(t) {}
  std::size_t step() const { return step_; }  // index into TableProgram::steps
  double t() const { return t_; }              // [s]

 private:
  std::size_t step_;
  double t_;
};

/// Steps 1-2: the transitions of the program over `rest` (the detected rests, sorted), checked
/// against the gyro data of `imu` compensated with `gyro` (rewound before and after). Throws
/// ProgramMismatch; std::invalid_argument if the program has no dwell.
std::vector<CommandedTransition> match_program(const TableProgram& program, const std::vector<RestInterval>& rest,
                                               double trim, ImuSource& imu, const TriadErrors& gyro);

/// The program of a sequence as a user writes it: every duration and angle, each angle known to
/// `angle_sigma` [rad].
TableProgram program_of_sequence(const TurntableSequence& sequence, double angle_sigma);

/// The program's commanded motions over rests known to fit it (`rest[j]` the program's j-th rest,
/// as many as it holds; consecutive dwells are one rest), without the data check of match_program
/// (a nominal trajectory: observability.hpp). Motions with a reposition observe nothing and are left out.
std::vector<CommandedTransition> program_transitions(const TableProgram& program, const std::vector<RestInterval>& rest);

/// What step 3 observes of the matched motions (CommandedProgram::observations); the filter runs
/// with no_reference_filter_config.
CommandedProgramSettings program_observations(const TableProgram& program,
                                              const std::vector<CommandedTransition>& transitions);

/// Steps 1-3. `alignment` (optional) receives what step 1 found, `transitions` what step 2 matched.
CalibrationResult calibrate_with_program(const CalibrationConfig& config, ImuSource& imu,
                                         const TableProgram& program, NoReferenceAlignment* alignment = nullptr,
                                         std::vector<CommandedTransition>* transitions = nullptr,
                                         const std::function<void(const HistoryRecord&)>& on_history = nullptr);

}  // namespace sinscal
