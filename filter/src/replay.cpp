#include "sinscal/filter/replay.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "sinscal/filter/commanded_transition.hpp"
#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/table_lever_arm.hpp"
#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

namespace {
// The turning test of an epoch: |omega_nb_b| of its last sample above this many sigma of one
// sample's gyro noise (or kTurningRate): a 3-axis norm of white noise passes 5 sigma with odds 1e-5.
constexpr double kTurningNoiseSigma = 5.0;

// The floor of the gravity-magnitude observation's 1-sigma: a hand-placed IMU is not perfectly still
// (the multi-position fit's position_floor, multi_position_fit.hpp). 0.1 mg [m/s^2].
constexpr double kGravityMagnitudeFloor = 1e-4 * 9.80665;
}  // namespace

Eigen::VectorXd project_on_model(const TriadStateBlock& block, const TriadErrors& errors) {
  const TriadParamVector p = pack(errors);
  return block.J_param_state.colPivHouseholderQr().solve(p);
}

// ---- ClosedLoopEstimate ----

ClosedLoopEstimate::ClosedLoopEstimate(const StateLayout& layout, const CalibrationConfig& config)
    : layout_(&layout),
      extra_initial_(config.initial.extra),
      known_table_lever_arm_(config.table_lever_arm),
      table_arm_group_(layout.find_group(kTableLeverArmGroup)),
      has_extra_(has_imu_extra_groups(layout)),
      has_temperature_(has_temperature_groups(layout)),
      state_(Eigen::VectorXd::Zero(layout.size())) {
  const TriadStateBlock& gb = layout.gyro();
  const TriadStateBlock& ab = layout.accelerometer();
  state_.segment(gb.offset, gb.size) = project_on_model(gb, config.initial.gyro);
  state_.segment(ab.offset, ab.size) = project_on_model(ab, config.initial.accel);
  for (const StateGroup& group : layout.groups()) state_.segment(group.offset, group.size) = group.initial;
  refresh();
}

Vector3 ClosedLoopEstimate::table_lever_arm() const {
  if (table_arm_group_ == nullptr) return known_table_lever_arm_;
  return state_.segment<3>(table_arm_group_->offset);
}

void ClosedLoopEstimate::feed_back(const Eigen::VectorXd& x) {
  state_.head<NavIdx::size>() = x.head<NavIdx::size>();
  const int p0 = layout_->parameter_offset();
  const int np = layout_->parameter_size();
  state_.segment(p0, np) -= x.segment(p0, np);
  refresh();
}

void ClosedLoopEstimate::refresh() {
  const auto errors = [&](const TriadStateBlock& block) {
    const TriadParamVector p = block.J_param_state * state_.segment(block.offset, block.size);
    return unpack(p);
  };
  gyro_ = errors(layout_->gyro());
  accelerometer_ = errors(layout_->accelerometer());
  extra_ = has_extra_ ? imu_extra_from_state(*layout_, state_, extra_initial_) : extra_initial_;
  if (has_temperature_) temperature_ = temperature_coefficients_from_state(*layout_, state_);
}

// ---- Replay ----

ErrorDynamics interval_dynamics(const StateLayout& layout, const ReplayInterval& interval,
                                const ClosedLoopEstimate& estimate) {
  const ErrorModelPoint& point = interval.point;
  // With a temperature: linearised at the triads' errors at the sample's temperature
  // (temperature_states.hpp). One F returned (named return value: no copy of its 6 x 64 block).
  TriadErrors gyro_at_temperature;
  TriadErrors accelerometer_at_temperature;
  const TriadErrors* gyro = &estimate.gyro();
  const TriadErrors* accelerometer = &estimate.accelerometer();
  if (interval.temperature_offset) {
    gyro_at_temperature = estimate.gyro_at(*interval.temperature_offset);
    accelerometer_at_temperature = estimate.accelerometer_at(*interval.temperature_offset);
    gyro = &gyro_at_temperature;
    accelerometer = &accelerometer_at_temperature;
  }
  ErrorDynamics F = error_dynamics(layout, point, *gyro, *accelerometer);
  if (interval.compensated) {
    add_imu_extra_columns(layout, point.C_n_b,
                          imu_extra_jacobian(*gyro, *accelerometer, estimate.extra(), *interval.compensated, point.dt), F);
  }
  if (interval.temperature_offset) add_temperature_columns(layout, *interval.temperature_offset, F);
  return F;
}

