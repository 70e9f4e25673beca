#include "sinscal/filter/calibrator.hpp"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "sinscal/filter/rest_detection.hpp"
#include "sinscal/mechanization/strapdown.hpp"

namespace sinscal {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kArcsec = kPi / 180.0 / 3600.0;          // [rad]
constexpr double kDegPerHour = kPi / 180.0 / 3600.0;      // [rad/s]
constexpr double kMicroG = 9.80665e-6;                    // [m/s^2]
constexpr double kPpm = 1e-6;                             // [-]
constexpr double kDegPerSqrtHour = kPi / 180.0 / 60.0;    // [rad/sqrt(s)]
// Consistency of the pass a result comes from (NIS / dof of a consistent filter ~ 1). The mean of
// the accepted updates: gated ones cannot exceed chi2_3(0.99999) / 3 = 8.6, so a mean above 10
// needs updates forced through after a lock-out with innovations far outside the gate. One
// forced update: 1e4 is an innovation 100 sigma off, a jump in the data (a corrupted record, a
// slipped table), not a transient of the linearisation.
constexpr double kMaxMeanNisPerDof = 10.0;
constexpr double kMaxForcedNisPerDof = 1e4;
// The divergence message points at the table lever arm when the velocity NIS of turning epochs
// exceeds this times that of still epochs (or the consistency limit, whichever is larger): a
// lever-arm velocity |omega x r| is there only while the table turns (measured: 7.7 on the short
// ramped run with r = 0.16 m, where the forced updates corrupt the still epochs too; a jump in the
// data persists into the still epochs, ratio ~1).
constexpr double kLeverArmHintRatio = 3.0;
}  // namespace

CalibrationConfig::CalibrationConfig() {
  noise.gyro_arw = Vector3::Constant(0.001 * kDegPerSqrtHour);
  noise.accel_vrw = Vector3::Constant(5.0 * kMicroG);  // 5 ug/sqrt(Hz) = 5 ug * sqrt(s)
  attitude_noise = 2.0 * kArcsec;
  initial_attitude_sigma = 10.0 * kArcsec;
  gyro_prior = TriadSigma{0.1 * kDegPerHour, 300.0 * kPpm, 300.0 * kArcsec};
  accel_prior = TriadSigma{500.0 * kMicroG, 300.0 * kPpm, 300.0 * kArcsec};
}

StateLayout calibration_layout(const CalibrationConfig& config) {
  StateLayout layout(config.model);
  add_imu_extra_groups(layout, config.extra_terms, config.extra_prior, config.extra_initial);
  if (config.extra_terms.table_lever_arm) {
    add_table_lever_arm_group(layout, config.extra_prior.table_lever_arm, config.table_lever_arm);
  }
  return layout;
}

Eigen::VectorXd group_estimate(const CalibrationResult& result, const std::string& name) {
  const StateGroup* group = result.layout.find_group(name);
  if (group == nullptr) throw std::invalid_argument("no state group " + name + " in the calibration result");
  return result.state_estimate.segment(group->offset, group->size);
}

Eigen::VectorXd group_sigma(const CalibrationResult& result, const std::string& name) {
  const StateGroup* group = result.layout.find_group(name);
  if (group == nullptr) throw std::invalid_argument("no state group " + name + " in the calibration result");
  return result.covariance.diagonal().segment(group->offset, group->size).cwiseMax(0.0).cwiseSqrt();
}

