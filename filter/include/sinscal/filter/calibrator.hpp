// System-level calibration: replays a turntable run through a closed-loop error-state Kalman
// filter (StateLayout, error_dynamics, ErrorStateKalman) and estimates the sensor errors.
//
// Per IMU sample: compensate the raw increments with the current estimates (SPEC section 2),
// run the strapdown mechanization (position held at the site), accumulate the transition matrix.
// Per filter epoch (filter_rate_hz): predict the covariance, update with the zero velocity of
// the table and, with Observation::velocity_attitude, the turntable's reference attitude
// (interpolated to the epoch); gate each observation with a chi-square test; feed the estimate
// back into the navigation solution and the compensation (closed loop) and reset it to zero.
// Several passes over the data (PSINS does the same), each starting from the previous pass's
// estimate with a prior of passes.prior_inflation times the previous pass's sigma, capped by the
// configured prior (PassControl, replay.hpp), until a pass is known to be inside the linear range: either
// it moved no parameter by more than passes.convergence sigma, or the second-order bound of its
// linearisation, (largest excursion of a dimensionless parameter from the pass's start, or
// largest attitude correction)^2, is
// below passes.convergence times the smallest sigma of a dimensionless parameter.
//
// Data come from streaming sources (memory does not grow with the run length).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sinscal/filter/commanded_transition.hpp"
#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/glitch_detection.hpp"
#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/kalman.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/filter/table_lever_arm.hpp"
#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/imu_sample.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"
#include "sinscal/mechanization/turntable_geometry.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

/// A rewindable stream of IMU samples (runs/calibration_sources.hpp reads CSV files into it).
class ImuSource {
 public:
  virtual ~ImuSource() = default;
  /// Next sample; false at the end of the data.
  virtual bool next(ImuSample& sample) = 0;
  /// Back to the first sample (for the next pass).
  virtual void rewind() = 0;
};

/// A rewindable stream of reference attitudes, in increasing time.
class ReferenceSource {
 public:
  virtual ~ReferenceSource() = default;
  virtual bool next(ReferenceSample& sample) = 0;
  virtual void rewind() = 0;
};

/// 1-sigma of the 12 parameters of a triad (prior uncertainty).
struct TriadSigma {
  double bias = 0.0;                // [rad/s] or [m/s^2]
  double scale_factor_error = 0.0;  // [-]
  double installation = 0.0;        // [rad]
};

/// A time span in which the table is at rest (rest_detection.hpp finds them in the data).
struct RestInterval {
  double t_begin = 0.0;  // time stamp of the first rest sample [s]
  double t_end = 0.0;    // time stamp of the last rest sample [s]
  double duration() const { return t_end - t_begin; }
};

/// Static detection of runs without a reference attitude (rest_detection.hpp explains the test).
struct RestDetectionConfig {
  double window = 0.2;                            // averaging window [s]
  double gyro_threshold = 0.0;   // on | |omega| - Omega_ie | and the change of omega at rest [rad/s]; 0: from the data
  double accel_threshold = 0.0;  // on the change of f over a window at rest [m/s^2]; 0: from the data
  double min_rest_duration = 2.0;                 // shorter runs of rest samples are not rest intervals [s]
};

/// The initial attitude of a pass from the data themselves (runs without a reference,
/// no_reference.hpp), at the pass's starting estimates: the attitude, the Jacobian of its error
/// phi0 with respect to the SPEC parameter errors (phi0 = J_att_param dp + noise, dp = estimate -
/// truth, [gyro 12 | accelerometer 12] in TriadParam order) and the 1-sigma of the noise per n axis.
struct AlignedAttitude {
  Quaternion q_n_b = Quaternion::Identity();
  Eigen::Matrix<double, 3, 2 * TriadParam::size> J_att_param = Eigen::Matrix<double, 3, 2 * TriadParam::size>::Zero();
  Vector3 noise_sigma_n = Vector3::Zero();  // [rad]
};
using InitialAlignment = std::function<AlignedAttitude(const TriadErrors& gyro, const TriadErrors& accel)>;

/// A span of time [s].
struct TimeSpan {
  double t_begin = 0.0;
  double t_end = 0.0;
};