Replay::Replay(const CalibrationConfig& config, const FilterModel& model, bool constrained_attitude_reset,
               const CommandedProgramSettings* program)
    : config_(config),
      model_(model),
      layout_(model.replay_layout),
      table_arm_group_(layout_.find_group(kTableLeverArmGroup)),
      constrained_attitude_reset_(constrained_attitude_reset),
      common_basis_(layout_),
      common_directions_(constrained_attitude_reset
                             ? common_basis_.at(Matrix3::Identity(), ImuParameters{})
                             : CouplingSubspace{}),
      estimate_(layout_, config),
      kf_(layout_.size()),
      transition_(layout_.parameter_size()),
      epoch_B_(NavParamMatrix::Zero(NavIdx::size, layout_.parameter_size())),
      velocity_gate_(config.gate.probability, config.gate.max_consecutive_rejections),
      attitude_gate_(config.gate.probability, config.gate.max_consecutive_rejections) {
  observations_.reserve(2);
  if (config.self_alignment.gravity_magnitude_at_rest) {
    const CouplingSubspace common = common_basis_.at(Matrix3::Identity(), ImuParameters{});
    if (common.representable) {
      const TriadStateBlock& block = layout_.accelerometer();
      common_accel_ = Eigen::MatrixXd::Zero(layout_.size(), 3);
      common_accel_.middleRows(block.offset, block.size) = common.directions.middleRows(block.offset, block.size);
    }
  }
  if (program != nullptr) {
    program_ = program;
    clone_group_ = model.program_clone();
    if (clone_group_ == nullptr) {
      throw std::invalid_argument(std::string("a program reference needs the state group ") + kProgramCloneGroup);
    }
  }
}

void Replay::clone_attitude(const Matrix3& C_n_b) {
  if (clone_group_ == nullptr) return;
  Eigen::MatrixXd P = kf_.P();
  const int c = clone_group_->offset;
  P.middleRows<3>(c) = P.middleRows<3>(NavIdx::att);
  P.middleCols<3>(c) = P.middleCols<3>(NavIdx::att);
  const double jitter_var = clone_jitter_variance(P.block<3, 3>(NavIdx::att, NavIdx::att).diagonal().maxCoeff());
  P.block<3, 3>(c, c) = P.block<3, 3>(NavIdx::att, NavIdx::att) + Matrix3::Identity() * jitter_var;
  kf_.set_covariance(P);
  estimate_.reset_group(*clone_group_);
  C_n_b_clone_ = C_n_b;
  clone_transition_ = next_transition_;
  clone_valid_ = true;
}

void Replay::begin_pass(int pass, const Eigen::MatrixXd& P_start) {
  pass_ = pass;
  kf_.set_covariance(P_start);
  kf_.reset_state();
  transition_.reset();
  Qd_nav_.setZero();
  since_update_ = 0.0;
  epoch_force_ = rest_force_ = ForceSums{};
  gravity_updates_ = 0;
  gravity_nis_ = 0.0;
  velocity_gate_.reset();
  attitude_gate_.reset();
  samples_ = 0;
  epochs_ = 0;
  skipped_moving_ = 0;
  nis_turning_ = nis_still_ = nis_after_motion_ = 0.0;
  count_turning_ = count_still_ = count_after_motion_ = 0;
  last_motion_t_ = -std::numeric_limits<double>::infinity();
  max_attitude_correction_ = 0.0;
  reinitialisation_.reset();
  resets_.clear();
  held_nis_ = held_streak_nis_ = 0.0;
  held_while_turning_ = false;
  innovation_totals_ = InnovationTotals{};
  estimate_.clear_correction();
  next_transition_ = 0;
  clone_valid_ = false;
  epoch_at_rest_ = false;
  pass_start_ = estimate_.state();
  excursion_ = Eigen::VectorXd::Zero(layout_.size());
}

