// The error-state replay shared by calibrate() (driven by the IMU data through the strapdown
// mechanization) and the observability covariance analysis (driven by the nominal trajectory with
// zero residuals, observability.hpp).
//
// One pass over the data is
//   begin_pass(P_start)                         prior of the pass, state zero
//   per IMU interval: step(interval)            F of the interval (error_dynamics, plus the columns
//                                               of the real-data terms), transition and process
//                                               noise accumulated; true at a filter epoch, after
//                                               the prediction
//   at an epoch:      observe(measurements)     the epoch's observation models (zero velocity,
//                                               zero velocity with a table lever arm, reference
//                                               attitude; observation_models.hpp), each through
//                                               its Gate
//                     feed_back()               closed loop: the estimate absorbs x, x = 0
//   end_pass(previous)                          the PassSummary (NIS, change, linearisation bound)
// The estimate is one vector over the whole layout (ClosedLoopEstimate), addressed through the
// StateLayout blocks. PassControl decides from the summaries whether another pass is needed and
// with which prior.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/commanded_transition.hpp"
#include "sinscal/filter/filter_model.hpp"
#include "sinscal/filter/observation_models.hpp"
#include "sinscal/filter/temperature_states.hpp"

namespace sinscal {

/// The least-squares state coordinates of `errors` in a triad block (exact for the modelled
/// entries; the misalignment model takes the antisymmetric part of dC).
Eigen::VectorXd project_on_model(const TriadStateBlock& block, const TriadErrors& errors);

/// The closed-loop estimate over the whole layout. Navigation entries: the last correction fed
/// back (phi, dv); parameter entries: the current estimate (state coordinates). The triads' SPEC
/// parameters and the real-data terms follow from it.
class ClosedLoopEstimate {
 public:
  ClosedLoopEstimate(const StateLayout& layout, const CalibrationConfig& config);

  const Eigen::VectorXd& state() const { return state_; }
  Eigen::VectorXd parameters() const { return state_.tail(layout_->parameter_size()); }
  const TriadErrors& gyro() const { return gyro_; }
  const TriadErrors& accelerometer() const { return accelerometer_; }
  const ImuExtraErrors& extra() const { return extra_; }
  /// The temperature coefficients (zero without the temperature groups, temperature_states.hpp).
  const TemperatureCoefficients& temperature() const { return temperature_; }
  /// The triads' errors at T - T0 = dT (the estimates themselves without the temperature groups).
  TriadErrors gyro_at(double dT) const { return at_temperature(gyro_, temperature_.gyro, dT); }
  TriadErrors accelerometer_at(double dT) const { return at_temperature(accelerometer_, temperature_.accelerometer, dT); }
  /// The table lever arm in use: the group's estimate, else the config's known value [m].
  Vector3 table_lever_arm() const;

  /// Closed loop: the parameters become estimate - x, the navigation entries x's correction.
  void feed_back(const Eigen::VectorXd& x);
  /// Zeroes the navigation entries (no correction yet: the start of a pass).
  void clear_correction() { state_.head<NavIdx::size>().setZero(); }
  /// A group's estimate back to its initial value (the program's clone when it is taken anew).
  void reset_group(const StateGroup& group) { state_.segment(group.offset, group.size) = group.initial; }

 private:
  void refresh();