/// White noise of the sensors and the observations, random walk of the biases.
struct NoiseSettings {
  Vector3 gyro_arw = Vector3::Constant(0.001 * units::kDegPerSqrtHour);  // ARW per gyro axis [rad/sqrt(s)]
  Vector3 accel_vrw = Vector3::Constant(5.0 * units::kMicroG);  // VRW per accelerometer axis, 5 ug/sqrt(Hz) [m/s/sqrt(s)]
  double velocity_observation = 1e-4;   // zero-velocity observation 1-sigma per axis (table micro-motion) [m/s]
  double attitude_observation = 2.0 * units::kArcsec;  // reference attitude observation 1-sigma per axis [rad]
  double gyro_bias_random_walk = 0.0;   // parameter random walk of the gyro biases [rad/s/sqrt(s)]
  double accel_bias_random_walk = 0.0;  // parameter random walk of the accelerometer biases [m/s^2/sqrt(s)]

  /// The sensors' white noise as the navigation block's process noise takes it.
  NavProcessNoise white_noise() const { return {gyro_arw, accel_vrw}; }
};

/// Prior 1-sigma of the states.
struct PriorSettings {
  double attitude_sigma = 10.0 * units::kArcsec;  // on phi per axis [rad]
  std::optional<Vector3> attitude_sigma_n;  // if set: on phi per n axis (E, N, U), replaces the above [rad]
  double velocity_sigma = 1e-3;             // on dv per axis [m/s]
  TriadSigma gyro{0.1 * units::kDegPerHour, 300.0 * units::kPpm, 300.0 * units::kArcsec};  // gyro [rad/s, -, rad]
  TriadSigma accel{500.0 * units::kMicroG, 300.0 * units::kPpm, 300.0 * units::kArcsec};  // accelerometer [m/s^2, -, rad]
  ImuExtraSigma extra;                      // real-data terms turned on (units per term, imu_extra_states.hpp)
};

/// Initial estimates of the parameters (default: zero). `extra` is applied (and is the initial
/// estimate of the terms turned on) either way, so that known terms can be compensated without
/// estimating them.
struct InitialEstimate {
  TriadErrors gyro;     // gyro parameters [rad/s, -, rad]
  TriadErrors accel;    // accelerometer parameters [m/s^2, -, rad]
  ImuExtraErrors extra; // real-data terms (units per term, imu_extra_states.hpp)
};

/// Chi-square gate of the observations.
struct GateSettings {
  double probability = 0.99999;         // gate probability per observation; 0 disables gating [-]
  int max_consecutive_rejections = 10;  // then the next observation is applied regardless [-]
};

/// Passes over the data.
struct PassSettings {
  int max = 5;                  // most passes [-]
  double convergence = 0.1;     // convergence threshold of the passes [sigma]
  double prior_inflation = 10.0;  // prior of pass k > 1: this times pass k-1's sigma, capped by the prior [-]
};

/// Runs without a reference attitude (no_reference.hpp sets these; off for the reference runs).
struct NoReferenceSettings {
  // If set: zero-velocity observations only at epochs inside these (sorted, disjoint) intervals [s];
  // empty: at every epoch (the table holds the IMU still).
  std::optional<std::vector<RestInterval>> velocity_rest_intervals;
  RestDetectionConfig rest_detection;   // static detection of the rest intervals (rest_detection.hpp)
  // If set: each pass's initial attitude and the attitude block of its prior come from this (the
  // reference is not read): P_att = J P_param J^T + diag(noise^2), P_att,param = J P_param.
  InitialAlignment initial_alignment;
  // If true: after each feedback of an attitude correction phi (C_n_b <- exp([phi x]) C_n_b) the
  // attitude rows of the covariance are reset, P <- G* P G*^T with G* the error-state reset
  // constrained to keep the null direction below (replay.hpp observability_constrained_reset) [-]. Runs without
  // a reference (no_reference.hpp) set it: their common misalignment is unobservable, its null
  // direction in the model linearised at the estimate is (C_n_b delta, 0, [delta x] in both
  // installations), and a covariance left unrotated while C_n_b moves no longer has the model's
  // null direction: the filter then "observes" the mismatch and shrinks the sigma of the
  // unobservable direction (the EKF inconsistency of Huang, Mourikis & Roumeliotis 2010,
  // "Observability-based rules for designing consistent EKF SLAM estimators", IJRR 29(5); the
  // constraint is their remedy for this null space).
  bool rotate_covariance_with_correction = false;
  // If true and the layout holds the common rotation of both installations (coupling.hpp: both
  // triads' dC + [zeta x], not representable when one triad is lower-triangular): from the second
  // pass on, the common misalignment zeta (state_layout.hpp) is held at its value after the first [-].
  // Runs without a reference set it: each pass re-aligns over the same first dwell and
  // re-attributes the same alignment noise to zeta, which nothing observes, so zeta would walk
  // by the same step every pass (measured on data/sequences/short.json: 120 arcsec per pass).
  bool hold_common_misalignment = false;
  // If set: the commanded motions between the rests observe the attitude change
  // (commanded_transition.hpp; commanded_program.hpp sets it for a program reference).
  std::optional<CommandedProgramSettings> program;
};