bool Replay::step(const ReplayInterval& interval) {
  const ErrorModelPoint& point = interval.point;
  const double dt = point.dt;
  ++samples_;
  transition_.add_step(interval_dynamics(layout_, interval, estimate_), dt);
  // Isotropic sensor noise (the default): Q_c = diag(q_g I, q_a I) whatever the attitude, so Qd is
  // Q_c times the interval instead of a sum of C diag(q) C^T dt over the samples.
  if (!model_.isotropic_noise) Qd_nav_.noalias() += nav_process_noise(point.C_n_b, model_.noise) * dt;
  since_update_ += dt;
  if (config_.self_alignment.gravity_magnitude_at_rest) {
    const Vector3 f = point.dv_meas / dt;
    epoch_force_.f += f;
    epoch_force_.ff += f * f.transpose();
    epoch_force_.dv += point.dv_meas;
    epoch_force_.dt += dt;
    ++epoch_force_.n;
  }
  if (!model_.epoch_due(since_update_, dt)) return false;

  // ---- filter epoch ----
  if (model_.isotropic_noise) Qd_nav_ = nav_process_noise(Matrix3::Identity(), model_.noise) * since_update_;
  epoch_A_ = transition_.A();
  epoch_B_ = transition_.B();
  kf_.predict(epoch_A_, epoch_B_, Qd_nav_, model_.q_param_rate.tail(layout_.parameter_size()) * since_update_);
  transition_.reset();
  Qd_nav_.setZero();
  since_update_ = 0.0;
  last_ = interval;
  return true;
}

void Replay::observe(const EpochMeasurements& m) {
  observations_.clear();
  C_n_b_estimate_ = m.C_n_b_estimate;
  const ErrorModelPoint& point = last_.point;
  const Vector3 omega_nb_b = last_.dtheta_b / point.dt - point.C_n_b.transpose() * point.earth.omega_ie_n;
  const Vector3 arm = estimate_.table_lever_arm();
  const bool table_arm = table_arm_group_ != nullptr || !arm.isZero(0.0);
  // A gyro's noise over one sample, 5 sigma (ARW / sqrt(dt)), raises the threshold where it exceeds
  // kTurningRate: a MEMS gyro's sample (1.5 deg/sqrt(h) at 100 Hz: 0.25 deg/s) is not a turn.
  // Tactical grade at 100 Hz (0.1 deg/sqrt(h): 5 sigma = 0.08 deg/s) and better keep kTurningRate.
  const double turning_rate = std::max(kTurningRate, kTurningNoiseSigma * config_.noise.gyro_arw.maxCoeff() / std::sqrt(point.dt));
  const bool turning = omega_nb_b.norm() > turning_rate;
  if (!m.at_rest || turning) last_motion_t_ = last_.t;
  epoch_at_rest_ = m.at_rest;
  if (clone_group_ != nullptr && m.at_rest) observe_program(m, turning);
  if (config_.self_alignment.gravity_magnitude_at_rest) {
    if (m.at_rest && !turning) {
      rest_force_.add(epoch_force_);
    } else {
      observe_rest_gravity();
    }
    epoch_force_ = ForceSums{};
  }
  if (!m.at_rest) {
    ++skipped_moving_;
  } else {
    // With a table lever arm the IMU point moves on the table (table_lever_arm.hpp): the
    // observation at the middle of the epoch's sample, where the sample's mean rate (the
    // compensated increment / dt) is the rate to O(dt^2) and exactly for a rate linear in the
    // sample (a ramp, also when it starts or ends at the sample's edge, where a rate at the
    // sample's end extrapolated from its neighbours is off by ~omega_dot dt / 8, 2e-4 m/s for
    // 60 deg/s^2 and 0.15 m at 100 Hz). v_nav there: the mean of the sample's end velocities
    // (error dt^2 / 8 |v''| ~ 1e-6 m/s); the navigation error dv changes by < 1e-6 m/s in half a sample.
    observations_.push_back(table_arm ? table_zero_velocity_observation(last_.v_mid_n, point.C_n_b, omega_nb_b, arm,
                                                                        table_arm_group_,
                                                                        model_.velocity_noise)
                                      : zero_velocity_observation(point.v_n, model_.velocity_noise));
    if (m.zero_residuals) observations_.back().residual.setZero();
    const UpdateResult update = gated_update(observations_.back(), velocity_gate_, true, m, turning);
    (turning ? nis_turning_ : nis_still_) += update.nis / 3.0;
    ++(turning ? count_turning_ : count_still_);
    if (!turning && last_.t - last_motion_t_ <= kAfterMotionWindow) {
      nis_after_motion_ += update.nis / 3.0;
      ++count_after_motion_;
    }
  }
  // After a reinitialisation the estimate's attitude is the reference's: nothing left to observe.
  if (model_.observe == Observation::velocity_attitude && !reinitialisation_ && !m.attitude_excluded) {
    observations_.push_back(reference_attitude_observation(m.C_n_b_reference.value_or(m.C_n_b_estimate),
                                                           m.C_n_b_estimate, model_.attitude_noise));
    if (m.zero_residuals) observations_.back().residual.setZero();
    gated_update(observations_.back(), attitude_gate_, false, m, turning);
  }
}

