// What a calibration returns: the estimates and their covariance over the layout, the summary of
// each pass, and why a result that did not converge most likely does not fit (MisfitCause).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "sinscal/filter/glitch_detection.hpp"
#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/kalman.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// Why the innovations of a result's last pass do not fit its covariance (the likely cause, in
/// the order calibrate() tests them).
enum class MisfitCause {
  prior_too_tight,  // an estimate ended far outside its prior: the priors are for a better IMU
  table_lever_arm,  // the velocity innovations are largest while the table turns
  motion_term,      // ... largest at the first still epochs after each turn: an unmodelled term
                    // acting while turning (inner lever arms: size-effect; time-offset)
  alignment,        // a run without a reference, none of the above: the coarse alignment or the rest detection
  data_jump,        // a run with a reference, none of the above: a jump in the data or a diverged filter
  passes_exhausted, // not converged, the innovations fit and none of the above: passes.max too few
};

/// Summary of one pass over the data.
struct PassSummary {
  int pass = 0;                          // 1-based
  std::size_t samples = 0;               // IMU samples replayed
  std::size_t velocity_updates = 0;      // accepted
  std::size_t attitude_updates = 0;      // accepted
  std::size_t velocity_rejected = 0;     // rejected by the gate
  std::size_t attitude_rejected = 0;
  std::size_t velocity_skipped_moving = 0;  // epochs outside no_reference.velocity_rest_intervals (no observation)
  std::size_t velocity_forced = 0;       // applied after gate.max_consecutive_rejections rejections
  std::size_t attitude_forced = 0;
  double velocity_nis_mean = 0.0;        // mean NIS / dof of accepted velocity updates (~1)
  // Mean NIS / dof of every velocity innovation (accepted or not) at epochs where the table turns
  // (|omega_nb_b| > kTurningRate) and where it is still: an IMU point that moves only while the
  // table turns (an unmodelled table lever arm) shows in the first alone.
  double velocity_nis_turning = 0.0;
  std::size_t velocity_turning_epochs = 0;  // velocity innovations at turning epochs (none if rest intervals hold no motion)
  double velocity_nis_still = 0.0;
  // Mean NIS / dof of the velocity innovations at still epochs within kAfterMotionWindow of the
  // table's last motion: a velocity error built up only while turning (inner lever arms, a time
  // offset between the triads) shows at the first rest epochs after each turn, when runs without
  // a reference observe no velocity during the turn itself.
  double velocity_nis_after_motion = 0.0;
  double attitude_nis_mean = 0.0;
  double max_change_sigma = 0.0;         // largest |parameter change in this pass| / sigma
  double nonlinearity_sigma = 0.0;       // (largest dimensionless excursion or attitude correction)^2 / smallest such sigma
};

/// One history record (the convergence users inspect).
struct HistoryRecord {
  int pass = 0;
  double t = 0.0;                   // [s]
  Eigen::VectorXd estimate;         // per state: nav states the last correction, parameters the estimate
  Eigen::VectorXd sigma;            // per state 1-sigma
};

struct CalibrationResult {
  StateLayout layout{InstallationModel::full};
  ImuParameters estimate;                 // SPEC parameters
  ImuParameters sigma;                    // 1-sigma of every SPEC parameter (0 where not estimated)
  Eigen::VectorXd state_estimate;         // parameters in state coordinates, optional groups included (nav entries 0)
  Eigen::MatrixXd covariance;             // final covariance over layout.names()
  ImuExtraErrors extra_estimate;          // real-data terms (the config's initial.extra where not estimated)
  ImuExtraErrors extra_sigma;             // their 1-sigma (0 where not estimated)
  Vector3 table_lever_arm = Vector3::Zero();        // [m] (the config's known value where not estimated)
  Vector3 table_lever_arm_sigma = Vector3::Zero();  // [m] (0 where not estimated)
  std::vector<PassSummary> passes;
  bool converged = false;                 // the last pass met the convergence criterion
  // The attitude input was a CommandedProgram whose turns observed the common misalignment, which
  // the zero velocity alone does not (a body-axis turn; observes_common_misalignment).
  bool commanded_program = false;
  // Not converged: the likely cause (MisfitCause, the tests of CalibrationMisfit) and its explanation.
  std::optional<MisfitCause> likely_misfit;
  std::string misfit_explanation;
  // Navigation states reinitialised from the reference in the last pass: a streak of gated
  // observations whose forced update would have been a jump (NIS per dof above kMaxForcedNisPerDof).
  std::vector<Glitch> navigation_resets;
  double t_start = 0.0;                   // [s]
  double t_end = 0.0;                     // [s]
};

/// An update forced through after a gate lock-out with a larger NIS per dof is a jump in the data
/// (an innovation 100 sigma off: a corrupted record, a slipped table), not a transient of the
/// linearisation: the replay reinitialises the navigation states from the reference instead.
inline constexpr double kMaxForcedNisPerDof = 1e4;

/// The table turns at an epoch when |omega_nb_b| exceeds this [rad/s] (0.1 deg/s, as the rest detection).
inline constexpr double kTurningRate = 1.7453292519943295e-3;
/// The still epochs up to this long after the table's last motion are "after motion" (PassSummary)
/// [s]: a few filter epochs, before the first updates have absorbed the velocity error of the turn.
inline constexpr double kAfterMotionWindow = 1.0;

/// The FilterDivergence of a result whose last pass does not fit the data, with its likely cause.
class CalibrationMisfit : public FilterDivergence {
 public:
  CalibrationMisfit(const std::string& what, MisfitCause cause, const ImuParameters& change)
      : FilterDivergence(what), cause_(cause), change_(change) {}
  MisfitCause cause() const { return cause_; }
  /// The estimate at the end minus the initial estimate (SI): what a prior must allow.
  const ImuParameters& change() const { return change_; }

 private:
  MisfitCause cause_;
  ImuParameters change_;
};

}  // namespace sinscal