/// Filter settings; defaults are for a navigation-grade IMU on a precision turntable.
struct CalibrationConfig {
  InstallationModel model = InstallationModel::full;     // installation model of the layout [-]
  Observation observe = Observation::velocity_attitude;  // observations used [-]
  Geodetic site;                        // turntable site (the IMU is held there) [rad, rad, m]
  GravityModel gravity;                 // normal gravity unless surveyed [m/s^2]
  double filter_rate_hz = 10.0;         // covariance propagation and update rate [Hz]

  NoiseSettings noise;                  // sensor and observation noise
  PriorSettings prior;                  // prior 1-sigma
  InitialEstimate initial;              // initial estimates
  GateSettings gate;                    // chi-square gate
  PassSettings passes;                  // passes over the data
  NoReferenceSettings no_reference;     // runs without a reference attitude

  // Real-data terms (imu_extra_states.hpp): estimated when turned on (prior.extra, initial.extra).
  ImuExtraTerms extra_terms;            // all off by default (the SPEC layouts) [-]
  // The IMU's lever arm from the table's rotation centre (table_lever_arm.hpp), in b [m]: the
  // zero-velocity observation becomes v_n = C_n_b (omega_nb_b x r). The known value when
  // extra_terms.table_lever_arm is off, the initial estimate when it is on (its prior:
  // prior.extra.table_lever_arm). Zero and off: the SPEC observation v_n = 0.
  Vector3 table_lever_arm = Vector3::Zero();
  std::optional<TurntableGeometry> turntable;  // gimbal-angle reference geometry (units in turntable_geometry.hpp)
  // Open spans (t_begin, t_end), sorted and disjoint, without attitude observations: the
  // neighbourhood of a reference row excluded as a glitch (glitch_detection.hpp) [s].
  std::vector<TimeSpan> attitude_exclusions;
  GlitchConfig glitches;                // range and glitch detection of the data (the pre-scan of runs/glitch_scan.hpp)
  double history_interval = 1.0;        // history record interval [s]
};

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

/// Largest |change| / prior sigma over the SPEC parameters of both triads (a prior sigma of zero
/// counts as not estimated).
double largest_prior_excursion(const ImuParameters& change, const TriadSigma& gyro_prior, const TriadSigma& accel_prior);

/// Replays the run. `reference` is required for velocity_attitude and provides the initial
/// attitude in both modes. `on_history` (optional) receives records every history_interval.
/// Throws std::invalid_argument on unusable data (too few samples, reference not covering the
/// run) and FilterDivergence when the covariance loses positive definiteness or when the
/// innovations of the last pass are inconsistent with it (mean NIS per dof above 10, or an update
/// forced through after a gate lock-out with NIS per dof above kMaxForcedNisPerDof), so that a
/// diverged result is never returned: a CalibrationMisfit whose message and cause name what most
/// likely does not fit (MisfitCause). A lock-out whose forced update would exceed
/// kMaxForcedNisPerDof (a jump in the data) reinitialises the navigation states from the reference
/// at the first epoch where the table is still (Replay::gated_update), listed in
/// CalibrationResult::navigation_resets; without a reference attitude at the epoch it is forced.
CalibrationResult calibrate(const CalibrationConfig& config, ImuSource& imu, ReferenceSource& reference,
                            const std::function<void(const HistoryRecord&)>& on_history = nullptr);

/// Prior covariance of a layout from the config (diagonal; optional groups: StateGroup::prior_sigma).
Eigen::MatrixXd prior_covariance(const StateLayout& layout, const CalibrationConfig& config);

/// The state layout calibrate() uses for `config`: StateLayout(config.model) with the optional
/// groups the config turns on appended (none by default: the SPEC layouts).
StateLayout calibration_layout(const CalibrationConfig& config);

/// 1-sigma of an optional state group of a result (SI, in the group's state order; the estimate
/// is CalibrationResult::state_estimate's segment). Throws std::invalid_argument if the result has
/// no such group.
Eigen::VectorXd group_sigma(const CalibrationResult& result, const std::string& name);

}  // namespace sinscal