void Replay::observe_rest_gravity() {
  const ForceSums rest = rest_force_;
  rest_force_ = ForceSums{};
  if (rest.n < 2 || !(rest.dt > 0.0)) return;
  const TriadErrors& accel = estimate_.accelerometer();
  const Vector3 f_mean = rest.dv / rest.dt;  // each sample over its own interval
  const Vector3 f_b = compensate(accel, f_mean);
  const Vector3 u = f_b.normalized();
  const double g = last_.point.earth.g_n.norm();
  // The mean's noise along the measured force: the samples' own scatter (sample covariance) over
  // n, through the compensation's matrix; plus the floor for a hand-held rest.
  const double count = static_cast<double>(rest.n);
  const Vector3 mean = rest.f / count;
  const Matrix3 scatter = (rest.ff - count * mean * mean.transpose()) / (count - 1.0);
  const TriadJacobian J_comp = compensation_jacobian(accel, f_mean, 1.0);
  const Matrix3 M = -J_comp.leftCols<3>();  // d f_b / d f_meas = (I + dC)(I + K)^-1
  const double var_mean = std::max(0.0, double(u.transpose() * M * scatter * M.transpose() * u)) / count;
  const double sigma2 = var_mean + kGravityMagnitudeFloor * kGravityMagnitudeFloor;
  // r = |f_b(p_est)| - g = d|f_b|/dp (p_est - p_true) (estimate minus truth, as every error state).
  const TriadStateBlock& block = layout_.accelerometer();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(1, layout_.size());
  H.block(0, block.offset, 1, block.size) = u.transpose() * J_comp * block.J_param_state;
  // |f_b| is exactly invariant to a rotation of the body frame, but the additive installation
  // model turns dC into dC + [zeta x] and leaves u^T [zeta x] z = -u^T [zeta x] dC f_b / |f_b| to
  // second order, about 1 mg for the 0.05 rad prior of the common misalignment that no data
  // without a reference reduce. H is projected so that H N = 0 on the common-rotation directions
  // N of the accelerometer's states (N_a; H' = H - (H N_a) (N_a^T N_a)^-1 N_a^T).
  // With the constrained reset at the estimates (feed_back) N_a is the exact rotation's at the
  // estimate too: the additive one is not null there and projecting along it made H see the
  // exact direction (imu_tk's xsens session: |f| - g 0.186 mg instead of 0.163).
  if (common_accel_.cols() > 0) {
    Eigen::MatrixXd N_a = common_accel_;
    if (constrained_attitude_reset_ && common_directions_.representable) {
      const CouplingSubspace at =
          common_basis_.at(Matrix3::Identity(), ImuParameters{estimate_.gyro(), estimate_.accelerometer()});
      if (at.representable) N_a.middleRows(block.offset, block.size) = at.directions.middleRows(block.offset, block.size);
    }
    const Eigen::MatrixXd HN = H * N_a;
    H -= HN * (N_a.transpose() * N_a).ldlt().solve(N_a.transpose());
  }
  Eigen::VectorXd r(1);
  r(0) = f_b.norm() - g;
  const UpdateResult update = kf_.update(H, r, Eigen::MatrixXd::Constant(1, 1, sigma2), 0.0);
  ++gravity_updates_;
  gravity_nis_ += update.nis;
}