  const StateLayout* layout_;
  ImuExtraErrors extra_initial_;
  Vector3 known_table_lever_arm_;
  const StateGroup* table_arm_group_;
  bool has_extra_;        // the layout has real-data term groups (else extra_ is extra_initial_)
  bool has_temperature_;  // the layout has the temperature groups (else temperature_ stays zero)
  Eigen::VectorXd state_;
  TriadErrors gyro_;
  TriadErrors accelerometer_;
  ImuExtraErrors extra_;
  TemperatureCoefficients temperature_;
};

/// One IMU interval as the replay needs it.
struct ReplayInterval {
  ErrorModelPoint point;                // linearisation point (mid-interval attitude, f_ib_n, v_n, raw increments)
  std::optional<CompensatedSample> compensated;  // with the real-data terms: the compensated sample
  Vector3 dtheta_b = Vector3::Zero();   // compensated angle increment [rad]
  Vector3 v_mid_n = Vector3::Zero();    // navigation velocity at mid-interval [m/s]
  // With the temperature groups: T - T0 of the sample [degC]; the sample was compensated with the
  // triads' errors at that temperature (ClosedLoopEstimate::gyro_at, accelerometer_at).
  std::optional<double> temperature_offset;
  double t = 0.0;                       // end of the interval [s]
};

/// The error dynamics of an interval at the estimate: error_dynamics, plus the columns of the
/// real-data terms (add_imu_extra_columns) when the interval carries its compensated sample, and
/// of the temperature coefficients (add_temperature_columns, at the triads' errors at the
/// sample's temperature) when it carries its temperature offset.
ErrorDynamics interval_dynamics(const StateLayout& layout, const ReplayInterval& interval,
                                const ClosedLoopEstimate& estimate);

/// What the data say at a filter epoch.
struct EpochMeasurements {
  bool at_rest = true;                    // the zero-velocity observation applies
  std::optional<Matrix3> C_n_b_reference;  // the reference attitude (velocity_attitude)
  bool attitude_excluded = false;         // no attitude observation (next to a bad reference row)
  Matrix3 C_n_b_estimate = Matrix3::Identity();  // the navigation attitude at the epoch
  bool zero_residuals = false;            // nominal trajectory: every residual zero
};

class Replay {
 public:
  /// `constrained_attitude_reset`: the attitude rows of the covariance reset after each attitude
  /// feedback, constrained to the common-misalignment null direction (observability_constrained_reset;
  /// SelfAlignmentAtRest::rotate_covariance_with_correction).
  /// `program` (optional, CommandedProgram; held by the caller): the commanded motions observed
  /// against a clone of the attitude (the model must hold it: FilterModelOptions::program_angle_sigma).
  /// The replay steps model.replay_layout with the model's prior, noise and epoch rule; `config`
  /// gives the gates, the passes and the self-alignment settings. Both are held by the caller.
  Replay(const CalibrationConfig& config, const FilterModel& model, bool constrained_attitude_reset = false,
         const CommandedProgramSettings* program = nullptr);

  const StateLayout& layout() const { return layout_; }
  ClosedLoopEstimate& estimate() { return estimate_; }
  const ClosedLoopEstimate& estimate() const { return estimate_; }
  const ErrorStateKalman& filter() const { return kf_; }
  /// The transition of the last completed epoch (Phi = [[A, B], [0, I]]) and of the current one so far.
  const Matrix6& epoch_A() const { return epoch_A_; }
  const NavParamMatrix& epoch_B() const { return epoch_B_; }
  const TransitionAccumulator& transition() const { return transition_; }
  /// The observations of the last epoch, in update order.
  const std::vector<Observation3>& observations() const { return observations_; }