Eigen::MatrixXd prior_covariance(const StateLayout& layout, const CalibrationConfig& config) {
  Eigen::VectorXd sigma = Eigen::VectorXd::Zero(layout.size());
  sigma.segment<3>(NavIdx::att).setConstant(config.initial_attitude_sigma);
  if (config.initial_attitude_sigma_n) sigma.segment<3>(NavIdx::att) = *config.initial_attitude_sigma_n;
  sigma.segment<3>(NavIdx::dv).setConstant(config.initial_velocity_sigma);
  const auto fill = [&](const TriadStateBlock& block, const TriadSigma& prior) {
    // Every state of a block maps onto one kind of SPEC parameter (a column of J_param_state
    // touches only bias, only scale factor or only installation entries).
    for (int c = 0; c < block.size; ++c) {
      const TriadParamVector column = block.J_param_state.col(c);
      double s = prior.installation;
      if (column.segment<3>(TriadParam::bias).cwiseAbs().maxCoeff() > 0.0) s = prior.bias;
      if (column.segment<3>(TriadParam::scale_factor_error).cwiseAbs().maxCoeff() > 0.0) {
        s = prior.scale_factor_error;
      }
      sigma(block.offset + c) = s;
    }
  };
  fill(layout.gyro(), config.gyro_prior);
  fill(layout.accelerometer(), config.accel_prior);
  for (const StateGroup& group : layout.groups()) sigma.segment(group.offset, group.size) = group.prior_sigma;
  return sigma.cwiseProduct(sigma).asDiagonal();
}

namespace {

// The parameter estimate of one triad in state coordinates and as SPEC parameters.
struct TriadEstimate {
  Eigen::VectorXd theta;  // state coordinates
  TriadErrors errors;     // SPEC parameters = unpack(J_param_state * theta)

  void set_from(const TriadStateBlock& block, const TriadErrors& initial) {
    // Least-squares projection of the initial parameters onto the model (exact for the modelled
    // entries; the misalignment model takes the antisymmetric part of dC).
    const TriadParamVector p = pack(initial);
    theta = block.J_param_state.colPivHouseholderQr().solve(p);
    refresh(block);
  }
  void refresh(const TriadStateBlock& block) {
    const TriadParamVector p = block.J_param_state * theta;
    errors = unpack(p);
  }
};

// A number for messages: 12 significant digits, no trailing zeros (5.99, not 5.990000).
std::string number_text(double x) {
  std::ostringstream text;
  text.precision(12);
  text << x;
  return text.str();
}

double chi_square_gate(double probability, int dof) {
  if (probability <= 0.0) return 0.0;
  const boost::math::chi_squared_distribution<double> chi2(dof);
  return boost::math::quantile(chi2, probability);
}

// Reference attitude at time t from a forward-only stream (slerp between the bracketing samples).
class ReferenceInterpolator {
 public:
  explicit ReferenceInterpolator(ReferenceSource& source) : source_(source) {}

  void rewind() {
    source_.rewind();
    have_a_ = source_.next(a_);
    have_b_ = have_a_ && source_.next(b_);
    first_t_ = a_.t;
  }

  /// The time span read so far: the first sample's time, and the last one's (for messages).
  double first_time() const { return first_t_; }
  double last_time() const { return have_b_ ? b_.t : a_.t; }

  // Attitude at t; empty if the reference does not cover t.
  std::optional<Quaternion> at(double t) {
    if (!have_a_) return std::nullopt;
    while (have_b_ && b_.t < t) {
      a_ = b_;
      have_b_ = source_.next(b_);
    }
    if (!have_b_) {
      // Past the last sample: usable only at (within round-off of) the last time stamp.
      if (std::abs(t - a_.t) <= 1e-9 * std::max(1.0, std::abs(t))) return a_.q_n_b;
      return std::nullopt;
    }
    if (t < a_.t) {
      if (std::abs(t - a_.t) <= 1e-9 * std::max(1.0, std::abs(t))) return a_.q_n_b;
      return std::nullopt;
    }
    const double span = b_.t - a_.t;
    const double w = span > 0.0 ? (t - a_.t) / span : 0.0;
    return a_.q_n_b.slerp(w, b_.q_n_b).normalized();
  }

 private:
  ReferenceSource& source_;
  ReferenceSample a_;
  ReferenceSample b_;
  bool have_a_ = false;
  bool have_b_ = false;
  double first_t_ = 0.0;
};

}  // namespace