void Replay::observe_program(const EpochMeasurements& m, bool turning) {
  const CommandedProgramSettings& program = *program_;
  constexpr double kTimeRoundOff = 1e-9;  // [s]
  while (next_transition_ < program.transitions.size() &&
         program.transitions[next_transition_].t_after <= last_.t + kTimeRoundOff) {
    const CommandedTransition& transition = program.transitions[next_transition_];
    // The clone must come from the rest this transition starts at (taken after the previous one).
    if (clone_valid_ && clone_transition_ == next_transition_) {
      observations_.push_back(commanded_rotation_observation(transition, C_n_b_clone_, m.C_n_b_estimate, *clone_group_,
                                                             program.angle_sigma, program.axis_sigma));
      if (m.zero_residuals) observations_.back().residual.setZero();
      gated_update(observations_.back(), attitude_gate_, false, m, turning);
    }
    ++next_transition_;
  }
}

UpdateResult Replay::gated_update(const Observation3& o, Gate& gate, bool velocity, const EpochMeasurements& m,
                                  bool turning) {
  const auto count = [this, velocity](const UpdateResult& update) {
    ++(velocity ? innovation_totals_.velocity : innovation_totals_.attitude);
    (velocity ? innovation_totals_.velocity_nis : innovation_totals_.attitude_nis) += update.nis;
  };
  if (!gate.locked_out() || !m.C_n_b_reference) {
    const UpdateResult update = apply_observation(kf_, o, gate.threshold());
    gate.record(update);
    count(update);
    return update;
  }
  // The update would be forced through: applied only if it is no jump.
  const UpdateResult update = apply_observation(kf_, o, 3.0 * kMaxForcedNisPerDof);
  gate.record(update);
  count(update);
  if (update.accepted) {
    // The streak ended in an update: what was held while the table turned was no jump (it went
    // away at rest, e.g. an unmodelled table lever arm) but an inconsistency, counted as forced.
    held_nis_ = std::max(held_nis_, held_streak_nis_);
    held_streak_nis_ = 0.0;
  } else if (turning) {
    // A reset puts the solution at rest on the reference: held until the table is still.
    held_streak_nis_ = std::max(held_streak_nis_, update.nis / 3.0);
    held_while_turning_ = true;
  } else {
    reinitialise(*m.C_n_b_reference, update.nis / 3.0, velocity);
  }
  return update;
}

void Replay::reinitialise(const Matrix3& C_n_b_reference, double nis_per_dof, bool velocity) {
  Eigen::MatrixXd P = kf_.P();
  P.topRows<NavIdx::size>().setZero();
  P.leftCols<NavIdx::size>().setZero();
  P.topLeftCorner<NavIdx::size, NavIdx::size>() = model_.prior.topLeftCorner<NavIdx::size, NavIdx::size>();
  kf_.set_covariance(P);
  kf_.reset_state();
  // The rejections were of the lost solution: both gates start afresh.
  velocity_gate_.end_streak();
  attitude_gate_.end_streak();
  held_streak_nis_ = 0.0;
  reinitialisation_ = C_n_b_reference;
  NavigationReset reset;
  reset.index = samples_;  // the epoch's sample (the first sample, index 0, starts the pass)
  reset.t = last_.t;
  reset.nis_per_dof = nis_per_dof;
  reset.pass = pass_;
  reset.velocity = velocity;
  resets_.push_back(reset);
}

std::optional<Matrix3> Replay::take_reinitialisation() {
  std::optional<Matrix3> taken = reinitialisation_;
  reinitialisation_.reset();
  return taken;
}

Vector6 Replay::feed_back() {
  const Eigen::VectorXd& x = kf_.x();
  const Vector6 nav = x.head<NavIdx::size>();
  const Vector3 phi = nav.head<3>();
  max_attitude_correction_ = std::max(max_attitude_correction_, phi.cwiseAbs().maxCoeff());
  // The attitude rows and columns of P follow the correction C_n_b <- exp([phi x]) C_n_b: the
  // error-state reset (SelfAlignmentAtRest::rotate_covariance_with_correction), constrained to the
  // additive null direction (a layout that holds only that one, e.g. --model misalignment).
  const auto additive_reset = [&]() {
    const Eigen::MatrixXd G_att = observability_constrained_reset(common_directions_, C_n_b_estimate_, phi);
    Eigen::MatrixXd P = kf_.P();
    P.middleRows<3>(NavIdx::att) = G_att * P;
    P.middleCols<3>(NavIdx::att) = P * G_att.transpose();
    kf_.set_covariance(P);
  };
  if (constrained_attitude_reset_ && common_directions_.representable) {
    // P follows the attitude's and the parameters' correction: the reset constrained to the null
    // direction at the estimates before and after (the exact body rotation at each).
    const CouplingSubspace before =
        common_basis_.at(C_n_b_estimate_, ImuParameters{estimate_.gyro(), estimate_.accelerometer()});
    if (!before.representable) additive_reset();
    estimate_.feed_back(x);
    if (before.representable) {
      const CouplingSubspace after = common_basis_.at(exp_so3(phi) * C_n_b_estimate_,
                                                       ImuParameters{estimate_.gyro(), estimate_.accelerometer()});
      kf_.set_covariance(constrained_reset_covariance(before, after, phi, kf_.P()));
    }
  } else {
    if (constrained_attitude_reset_) additive_reset();
    estimate_.feed_back(x);
  }
  kf_.reset_state();
  if (clone_group_ != nullptr && epoch_at_rest_) clone_attitude(exp_so3(phi) * C_n_b_estimate_);
  excursion_ = excursion_.cwiseMax((estimate_.state() - pass_start_).cwiseAbs());
  ++epochs_;
  return nav;
}