  void begin_pass(int pass, const Eigen::MatrixXd& P_start);
  /// With a program (the constructor's): the attitude C_n_b (after its corrections) at a rest
  /// epoch, or at the start of a pass, becomes the clone the next commanded motion is observed
  /// against (commanded_transition.hpp); its error-state rows are the attitude's. feed_back()
  /// takes it at every epoch at rest.
  void clone_attitude(const Matrix3& C_n_b);
  /// Accumulates the interval; at a filter epoch predicts the covariance and returns true.
  bool step(const ReplayInterval& interval);
  /// The epoch's observations through their gates (after step() returned true).
  void observe(const EpochMeasurements& measurements);
  /// The gravity-magnitude observation of the rest that has just ended (config
  /// self_alignment.gravity_magnitude_at_rest): |compensate(accelerometer, f_mean)| - g = H dp +
  /// noise, H = u^T J_comp J_param_state (u the rest's gravity direction in b), the noise of the
  /// mean from the rest's own scatter and kGravityMagnitudeFloor; the rest's sums cleared. No-op
  /// without a pending rest. observe() calls it at the first epoch after a rest; the caller at
  /// the end of a pass (then feed_back()).
  void observe_rest_gravity();
  /// Gravity-magnitude observations of this pass and their mean NIS (1 dof).
  std::size_t gravity_updates() const { return gravity_updates_; }
  double gravity_nis_mean() const { return gravity_updates_ ? gravity_nis_ / static_cast<double>(gravity_updates_) : 0.0; }
  /// Feeds x back into the estimate and resets it; returns x's navigation part (phi, dv).
  Vector6 feed_back();
  /// Throws FilterDivergence (with the pass and time) every 256th epoch and at the end of a pass
  /// if the covariance is unhealthy.
  void check_health(bool end_of_pass) const;
  /// The summary of the pass; `previous` is the parameter estimate at the end of the previous pass.
  PassSummary end_pass(const Eigen::VectorXd& previous) const;
  /// IMU intervals stepped in this pass.
  std::size_t samples() const { return samples_; }
  /// Largest NIS / dof of an update forced through after a lock-out in this pass (or held back
  /// while the table turned, in a streak that did not end in a reinitialisation).
  double max_forced_nis() const;
  /// True if a streak of jumps was held back while the table turned in this pass: innovations
  /// beyond a forced update's limit while turning (an unmodelled table lever arm's signature when
  /// the pass is inconsistent).
  bool held_while_turning() const { return held_while_turning_; }
  /// The attitude the navigation solution restarts from if the last observe() reinitialised the
  /// navigation states (a gate lock-out whose forced update would have been a jump,
  /// kMaxForcedNisPerDof), once; the caller sets the solution to it at rest (velocity zero).
  std::optional<Matrix3> take_reinitialisation();
  /// The reinitialisations of this pass.
  const std::vector<NavigationReset>& resets() const { return resets_; }
  /// Every innovation of this pass so far through either gate, accepted or not, and their NIS sums.
  struct InnovationTotals {
    std::size_t velocity = 0;
    double velocity_nis = 0.0;
    std::size_t attitude = 0;
    double attitude_nis = 0.0;
  };
  const InnovationTotals& innovation_totals() const { return innovation_totals_; }

 private:
  // The observation through its gate; a forced update that would be a jump reinitialises instead
  // (with the reference attitude of `m`, at an epoch where the table is still; otherwise the
  // update is forced as usual).
  UpdateResult gated_update(const Observation3& o, Gate& gate, bool velocity, const EpochMeasurements& m,
                            bool turning);
  // The commanded motions whose next rest starts by this epoch (at rest), against the clone.
  void observe_program(const EpochMeasurements& m, bool turning);
  // Navigation states from the reference at rest: x = 0, the navigation block of P its prior,
  // uncorrelated with the parameters (what the filter knew of them came from the lost solution).
  void reinitialise(const Matrix3& C_n_b_reference, double nis_per_dof, bool velocity);