CalibrationResult calibrate(const CalibrationConfig& config, ImuSource& imu, ReferenceSource& reference,
                            const std::function<void(const HistoryRecord&)>& on_history) {
  if (!(config.filter_rate_hz > 0.0)) throw std::invalid_argument("filter rate must be positive");
  if (config.max_passes < 1) throw std::invalid_argument("at least one pass is needed");

  CalibrationResult result;
  result.layout = calibration_layout(config);
  const StateLayout& layout = result.layout;
  const int n = layout.size();
  const int np = layout.parameter_size();
  const TriadStateBlock& gb = layout.gyro();
  const TriadStateBlock& ab = layout.accelerometer();
  const int g0 = layout.groups_offset();    // first state of the optional groups
  const int ng = layout.groups_size();      // their number of states
  const bool use_attitude = config.observe == Observation::velocity_attitude;

  const Eigen::MatrixXd P0 = prior_covariance(layout, config);
  // Observation matrices H = [0 I 0] at NavIdx::dv (velocity) and NavIdx::att (attitude),
  // velocity_observation_matrix() / attitude_observation_matrix(), applied as selections.
  const Matrix3 R_v = Matrix3::Identity() * (config.velocity_noise * config.velocity_noise);
  const Matrix3 R_a = Matrix3::Identity() * (config.attitude_noise * config.attitude_noise);
  const double gate = chi_square_gate(config.gate_probability, 3);
  const double filter_interval = 1.0 / config.filter_rate_hz;
  // Isotropic sensor noise (the default): Q_c = diag(q_g I, q_a I) whatever the attitude, so Qd
  // is Q_c times the interval instead of a sum of C diag(q) C^T dt over the samples.
  const bool isotropic_noise = is_isotropic(config.noise);

  Eigen::VectorXd q_param_rate = Eigen::VectorXd::Zero(np);  // parameter random-walk PSD
  for (int i = 0; i < 3; ++i) {
    q_param_rate(gb.offset - NavIdx::size + i) = config.gyro_bias_random_walk * config.gyro_bias_random_walk;
    q_param_rate(ab.offset - NavIdx::size + i) = config.accel_bias_random_walk * config.accel_bias_random_walk;
  }

  TriadEstimate gyro;
  TriadEstimate accel;
  gyro.set_from(gb, config.gyro_initial);
  accel.set_from(ab, config.accel_initial);
  // Estimates of the optional groups (closed loop like the triads), in layout order.
  Eigen::VectorXd group_theta = Eigen::VectorXd::Zero(ng);
  for (const StateGroup& group : layout.groups()) group_theta.segment(group.offset - g0, group.size) = group.initial;
  // The real-data terms (imu_extra_errors.hpp) need the neighbouring samples: the replay then
  // reads one sample ahead. Without them the SPEC path below is unchanged.
  // The table lever arm (table_lever_arm.hpp): known (config) or estimated (its group).
  const StateGroup* table_arm_group = layout.find_group(kTableLeverArmGroup);
  const bool table_arm = table_arm_group != nullptr || !config.table_lever_arm.isZero(0.0);
  if (!config.table_lever_arm.allFinite()) throw std::invalid_argument("the table lever arm is not finite");
  const bool extras = has_imu_extra_groups(layout) || config.extra_initial.any();
  Eigen::VectorXd full_state = Eigen::VectorXd::Zero(n);  // scratch: group estimates at their offsets
  const auto current_extra = [&]() {
    full_state.segment(g0, ng) = group_theta;
    return imu_extra_from_state(layout, full_state, config.extra_initial);
  };
  ImuExtraErrors extra = current_extra();

  StrapdownConfig sd_config;
  sd_config.gravity = config.gravity;
  sd_config.position_mode = PositionMode::fixed;
  ReferenceInterpolator ref(reference);
  ErrorStateKalman kf(n);
  TransitionAccumulator transition(np);

  Eigen::MatrixXd pass_prior = P0;
  Eigen::VectorXd previous_theta(np);
  previous_theta << gyro.theta, accel.theta, group_theta;

  double max_forced_nis = 0.0;  // largest NIS / dof of a forced update in the current pass
  for (int pass = 1; pass <= config.max_passes; ++pass) {
    PassSummary summary;
    summary.pass = pass;
    imu.rewind();
    ref.rewind();

    ImuSample sample;
    if (!imu.next(sample)) throw std::invalid_argument("the IMU data hold no samples");
    // The first sample defines the start epoch; its attitude comes from the reference.
    std::optional<AlignedAttitude> aligned;
    if (config.initial_alignment) aligned = config.initial_alignment(gyro.errors, accel.errors);
    const std::optional<Quaternion> q0 = aligned ? std::optional<Quaternion>(aligned->q_n_b) : ref.at(sample.t);
    if (!q0) {
      throw std::invalid_argument("the reference attitude (from t = " + number_text(ref.first_time()) +
                                  " s) does not cover the first IMU sample (t = " + number_text(sample.t) +
                                  " s): expected a reference row at or before the first IMU row");
    }
    NavState nav;
    nav.q_n_b = *q0;
    nav.position = config.site;
    Strapdown strapdown(sd_config, nav);
    double t_prev = sample.t;
    result.t_start = sample.t;

    if (aligned) {
      // The alignment's error is a function of the parameter errors (no_reference.hpp): its prior
      // block and cross-covariance follow from the parameters' prior of this pass.
      Eigen::MatrixXd P_start = pass == 1 ? P0 : pass_prior;
      Eigen::MatrixXd J_att_state = Eigen::MatrixXd::Zero(3, np);  // d phi0 / d (parameter states)
      J_att_state.middleCols(gb.offset - NavIdx::size, gb.size) = aligned->J_att_param.leftCols<TriadParam::size>() * gb.J_param_state;
      J_att_state.middleCols(ab.offset - NavIdx::size, ab.size) = aligned->J_att_param.rightCols<TriadParam::size>() * ab.J_param_state;
      const Eigen::MatrixXd P_pp = P_start.bottomRightCorner(np, np);
      const Eigen::MatrixXd P_att_p = J_att_state * P_pp;
      P_start.block(NavIdx::att, NavIdx::size, 3, np) = P_att_p;
      P_start.block(NavIdx::size, NavIdx::att, np, 3) = P_att_p.transpose();
      P_start.block<3, 3>(NavIdx::att, NavIdx::att) =
          P_att_p * J_att_state.transpose() + Matrix3(aligned->noise_sigma_n.cwiseAbs2().asDiagonal());
      kf.set_covariance(P_start);
    } else {
      kf.set_covariance(pass == 1 ? P0 : pass_prior);
    }
    kf.reset_state();
    transition.reset();
    Matrix6 Qd_nav = Matrix6::Zero();
    double since_update = 0.0;
    double next_history = sample.t;
    double v_nis_sum = 0.0;
    double nis_turning = 0.0;  // sums of the velocity NIS / dof, turning / still (PassSummary)
    double nis_still = 0.0;
    std::size_t count_turning = 0;
    std::size_t count_still = 0;
    double a_nis_sum = 0.0;
    max_forced_nis = 0.0;
    std::size_t updates = 0;
    Vector3 last_phi = Vector3::Zero();
    double max_attitude_correction = 0.0;  // largest |phi| fed back in this pass [rad]
    // Largest distance of each parameter from the pass's starting estimate during the pass.
    Eigen::VectorXd excursion = Eigen::VectorXd::Zero(np);
    const Eigen::VectorXd pass_start_theta = previous_theta;
    std::size_t velocity_streak = 0;       // consecutive rejections
    std::size_t attitude_streak = 0;
    Vector3 last_dv = Vector3::Zero();
    std::size_t rest_hint = 0;             // search position in velocity_rest_intervals

    const auto record_history = [&](double t) {
      if (!on_history) return;
      HistoryRecord h;
      h.pass = pass;
      h.t = t;
      h.estimate = Eigen::VectorXd::Zero(n);
      h.estimate.segment<3>(NavIdx::att) = last_phi;
      h.estimate.segment<3>(NavIdx::dv) = last_dv;
      h.estimate.segment(gb.offset, gb.size) = gyro.theta;
      h.estimate.segment(ab.offset, ab.size) = accel.theta;
      h.estimate.segment(g0, ng) = group_theta;
      h.sigma = kf.P().diagonal().cwiseMax(0.0).cwiseSqrt();
      on_history(h);
    };
    record_history(sample.t);
    next_history += config.history_interval;

    // One-sample look-ahead for the real-data terms: `ahead` is the sample after `sample`.
    ImuSample previous = sample;  // the sample before `sample` (the start epoch's at first)
    ImuSample ahead;
    bool have_ahead = extras && imu.next(ahead);
    const auto next_sample = [&](ImuSample& out) {
      if (!extras) return imu.next(out);
      if (!have_ahead) return false;
      previous = out;
      out = ahead;
      have_ahead = imu.next(ahead);
      return true;
    };
    while (next_sample(sample)) {
      const double dt = sample.t - t_prev;
      if (!(dt > 0.0)) throw std::invalid_argument("IMU time stamps are not increasing");
      ++summary.samples;
      Vector3 dtheta_b;
      Vector3 dv_b;
      CompensatedSample compensated;
      if (extras) {
        SampleWindow window;
        window.dtheta = sample.dtheta;
        window.dv = sample.dv;
        window.dt = dt;
        // Central differences about this sample; one-sided at the end of the data.
        window.dtheta_prev = previous.dtheta;
        window.dv_prev = previous.dv;
        window.dtheta_next = have_ahead ? ahead.dtheta : sample.dtheta;
        window.dv_next = have_ahead ? ahead.dv : sample.dv;
        window.span = dt + (have_ahead ? ahead.t - sample.t : 0.0);
        compensated = compensate_sample(gyro.errors, accel.errors, extra, window);
        dtheta_b = compensated.dtheta_b;
        dv_b = compensated.dv_b;
      } else {
        dtheta_b = compensate_increment(gyro.errors, sample.dtheta, dt);
        dv_b = compensate_increment(accel.errors, sample.dv, dt);
      }
      const Matrix3 C_prev = strapdown.state().q_n_b.toRotationMatrix();
      const Vector3 v_prev = strapdown.state().v_n;
      strapdown.step(dtheta_b, dv_b, dt);
      const NavState& s = strapdown.state();

      ErrorModelPoint point;
      // Mid-interval attitude: C_prev exp(dtheta/2) to second order.
      point.C_n_b = C_prev * exp_so3(0.5 * dtheta_b);
      point.f_ib_n = strapdown.f_ib_n();
      point.v_n = s.v_n;
      point.earth = strapdown.earth();
      point.dtheta_meas = sample.dtheta;
      point.dv_meas = sample.dv;
      point.dt = dt;
      if (extras) {
        ErrorDynamics F = error_dynamics(layout, point, gyro.errors, accel.errors);
        add_imu_extra_columns(layout, point.C_n_b, imu_extra_jacobian(accel.errors, extra, compensated, dt), F);
        transition.add_step(F, dt);
      } else {
        transition.add_step(error_dynamics(layout, point, gyro.errors, accel.errors), dt);
      }
      if (!isotropic_noise) Qd_nav.noalias() += nav_process_noise(point.C_n_b, config.noise) * dt;
      since_update += dt;
      t_prev = sample.t;

      if (since_update < filter_interval - 0.5 * dt) continue;

      // ---- filter epoch ----
      if (isotropic_noise) Qd_nav = nav_process_noise(Matrix3::Identity(), config.noise) * since_update;
      kf.predict(transition.A(), transition.B(), Qd_nav, q_param_rate * since_update);
      transition.reset();
      Qd_nav.setZero();
      since_update = 0.0;

      // Gate lock-out guard: after max_consecutive_rejections rejections in a row the
      // observation is applied regardless (counted as forced), so that a transient the linear
      // model did not foresee cannot shut an observation out for the rest of the pass.
      const auto gate_for = [&](std::size_t consecutive) {
        return consecutive >= static_cast<std::size_t>(config.max_consecutive_rejections) ? 0.0 : gate;
      };
      const bool at_rest =
          !config.velocity_rest_intervals || inside_rest(*config.velocity_rest_intervals, sample.t, rest_hint);
      UpdateResult vel;
      const Vector3 omega_nb_b_mean = dtheta_b / dt - point.C_n_b.transpose() * strapdown.earth().omega_ie_n;
      const bool turning = omega_nb_b_mean.norm() > kTurningRate;
      if (at_rest && table_arm) {
        // The IMU point moves on the table (table_lever_arm.hpp): z = v_nav - C_n_b (omega_nb_b x r)
        // at the middle of the epoch's sample, where the sample's mean rate (the compensated
        // increment / dt) is the rate to O(dt^2) and exactly for a rate linear in the sample (a
        // ramp, also when it starts or ends at the sample's edge, where a rate at the sample's end
        // extrapolated from its neighbours is off by ~omega_dot dt / 8, 2e-4 m/s for 60 deg/s^2 and
        // 0.15 m at 100 Hz). v_nav there: the mean of the sample's end velocities (error
        // dt^2 / 8 |v''| ~ 1e-6 m/s); the navigation error dv changes by < 1e-6 m/s in half a sample.
        const Matrix3& C_n_b = point.C_n_b;
        const Vector3& omega_nb_b = omega_nb_b_mean;
        const Vector3 r = table_arm_group ? Vector3(group_theta.segment<3>(table_arm_group->offset - g0))
                                          : config.table_lever_arm;
        const Vector3 z = 0.5 * (v_prev + s.v_n) - table_lever_arm_velocity(C_n_b, omega_nb_b, r);
        if (table_arm_group) {
          // H = [0 I 0 .. -J_v_r at the group].
          vel = kf.update_selected_with_block(NavIdx::dv, table_arm_group->offset,
                                              -table_lever_arm_jacobian(C_n_b, omega_nb_b), z, R_v,
                                              gate_for(velocity_streak));
        } else {
          vel = kf.update_selected(NavIdx::dv, z, R_v, gate_for(velocity_streak));
        }
      } else if (at_rest) {
        vel = kf.update_selected(NavIdx::dv, s.v_n, R_v, gate_for(velocity_streak));
      }
      if (at_rest) {
        (turning ? nis_turning : nis_still) += vel.nis / 3.0;
        ++(turning ? count_turning : count_still);
      }
      if (!at_rest) {
        ++summary.velocity_skipped_moving;
      } else if (vel.accepted) {
        ++summary.velocity_updates;
        v_nis_sum += vel.nis / 3.0;
        if (velocity_streak >= static_cast<std::size_t>(config.max_consecutive_rejections)) {
          ++summary.velocity_forced;
          max_forced_nis = std::max(max_forced_nis, vel.nis / 3.0);
        }
        velocity_streak = 0;
      } else {
        ++summary.velocity_rejected;
        ++velocity_streak;
      }
      if (use_attitude) {
        const std::optional<Quaternion> q_ref = ref.at(sample.t);
        if (!q_ref) {
          throw std::invalid_argument("the reference attitude ends at t = " + number_text(ref.last_time()) +
                                      " s, before the IMU data (filter epoch at t = " + number_text(sample.t) +
                                      " s): expected reference rows up to the last IMU row");
        }
        const Vector3 z = attitude_residual(q_ref->toRotationMatrix(), s.q_n_b.toRotationMatrix());
        const UpdateResult att = kf.update_selected(NavIdx::att, z, R_a, gate_for(attitude_streak));
        if (att.accepted) {
          ++summary.attitude_updates;
          a_nis_sum += att.nis / 3.0;
          if (attitude_streak >= static_cast<std::size_t>(config.max_consecutive_rejections)) {
            ++summary.attitude_forced;
            max_forced_nis = std::max(max_forced_nis, att.nis / 3.0);
          }
          attitude_streak = 0;
        } else {
          ++summary.attitude_rejected;
          ++attitude_streak;
        }
      }

      // Closed loop: feed the estimate back and reset it.
      const Eigen::VectorXd& x = kf.x();
      last_phi = x.segment<3>(NavIdx::att);
      max_attitude_correction = std::max(max_attitude_correction, last_phi.cwiseAbs().maxCoeff());
      last_dv = x.segment<3>(NavIdx::dv);
      strapdown.correct(last_phi, last_dv);
      if (config.rotate_covariance_with_correction) {
        // The attitude rows and columns of P turn with the correction C_n_b <- exp([phi x]) C_n_b
        // (CalibrationConfig::rotate_covariance_with_correction): the direction (C_n_b delta, 0,
        // common installation delta) stays the null space of the model at the new estimate.
        const Matrix3 R = exp_so3(last_phi);
        Eigen::MatrixXd P = kf.P();
        P.middleRows<3>(NavIdx::att) = R * P.middleRows<3>(NavIdx::att);
        P.middleCols<3>(NavIdx::att) = P.middleCols<3>(NavIdx::att) * R.transpose();
        kf.set_covariance(P);
      }
      gyro.theta -= x.segment(gb.offset, gb.size);
      accel.theta -= x.segment(ab.offset, ab.size);
      group_theta -= x.segment(g0, ng);
      if (extras) extra = current_extra();
      gyro.refresh(gb);
      accel.refresh(ab);
      kf.reset_state();
      for (int k = 0; k < gb.size; ++k) {
        excursion(gb.offset - NavIdx::size + k) =
            std::max(excursion(gb.offset - NavIdx::size + k), std::abs(gyro.theta(k) - pass_start_theta(gb.offset - NavIdx::size + k)));
      }
      for (int k = 0; k < ab.size; ++k) {
        excursion(ab.offset - NavIdx::size + k) =
            std::max(excursion(ab.offset - NavIdx::size + k), std::abs(accel.theta(k) - pass_start_theta(ab.offset - NavIdx::size + k)));
      }

      for (int k = 0; k < ng; ++k) {
        const int i = g0 - NavIdx::size + k;
        excursion(i) = std::max(excursion(i), std::abs(group_theta(k) - pass_start_theta(i)));
      }

      if (++updates % 256 == 0) kf.require_healthy("pass " + std::to_string(pass) + " at t = " + std::to_string(sample.t));
      if (sample.t + 1e-9 >= next_history) {
        record_history(sample.t);
        next_history += config.history_interval;
      }
    }
    if (summary.samples < 2) throw std::invalid_argument("the IMU data hold too few samples to calibrate");
    kf.require_healthy("end of pass " + std::to_string(pass));
    result.t_end = t_prev;
    record_history(t_prev);

    summary.velocity_nis_mean = summary.velocity_updates ? v_nis_sum / static_cast<double>(summary.velocity_updates) : 0.0;
    summary.velocity_nis_turning = count_turning ? nis_turning / static_cast<double>(count_turning) : 0.0;
    summary.velocity_nis_still = count_still ? nis_still / static_cast<double>(count_still) : 0.0;
    summary.attitude_nis_mean = summary.attitude_updates ? a_nis_sum / static_cast<double>(summary.attitude_updates) : 0.0;
    Eigen::VectorXd theta(np);
    theta << gyro.theta, accel.theta, group_theta;
    const Eigen::VectorXd sigma = kf.P().diagonal().tail(np).cwiseSqrt();
    const Eigen::VectorXd change = theta - previous_theta;
    summary.max_change_sigma = change.cwiseAbs().cwiseQuotient(sigma).maxCoeff();
    // Linearisation check: the error model is first order in the parameter and attitude errors,
    // so a pass whose estimates strayed dx from its linearisation point (the largest excursion
    // during the pass, not only the net change: a wide prior lets noisy early data swing poorly
    // observed parameters far and back) carries errors of order dx^2 in the dimensionless
    // parameters (scale factors, installation angles) and in the attitude.
    double largest_dimensionless_change = max_attitude_correction;
    double smallest_dimensionless_sigma = std::numeric_limits<double>::infinity();
    for (const TriadStateBlock* block : {&gb, &ab}) {
      for (int c = 0; c < block->size; ++c) {
        if (block->J_param_state.col(c).segment<3>(TriadParam::bias).cwiseAbs().maxCoeff() > 0.0) continue;
        const int k = block->offset - NavIdx::size + c;
        largest_dimensionless_change = std::max(largest_dimensionless_change, excursion(k));
        smallest_dimensionless_sigma = std::min(smallest_dimensionless_sigma, sigma(k));
      }
    }
    summary.nonlinearity_sigma =
        largest_dimensionless_change * largest_dimensionless_change / smallest_dimensionless_sigma;
    previous_theta = theta;
    result.passes.push_back(summary);
    // The next pass starts from this estimate with the prior tightened to pass_prior_inflation
    // times this pass's sigma (never wider than the original prior): a wide prior lets the first
    // seconds of noisy data swing poorly observed parameters far from the estimate, and those
    // excursions are outside the linear range even when the pass starts at the truth.
    pass_prior = P0;
    for (int k = 0; k < np; ++k) {
      const double inflated = config.pass_prior_inflation * sigma(k);
      const int i = NavIdx::size + k;
      pass_prior(i, i) = std::min(P0(i, i), inflated * inflated);
    }
    if (summary.max_change_sigma <= config.pass_convergence || summary.nonlinearity_sigma <= config.pass_convergence) {
      result.converged = true;
      break;
    }
  }

  // The result comes from the last pass: written only if that pass stayed consistent with the data.
  const PassSummary& last = result.passes.back();
  if (last.velocity_nis_mean > kMaxMeanNisPerDof || last.attitude_nis_mean > kMaxMeanNisPerDof ||
      max_forced_nis > kMaxForcedNisPerDof) {
    // The IMU point moving only while the table turns: the signature of a table lever arm.
    std::string lever_arm_hint;
    if (last.velocity_nis_turning > kLeverArmHintRatio * std::max(last.velocity_nis_still, kMaxMeanNisPerDof)) {
      lever_arm_hint = "; the velocity innovations are largest while the table turns (NIS per dof " +
                       number_text(last.velocity_nis_turning) + " turning, " + number_text(last.velocity_nis_still) +
                       " still): the IMU point moves with the table" +
                       (table_arm ? ", more than the table lever arm given explains"
                                  : " - if it is off the table's rotation centre, give its lever arm (config "
                                    "\"table_lever_arm\": {\"value_m\": [x, y, z]}) or estimate it (term table-lever-arm)");
    }
    throw FilterDivergence("pass " + std::to_string(last.pass) +
                           ": the innovations are inconsistent with the covariance (NIS per dof: velocity " +
                           number_text(last.velocity_nis_mean) + ", attitude " + number_text(last.attitude_nis_mean) +
                           ", largest forced update " + number_text(max_forced_nis) +
                           "; expected about 1): a jump in the data or a diverged filter" + lever_arm_hint);
  }

  // Results: estimates, covariance, SPEC-parameter sigma via J_param_state.
  result.covariance = kf.P();
  result.state_estimate = Eigen::VectorXd::Zero(n);
  result.state_estimate.segment(gb.offset, gb.size) = gyro.theta;
  result.state_estimate.segment(ab.offset, ab.size) = accel.theta;
  result.state_estimate.segment(g0, ng) = group_theta;
  result.extra_estimate = current_extra();
  result.table_lever_arm = config.table_lever_arm;
  if (table_arm_group) {
    result.table_lever_arm = group_theta.segment<3>(table_arm_group->offset - g0);
    result.table_lever_arm_sigma =
        result.covariance.diagonal().segment<3>(table_arm_group->offset).cwiseMax(0.0).cwiseSqrt();
  }
  result.extra_sigma = imu_extra_from_state(layout, result.covariance.diagonal().cwiseMax(0.0).cwiseSqrt(), ImuExtraErrors{});
  result.estimate.gyro = gyro.errors;
  result.estimate.accelerometer = accel.errors;
  const auto spec_sigma = [&](const TriadStateBlock& block) {
    const Eigen::MatrixXd P_block = result.covariance.block(block.offset, block.offset, block.size, block.size);
    const TriadParamVector var = (block.J_param_state * P_block * block.J_param_state.transpose()).diagonal();
    return unpack(var.cwiseMax(0.0).cwiseSqrt());
  };
  result.sigma.gyro = spec_sigma(gb);
  result.sigma.accelerometer = spec_sigma(ab);
  return result;
}

}  // namespace sinscal
