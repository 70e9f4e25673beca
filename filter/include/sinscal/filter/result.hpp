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

/// A misfit as found: what the last pass showed, its likely cause and the evidence for it (numbers,
/// the settings a remedy depends on). Its sentence is written at the edge (io/misfit_text.hpp), for
/// the command line and Python alike.
struct MisfitDiagnosis {
  enum class Finding {
    // A CalibrationMisfit (no result):
    inconsistent,     // the NIS per dof far above 1 (velocity_nis, attitude_nis, largest_forced_nis)
    diverged,         // the covariance broke down in a run without a reference (divergence)
    // Either (rejected, innovations, gate_probability):
    gate_rejections,  // the gate rejected more than a model that fits would (a fraction 1e-3)
    // A result not converged:
    not_fitting,      // the NIS per dof above converged_nis_bound (fit_nis)
    still_moving,     // the innovations fit, the estimates still moved when passes_allowed ran out
    not_converged,    // none of these: the likely cause alone
  };
  Finding finding = Finding::not_converged;
  MisfitCause cause = MisfitCause::data_jump;
  int pass = 0;  // the last pass (1-based)
  // The finding's numbers.
  double velocity_nis = 0.0;        // mean NIS per dof of the accepted updates
  double attitude_nis = 0.0;
  double largest_forced_nis = 0.0;  // of an update forced through after a gate lock-out
  double rejected = 0.0;            // innovations the gate rejected
  double innovations = 0.0;         // of so many
  double gate_probability = 0.0;    // the gate's setting
  std::string divergence;           // diverged: the filter's message
  double fit_nis = 0.0;             // largest of the still-epoch, velocity and attitude NIS per dof
  double converged_nis_bound = 0.0;  // above it a result is not called converged
  int passes_allowed = 0;
  // The cause's evidence.
  bool self_aligned = false;           // a run without a reference
  std::size_t turning_epochs = 0;      // zero-velocity epochs inside the rest intervals with the table turning
  double nis_turning = 0.0;            // velocity NIS per dof while the table turns
  double nis_still = 0.0;              // ... still
  double nis_after_motion = 0.0;       // ... in the first kAfterMotionWindow after a turn
  bool table_lever_arm_given = false;  // a table lever arm given or estimated
  double prior_excursion = 0.0;        // largest |estimate change| / prior sigma
  ImuExtraTerms estimated_terms;       // the real-data terms the run estimated
  bool full_model = true;              // the installation model is full
};

/// What one observation channel did in a pass (the gate's counts and the innovations' fit).
struct ChannelStatistics {
  std::size_t updates = 0;   // accepted
  std::size_t rejected = 0;  // rejected by the gate
  std::size_t forced = 0;    // applied after gate.max_consecutive_rejections rejections
  double nis_mean = 0.0;     // mean NIS / dof of the accepted updates (~1)
};

/// The zero-velocity channel: its statistics and where the table was when it observed.
struct VelocityStatistics : ChannelStatistics {
  std::size_t skipped_moving = 0;  // epochs outside no_reference.velocity_rest_intervals (no observation)
  // Mean NIS / dof of every velocity innovation (accepted or not) at epochs where the table turns
  // (|omega_nb_b| > kTurningRate) and where it is still: an IMU point that moves only while the
  // table turns (an unmodelled table lever arm) shows in the first alone.
  double nis_turning = 0.0;
  std::size_t turning_epochs = 0;  // velocity innovations at turning epochs (none if rest intervals hold no motion)
  double nis_still = 0.0;
  std::size_t still_epochs = 0;    // velocity innovations at still epochs
  // Mean NIS / dof of the velocity innovations at still epochs within kAfterMotionWindow of the
  // table's last motion: a velocity error built up only while turning (inner lever arms, a time
  // offset between the triads) shows at the first rest epochs after each turn, when runs without
  // a reference observe no velocity during the turn itself.
  double nis_after_motion = 0.0;
};

/// Summary of one pass over the data.
struct PassSummary {
  int pass = 0;                    // 1-based
  std::size_t samples = 0;         // IMU samples replayed
  VelocityStatistics velocity;     // the zero velocity at rest
  ChannelStatistics attitude;      // the reference attitude (or the commanded program's attitude changes)
  double max_change_sigma = 0.0;   // largest |parameter change in this pass| / sigma
  double nonlinearity_sigma = 0.0; // (largest dimensionless excursion or attitude correction)^2 / smallest such sigma
};

/// One history record (the convergence users inspect).
struct HistoryRecord {
  int pass = 0;
  double t = 0.0;                   // [s]
  Eigen::VectorXd estimate;         // per state: nav states the last correction, parameters the estimate
  Eigen::VectorXd sigma;            // per state 1-sigma
  // The innovations since the previous record of the pass (none at a pass's first record), every
  // one whether its gate accepted it or not, and the sum of their NIS (3 degrees of freedom each):
  // the running NIS of docs/formats.md "calibrate: INNOVATIONS.csv".
  std::size_t velocity_innovations = 0;
  double velocity_nis = 0.0;
  std::size_t attitude_innovations = 0;  // reference attitude and commanded rotations (the attitude gate)
  double attitude_nis = 0.0;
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
  // Not converged: what was found and its likely cause (MisfitDiagnosis; the same tests as a
  // CalibrationMisfit's). Its sentence: io::not_converged_explanation.
  std::optional<MisfitDiagnosis> misfit;
  // Navigation states reinitialised from the reference in the last pass: a streak of gated
  // observations whose forced update would have been a jump (NIS per dof above kMaxForcedNisPerDof).
  std::vector<NavigationReset> navigation_resets;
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

/// The FilterDivergence of a result whose last pass does not fit the data, with its diagnosis. what()
/// names the pass and the finding only; the full sentence with the likely cause and its remedy:
/// io::misfit_message.
class CalibrationMisfit : public FilterDivergence {
 public:
  CalibrationMisfit(const MisfitDiagnosis& diagnosis, const ImuParameters& change)
      : FilterDivergence("pass " + std::to_string(diagnosis.pass) + ": the last pass does not fit the data"),
        diagnosis_(diagnosis),
        change_(change) {}
  MisfitCause cause() const { return diagnosis_.cause; }
  const MisfitDiagnosis& diagnosis() const { return diagnosis_; }
  /// The estimate at the end minus the initial estimate (SI): what a prior must allow.
  const ImuParameters& change() const { return change_; }

 private:
  MisfitDiagnosis diagnosis_;
  ImuParameters change_;
};

}  // namespace sinscal