  const CalibrationConfig& config_;
  const FilterModel& model_;
  const StateLayout& layout_;  // model_.replay_layout
  const StateGroup* table_arm_group_;  // the estimated table lever arm's group, or nullptr
  bool constrained_attitude_reset_;
  // The layout's factorisations for the common-misalignment directions at the estimate.
  CommonMisalignmentBasis common_basis_;
  // The common-misalignment directions of the layout for the constrained covariance reset
  // (constrained_attitude_reset_; empty otherwise).
  CouplingSubspace common_directions_;
  ClosedLoopEstimate estimate_;
  ErrorStateKalman kf_;
  TransitionAccumulator transition_;
  Matrix6 epoch_A_ = Matrix6::Identity();
  NavParamMatrix epoch_B_;
  Matrix6 Qd_nav_ = Matrix6::Zero();
  double since_update_ = 0.0;
  // The raw specific force of the samples since the last epoch and over the current rest (the
  // gravity-magnitude observation): sums of f, f f^T and dt, and the sample count.
  struct ForceSums {
    Vector3 f = Vector3::Zero();
    Matrix3 ff = Matrix3::Zero();
    Vector3 dv = Vector3::Zero();
    double dt = 0.0;
    std::size_t n = 0;
    void add(const ForceSums& o) {
      f += o.f;
      ff += o.ff;
      dv += o.dv;
      dt += o.dt;
      n += o.n;
    }
  };
  // The common-rotation directions (n x 3) restricted to the accelerometer's states, along which
  // the gravity-magnitude observation's H is held at zero (observe_rest_gravity); 0 columns: none.
  Eigen::MatrixXd common_accel_;
  ForceSums epoch_force_;
  ForceSums rest_force_;
  std::size_t gravity_updates_ = 0;
  double gravity_nis_ = 0.0;  // sum of the gravity-magnitude NIS of the pass
  ReplayInterval last_;            // the epoch's interval
  Matrix3 C_n_b_estimate_ = Matrix3::Identity();  // the attitude the epoch's correction is fed back into
  Gate velocity_gate_;
  Gate attitude_gate_;
  std::vector<Observation3> observations_;
  // Pass statistics.
  int pass_ = 0;
  std::size_t samples_ = 0;
  std::size_t epochs_ = 0;
  std::size_t skipped_moving_ = 0;
  double nis_turning_ = 0.0;  // sums of the velocity NIS / dof, turning / still (PassSummary)
  double nis_still_ = 0.0;
  std::size_t count_turning_ = 0;
  std::size_t count_still_ = 0;
  double nis_after_motion_ = 0.0;  // sum of the velocity NIS / dof at still epochs just after motion
  std::size_t count_after_motion_ = 0;
  double last_motion_t_ = 0.0;     // last epoch the table turned or was outside the rest intervals [s]
  double max_attitude_correction_ = 0.0;  // largest |phi| fed back in this pass [rad]
  Eigen::VectorXd pass_start_;             // estimate at the start of the pass (over the layout)
  Eigen::VectorXd excursion_;              // largest |estimate - pass start| per state (parameters)
  std::optional<Matrix3> reinitialisation_;  // pending for the caller (take_reinitialisation)
  double held_streak_nis_ = 0.0;  // largest NIS / dof held back while turning in the current streak
  double held_nis_ = 0.0;         // of the streaks that ended in an update (counted as forced)
  bool held_while_turning_ = false;
  std::vector<NavigationReset> resets_;
  InnovationTotals innovation_totals_;
  // The program's clone (a CommandedProgram's; clone_group_ nullptr otherwise).
  const CommandedProgramSettings* program_ = nullptr;
  const StateGroup* clone_group_ = nullptr;
  Matrix3 C_n_b_clone_ = Matrix3::Identity();
  std::size_t clone_transition_ = 0;  // the next transition when the clone was taken
  bool clone_valid_ = false;
  std::size_t next_transition_ = 0;   // the first transition not yet observed
  bool epoch_at_rest_ = false;        // the last observe()'s epoch was at rest
};

/// How many passes and with which prior (CalibrationConfig::passes: max, convergence,
/// prior_inflation).
class PassControl {
 public:
  /// `tighten_prior` false: every pass starts from P0 (SelfAlignmentAtRest::original_prior_every_pass).
  PassControl(const CalibrationConfig& config, const Eigen::MatrixXd& P0, bool tighten_prior = true);
  /// The prior of the next pass: the first pass P0, then passes.prior_inflation times the last
  /// pass's sigma, capped by P0 (P0 again without tighten_prior).
  const Eigen::MatrixXd& prior() const { return prior_; }
  /// Records a finished pass (its final covariance); true if it met the convergence criterion.
  bool finish_pass(const PassSummary& summary, const Eigen::MatrixXd& P);