void Replay::check_health(bool end_of_pass) const {
  if (end_of_pass) {
    kf_.require_healthy("end of pass " + std::to_string(pass_));
  } else if (epochs_ % 256 == 0) {
    kf_.require_healthy("pass " + std::to_string(pass_) + " at t = " + std::to_string(last_.t));
  }
}

double Replay::max_forced_nis() const {
  return std::max({velocity_gate_.max_forced_nis(), attitude_gate_.max_forced_nis(), held_nis_,
                   held_streak_nis_});
}

namespace {

// The gate's counts and mean NIS of one observation channel.
ChannelStatistics channel_statistics(const Gate& gate) {
  return {gate.accepted(), gate.rejected(), gate.forced(), gate.nis_mean()};
}

}  // namespace

PassSummary Replay::end_pass(const Eigen::VectorXd& previous) const {
  PassSummary summary;
  summary.pass = pass_;
  summary.samples = samples_;
  static_cast<ChannelStatistics&>(summary.velocity) = channel_statistics(velocity_gate_);
  summary.attitude = channel_statistics(attitude_gate_);
  summary.velocity.skipped_moving = skipped_moving_;
  summary.velocity.nis_turning = count_turning_ ? nis_turning_ / static_cast<double>(count_turning_) : 0.0;
  summary.velocity.turning_epochs = count_turning_;
  summary.velocity.nis_still = count_still_ ? nis_still_ / static_cast<double>(count_still_) : 0.0;
  summary.velocity.still_epochs = count_still_;
  summary.velocity.nis_after_motion =
      count_after_motion_ ? nis_after_motion_ / static_cast<double>(count_after_motion_) : 0.0;
  const int np = layout_.parameter_size();
  const Eigen::VectorXd sigma = kf_.P().diagonal().tail(np).cwiseSqrt();
  const Eigen::VectorXd change = estimate_.parameters() - previous;
  summary.max_change_sigma = change.cwiseAbs().cwiseQuotient(sigma).maxCoeff();
  // Linearisation check: the error model is first order in the parameter and attitude errors,
  // so a pass whose estimates strayed dx from its linearisation point (the largest excursion
  // during the pass, not only the net change: a wide prior lets noisy early data swing poorly
  // observed parameters far and back) carries errors of order dx^2 in the dimensionless
  // parameters (scale factors, installation angles) and in the attitude.
  double largest_dimensionless_change = max_attitude_correction_;
  double smallest_dimensionless_sigma = std::numeric_limits<double>::infinity();
  for (const TriadStateBlock* block : {&layout_.gyro(), &layout_.accelerometer()}) {
    for (int c = 0; c < block->size; ++c) {
      if (block->J_param_state.col(c).segment<3>(TriadParam::bias).cwiseAbs().maxCoeff() > 0.0) continue;
      const int k = block->offset + c;
      largest_dimensionless_change = std::max(largest_dimensionless_change, excursion_(k));
      smallest_dimensionless_sigma = std::min(smallest_dimensionless_sigma, std::sqrt(kf_.P()(k, k)));
    }
  }
  summary.nonlinearity_sigma =
      largest_dimensionless_change * largest_dimensionless_change / smallest_dimensionless_sigma;
  return summary;
}