 private:
  const CalibrationConfig& config_;
  Eigen::MatrixXd P0_;
  Eigen::MatrixXd prior_;
  bool tighten_prior_ = true;
};

/// The error-state reset of the attitude after the correction phi_hat is fed back (C_n_b <- exp([phi_hat x]) C_n_b,
/// the error phi global: C_true = exp([phi x]) C_n_b): the error after it is G (phi - phi_hat), G = J_l(phi_hat) =
/// I + [phi_hat x] / 2 + O(|phi_hat|^2), the covariance's attitude rows and columns G P G^T (Sola 2017,
/// "Quaternion kinematics for the error-state Kalman filter", sec. 7, global angular errors, the reset; Mueller, Hehn &
/// D'Andrea 2017, "Covariance correction step for Kalman filtering with an attitude", JGCD 40(9)).
Matrix3 attitude_reset_jacobian(const Vector3& phi_hat);

/// The attitude rows (3 x n) of the covariance reset after the correction phi_hat: the reset G =
/// diag(attitude_reset_jacobian(phi_hat), I) changed the least (Frobenius) such that it maps the
/// common-misalignment null direction N at C_n_b onto N at exp([phi_hat x]) C_n_b, G* = G - (G N - N+)
/// (N^T N)^-1 N^T (the observability constraint of Hesch, Kottas, Bowman & Roumeliotis 2014,
/// "Consistency analysis and improvement of vision-aided inertial navigation", IEEE T-RO 30(1), for
/// their transition matrix); G itself if the layout cannot hold that direction. `directions` is
/// common_misalignment_directions(layout, any attitude): only its parameter rows are used (they do
/// not depend on the attitude; the attitude rows are C_n_b's), so a caller computes it once.
Eigen::MatrixXd observability_constrained_reset(const CouplingSubspace& directions, const Matrix3& C_n_b,
                                                const Vector3& phi_hat);

/// The whole reset (n x n) with the null direction at the estimates: G = diag(attitude_reset_jacobian(phi_hat), I)
/// changed the least such that it maps N before the feedback (common_misalignment_directions at the attitude and the
/// sensor errors before it) onto N after it (at exp([phi_hat x]) C_n_b and the corrected errors). At installation
/// errors of 1e-2 rad the null direction is the exact body rotation at the estimate (body_rotation_derivative), not
/// dC + [zeta x]; every feedback moves it with the estimate, and a reset that keeps only the additive one lets the
/// filter "observe" the slip: tactical hand sessions shrank the common misalignment's sigma to 0.11-0.19 of its
/// prior and were NEES 1.43 per dof (the gyro biases 1.5 sigma RMS). G itself if a direction is empty.
Eigen::MatrixXd observability_constrained_reset(const CouplingSubspace& before, const CouplingSubspace& after,
                                                const Vector3& phi_hat);

/// G P G^T of that reset without forming G: G = G0 - D M with G0 = diag(attitude_reset_jacobian(phi_hat), I),
/// D = G0 N - N+ (n x 3) and M = (N^T N)^-1 N^T, so G P G^T = G0 P G0^T - D B^T - B D^T + D C D^T with
/// B = G0 P M^T and C = M P M^T: O(n^2) products of rank 3 and the attitude's 3 rows and columns instead of
/// two dense n x n x n products (the same matrix to round-off).
Eigen::MatrixXd constrained_reset_covariance(const CouplingSubspace& before, const CouplingSubspace& after,
                                             const Vector3& phi_hat, const Eigen::MatrixXd& P);

/// The start covariance of a pass whose initial attitude comes from an alignment
/// (SelfAlignmentAtRest): P_att = J P_param J^T + diag(noise^2), P_att,param = J P_param.
Eigen::MatrixXd aligned_prior(const StateLayout& layout, const Eigen::MatrixXd& P_pass, const AlignedAttitude& aligned);

/// 1-sigma of the 12 SPEC parameters of a triad from a covariance over the layout (J P J^T).
TriadErrors spec_sigma(const TriadStateBlock& block, const Eigen::MatrixXd& P);

/// The result of the last pass (estimates, covariance, SPEC sigma, real-data terms).
void assemble_result(const Replay& replay, CalibrationResult& result);

}  // namespace sinscal