Matrix3 attitude_reset_jacobian(const Vector3& phi_hat) {
  // C_true = exp([(phi_hat + e) x]) C_n_b, C_new = exp([phi_hat x]) C_n_b, and exp(phi + d) ~
  // exp(J_l(phi) d) exp(phi) with J_l(phi) = J_r(-phi) (Sola, Deray & Atchuthan 2018, "A micro Lie
  // theory", the SO(3) Jacobians): the error after the correction, log(C_true C_new^T), is J_l(phi_hat) e.
  return right_jacobian_so3(-phi_hat);
}

Eigen::MatrixXd observability_constrained_reset(const CouplingSubspace& directions, const Matrix3& C_n_b,
                                                const Vector3& phi_hat) {
  const Eigen::Index n = directions.directions.rows();
  Eigen::MatrixXd G_att = Eigen::MatrixXd::Zero(3, n);
  G_att.middleCols<3>(NavIdx::att) = attitude_reset_jacobian(phi_hat);
  if (!directions.representable) return G_att;
  // N at C_n_b: column k has C_n_b e_k in the attitude rows (common_misalignment_directions); N+
  // differs from N only there, by the corrected attitude.
  Eigen::MatrixXd N = directions.directions;
  N.middleRows<3>(NavIdx::att) = C_n_b;
  const Matrix3 N_after_att = exp_so3(phi_hat) * C_n_b;
  // G* = G - (G N - N+) (N^T N)^-1 N^T; G N - N+ is zero outside the attitude rows.
  const Eigen::MatrixXd D_att = G_att * N - N_after_att;
  const Matrix3 NtN = N.transpose() * N;
  G_att -= D_att * NtN.ldlt().solve(N.transpose());
  return G_att;
}

Eigen::MatrixXd observability_constrained_reset(const CouplingSubspace& before, const CouplingSubspace& after,
                                                const Vector3& phi_hat) {
  const Eigen::Index n = before.directions.rows();
  Eigen::MatrixXd G = Eigen::MatrixXd::Identity(n, n);
  G.block<3, 3>(NavIdx::att, NavIdx::att) = attitude_reset_jacobian(phi_hat);
  if (!before.representable || !after.representable) return G;
  // G* = G - (G N - N+) (N^T N)^-1 N^T (Hesch et al. 2014, as above), here with N+ at the new estimate.
  const Eigen::MatrixXd& N = before.directions;
  const Eigen::MatrixXd D = G * N - after.directions;
  const Matrix3 NtN = N.transpose() * N;
  G -= D * NtN.ldlt().solve(N.transpose());
  return G;
}

Eigen::MatrixXd constrained_reset_covariance(const CouplingSubspace& before, const CouplingSubspace& after,
                                             const Vector3& phi_hat, const Eigen::MatrixXd& P) {
  const Matrix3 J = attitude_reset_jacobian(phi_hat);
  // G0 P G0^T: G0 changes only the attitude rows.
  Eigen::MatrixXd out = P;
  out.middleRows<3>(NavIdx::att) = J * P.middleRows<3>(NavIdx::att);
  out.middleCols<3>(NavIdx::att) = out.middleCols<3>(NavIdx::att) * J.transpose();
  if (!before.representable || !after.representable) return out;
  const Eigen::MatrixXd& N = before.directions;
  Eigen::MatrixXd D = N;  // G0 N - N+
  D.middleRows<3>(NavIdx::att) = J * N.middleRows<3>(NavIdx::att);
  D -= after.directions;
  const Matrix3 NtN = N.transpose() * N;
  const Eigen::MatrixXd M = NtN.ldlt().solve(N.transpose());  // 3 x n
  const Eigen::MatrixXd PMt = P * M.transpose();               // n x 3
  Eigen::MatrixXd B = PMt;                                     // G0 P M^T
  B.middleRows<3>(NavIdx::att) = J * PMt.middleRows<3>(NavIdx::att);
  const Matrix3 C = M * PMt;
  const Eigen::MatrixXd DBt = D * B.transpose();
  out -= DBt + DBt.transpose();
  out.noalias() += D * (C * D.transpose());
  return out;
}

// ---- PassControl ----

PassControl::PassControl(const CalibrationConfig& config, const Eigen::MatrixXd& P0, bool tighten_prior)
    : config_(config), P0_(P0), prior_(P0), tighten_prior_(tighten_prior) {}

bool PassControl::finish_pass(const PassSummary& summary, const Eigen::MatrixXd& P) {
  // The next pass starts from this estimate with the prior tightened to passes.prior_inflation
  // times this pass's sigma (never wider than the original prior): a wide prior lets the first
  // seconds of noisy data swing poorly observed parameters far from the estimate, and those
  // excursions are outside the linear range even when the pass starts at the truth. Without
  // tighten_prior every pass starts from P0 (attitude_input.hpp, original_prior_every_pass).
  if (tighten_prior_) {
    prior_ = P0_;
    for (Eigen::Index i = NavIdx::size; i < P0_.rows(); ++i) {
      const double inflated = config_.passes.prior_inflation * std::sqrt(P(i, i));
      prior_(i, i) = std::min(P0_(i, i), inflated * inflated);
    }
  }
  return summary.max_change_sigma <= config_.passes.convergence || summary.nonlinearity_sigma <= config_.passes.convergence;
}

// ---- prior and result ----

Eigen::MatrixXd aligned_prior(const StateLayout& layout, const Eigen::MatrixXd& P_pass, const AlignedAttitude& aligned) {
  // The alignment's error is a function of the parameter errors (no_reference.hpp): its prior
  // block and cross-covariance follow from the parameters' prior of this pass.
  const int n = layout.size();
  const int p0 = layout.parameter_offset();
  const int np = layout.parameter_size();
  const TriadStateBlock& gb = layout.gyro();
  const TriadStateBlock& ab = layout.accelerometer();
  Eigen::MatrixXd J_att_state = Eigen::MatrixXd::Zero(3, n);  // d phi0 / d state
  J_att_state.middleCols(gb.offset, gb.size) = aligned.J_att_param.leftCols<TriadParam::size>() * gb.J_param_state;
  J_att_state.middleCols(ab.offset, ab.size) = aligned.J_att_param.rightCols<TriadParam::size>() * ab.J_param_state;
  const Eigen::MatrixXd J_att_param = J_att_state.rightCols(np);
  Eigen::MatrixXd P_start = P_pass;
  const Eigen::MatrixXd P_pp = P_start.bottomRightCorner(np, np);
  const Eigen::MatrixXd P_att_p = J_att_param * P_pp;
  P_start.block(NavIdx::att, p0, 3, np) = P_att_p;
  P_start.block(p0, NavIdx::att, np, 3) = P_att_p.transpose();
  P_start.block<3, 3>(NavIdx::att, NavIdx::att) =
      P_att_p * J_att_param.transpose() + Matrix3(aligned.noise_sigma_n.cwiseAbs2().asDiagonal());
  return P_start;
}

TriadErrors spec_sigma(const TriadStateBlock& block, const Eigen::MatrixXd& P) {
  const Eigen::MatrixXd P_block = P.block(block.offset, block.offset, block.size, block.size);
  const TriadParamVector var = (block.J_param_state * P_block * block.J_param_state.transpose()).diagonal();
  return unpack(var.cwiseMax(0.0).cwiseSqrt());
}

void assemble_result(const Replay& replay, CalibrationResult& result) {
  const StateLayout& layout = result.layout;
  const ClosedLoopEstimate& estimate = replay.estimate();
  result.covariance = replay.filter().P();
  result.state_estimate = estimate.state();
  result.state_estimate.head<NavIdx::size>().setZero();
  result.extra_estimate = estimate.extra();
  result.table_lever_arm = estimate.table_lever_arm();
  if (const StateGroup* arm = layout.find_group(kTableLeverArmGroup)) {
    result.table_lever_arm_sigma = result.covariance.diagonal().segment<3>(arm->offset).cwiseMax(0.0).cwiseSqrt();
  }
  result.extra_sigma = imu_extra_from_state(layout, result.covariance.diagonal().cwiseMax(0.0).cwiseSqrt(), ImuExtraErrors{});
  result.estimate.gyro = estimate.gyro();
  result.estimate.accelerometer = estimate.accelerometer();
  result.sigma.gyro = spec_sigma(layout.gyro(), result.covariance);
  result.sigma.accelerometer = spec_sigma(layout.accelerometer(), result.covariance);
}

}  // namespace sinscal
