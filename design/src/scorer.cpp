#include "sinscal/design/scorer.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/kalman.hpp"
#include "sinscal/observability/nominal_linearisation.hpp"

namespace sinscal::design {

namespace {

using Matrix12 = Eigen::Matrix<double, 12, 12>;

// Samples on either side of a kink of a rotation's rate profile that the scorer takes one by one.
constexpr std::size_t kKinkSamples = 3;

// The filter's error dynamics at one IMU interval with the columns of the real-data terms
// (imu_extra_states.hpp) from the nominal raw increments of the interval and its neighbours, the
// linearisation of observability.cpp's covariance analysis (zero sensor errors).
ErrorDynamics dynamics_at(const ScoringModel& model, const ErrorModelPoint& point, const ErrorModelPoint& prev,
                          const ErrorModelPoint& next, double span) {
  const ImuParameters zero;
  ErrorDynamics F = error_dynamics(model.layout, point, zero.gyro, zero.accelerometer);
  if (!has_imu_extra_groups(model.layout)) return F;
  const CompensatedSample compensated =
      compensate_sample(zero.gyro, zero.accelerometer, model.extra, nominal_sample_window(prev, point, next, span));
  add_imu_extra_columns(model.layout, point.C_n_b, imu_extra_jacobian(zero.accelerometer, model.extra, compensated,
                                                                      point.dt), F);
  return F;
}

// The transition and the process noise since the last filter epoch, Phi = [[A, B], [0, I]], and
// Qd = sum Q_c dt as the filter forms it (calibrator.cpp: the noise is added, not propagated).
struct Pending {
  Matrix6 A = Matrix6::Identity();
  NavParamMatrix B;
  Matrix6 Q = Matrix6::Zero();
  double elapsed = 0.0;  // [s]

  explicit Pending(int np) : B(NavParamMatrix::Zero(NavIdx::size, np)) {}
  void then(const Matrix6& A_next, const NavParamMatrix& B_next, const Matrix6& Q_next, double dt) {
    NavParamMatrix B_new = B_next;
    B_new.noalias() += A_next * B;
    B = B_new;
    A = (A_next * A).eval();
    Q += Q_next;
    elapsed += dt;
  }
  void reset() {
    A.setIdentity();
    B.setZero();
    Q.setZero();
    elapsed = 0.0;
  }
};

// The exact transition of a constant F over tau (Van Loan 1978).
void constant_transition(const ErrorDynamics& F, double tau, Matrix6& A, NavParamMatrix& B) {
  Matrix12 M = Matrix12::Zero();
  M.topLeftCorner<6, 6>() = F.F_nn * tau;
  M.topRightCorner<6, 6>() = Matrix6::Identity() * tau;
  const Matrix12 E = M.exp();
  A = E.topLeftCorner<6, 6>();
  const Matrix6 integral = E.topRightCorner<6, 6>();
  B.noalias() = integral * F.F_np;
}

// The recursion state: the filter (SI, as calibrate() runs it) and what is pending since its last epoch.
class Recursion {
 public:
  Recursion(const ScoringModel& model, const TurntableTrajectory& trajectory, const ScoringOptions& options)
      : model_(model),
        trajectory_(trajectory),
        options_(options),
        n_(model.layout.size()),
        np_(model.layout.parameter_size()),
        kf_(n_),
        pending_(np_) {
    const double dt = trajectory.sample_interval();
    const double interval = 1.0 / model.filter_rate_hz;
    // The calibrator's epoch rule: an epoch when the time since the last one reaches
    // interval - dt / 2, i.e. every m samples.
    epoch_samples_ = static_cast<std::size_t>(std::max(1.0, std::ceil(interval / dt - 0.5 - 1e-9)));
    kf_.set_covariance(model.prior_sigma.cwiseProduct(model.prior_sigma).asDiagonal());
    R_v_ = Matrix3::Identity() * (model.velocity_noise * model.velocity_noise);
    R_a_ = Matrix3::Identity() * (model.attitude_noise * model.attitude_noise);
  }

  Prediction run() {
    const std::vector<TurntableSegment>& segments = trajectory_.segments();
    for (std::size_t j = 0; j < segments.size(); ++j) {
      if (segments[j].rotating) {
        rotation(j);
      } else {
        dwell(j);
      }
    }
    kf_.require_healthy("design covariance prediction");
    Prediction p;
    p.covariance = kf_.P();
    p.sigma = p.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    p.epochs = epochs_;
    return p;
  }

 private:
  bool is_epoch(std::size_t k) const { return k % epoch_samples_ == 0; }

  // Predict with what is pending, then the updates of `lumped` filter epochs in one.
  void epoch(std::size_t lumped) {
    kf_.predict(pending_.A, pending_.B, pending_.Q, model_.q_param_rate * pending_.elapsed);
    const double k = static_cast<double>(lumped);
    kf_.update_selected(NavIdx::dv, Vector3::Zero(), R_v_ / k, 0.0);
    if (model_.observe == Observation::velocity_attitude) {
      kf_.update_selected(NavIdx::att, Vector3::Zero(), R_a_ / k, 0.0);
    }
    pending_.reset();
    epochs_ += lumped;
  }

  void dwell(std::size_t j) {
    const TurntableSegment& s = trajectory_.segments()[j];
    const double dt = trajectory_.sample_interval();
    const ErrorModelPoint point = static_error_model_point(trajectory_, j);
    const ErrorDynamics F = dynamics_at(model_, point, point, point, 2.0 * point.dt);
    const Matrix6 Q_c = nav_process_noise(point.C_n_b, model_.noise);
    Matrix6 A;
    NavParamMatrix B(NavIdx::size, np_);
    const auto piece = [&](std::size_t samples) {
      if (samples == 0) return;
      const double tau = static_cast<double>(samples) * dt;
      constant_transition(F, tau, A, B);
      pending_.then(A, B, Q_c * tau, tau);
    };
    const std::size_t m = epoch_samples_;
    const std::size_t first = (s.sample_begin / m + 1) * m;  // first epoch sample after the start
    if (first > s.sample_end) {
      piece(s.sample_end - s.sample_begin);
      return;
    }
    piece(first - s.sample_begin);
    epoch(1);
    const std::size_t last = (s.sample_end / m) * m;
    const std::size_t remaining = (last - first) / m;
    if (remaining > 0) {
      const double D = static_cast<double>(m) * dt;
      Matrix6 A_D;
      NavParamMatrix B_D(NavIdx::size, np_);
      constant_transition(F, D, A_D, B_D);
      const Matrix6 Q_D = Q_c * D;
      const Eigen::VectorXd q_D = model_.q_param_rate * D;
      // The first of the remaining epochs' predictions by the filter, then remaining - 1 maps
      // (update, predict) by doubling in normalised coordinates, then the last updates.
      kf_.predict(A_D, B_D, Q_D, q_D);
      if (remaining > 1) {
        const RiccatiMap step = normalised_map(A_D, B_D, Q_D, q_D);
        const Eigen::VectorXd& S = model_.prior_sigma;
        const Eigen::MatrixXd X_n = S.cwiseInverse().asDiagonal() * kf_.P() * S.cwiseInverse().asDiagonal();
        const Eigen::MatrixXd Y_n = power(step, remaining - 1).apply(X_n);
        kf_.set_covariance(S.asDiagonal() * Y_n * S.asDiagonal());
      }
      // The last epoch's updates (its prediction is in the map or done above).
      epoch_update_only();
      epochs_ += remaining;
    }
    piece(s.sample_end - last);
  }

  void epoch_update_only() {
    kf_.update_selected(NavIdx::dv, Vector3::Zero(), R_v_, 0.0);
    if (model_.observe == Observation::velocity_attitude) {
      kf_.update_selected(NavIdx::att, Vector3::Zero(), R_a_, 0.0);
    }
  }

  // The map (update with G, then predict with Phi, Qd) in normalised coordinates.
  RiccatiMap normalised_map(const Matrix6& A, const NavParamMatrix& B, const Matrix6& Q, const Eigen::VectorXd& q) const {
    const Eigen::VectorXd& S = model_.prior_sigma;
    const Eigen::VectorXd S_inv = S.cwiseInverse();
    RiccatiMap map;
    map.A = Eigen::MatrixXd::Identity(n_, n_);
    map.A.topLeftCorner<6, 6>() = A;
    map.A.topRightCorner(6, np_) = B;
    map.A = (S_inv.asDiagonal() * map.A * S.asDiagonal()).eval();
    map.Q = Eigen::MatrixXd::Zero(n_, n_);
    map.Q.topLeftCorner<6, 6>() = Q;
    map.Q.diagonal().tail(np_) += q;
    map.Q = (S_inv.asDiagonal() * map.Q * S_inv.asDiagonal()).eval();
    map.G = Eigen::MatrixXd::Zero(n_, n_);
    for (int i = 0; i < 3; ++i) {
      const double s_v = S(NavIdx::dv + i) / model_.velocity_noise;
      map.G(NavIdx::dv + i, NavIdx::dv + i) = s_v * s_v;
      if (model_.observe == Observation::velocity_attitude) {
        const double s_a = S(NavIdx::att + i) / model_.attitude_noise;
        map.G(NavIdx::att + i, NavIdx::att + i) = s_a * s_a;
      }
    }
    return map;
  }

  // The error dynamics of IMU sample k on the nominal trajectory, with its neighbours for the
  // real-data terms (the interval itself at the ends of the data).
  ErrorDynamics sample_dynamics(std::size_t k) const {
    const ErrorModelPoint point = nominal_error_model_point(trajectory_, k);
    if (!has_imu_extra_groups(model_.layout)) return dynamics_at(model_, point, point, point, 2.0 * point.dt);
    const std::size_t samples = trajectory_.sample_count();
    const bool has_prev = k > 1;
    const bool has_next = k < samples;
    const ErrorModelPoint prev = has_prev ? nominal_error_model_point(trajectory_, k - 1) : point;
    const ErrorModelPoint next = has_next ? nominal_error_model_point(trajectory_, k + 1) : point;
    const double span = point.dt + (has_next ? next.dt : 0.0);  // as the analysis and calibrate()
    return dynamics_at(model_, point, prev, next, span);
  }

  void rotation(std::size_t j) {
    const TurntableSegment& s = trajectory_.segments()[j];
    const double dt = trajectory_.sample_interval();
    // Sub-interval length in samples: at most rotation_substep and rotation_substep_angle.
    double sub = options_.rotation_substep / dt;
    if (s.peak_rate > 0.0) sub = std::min(sub, options_.rotation_substep_angle / (s.peak_rate * dt));
    const std::size_t sub_samples = static_cast<std::size_t>(std::max(1.0, std::floor(sub)));
    const std::size_t m = epoch_samples_;
    const std::size_t last_epoch = (s.sample_end / m) * m;
    const std::size_t group = static_cast<std::size_t>(std::max(1, options_.rotation_update_epochs));
    // The samples next to a kink of the rate profile (the segment's ends, the ramp ends) one by one:
    // there the angular acceleration, which the size effect of the real-data terms sees through the
    // neighbouring increments, changes from one sample to the next.
    std::vector<std::size_t> single;
    std::vector<double> kinks = trajectory_.breakpoints(j);
    kinks.push_back(0.0);
    kinks.push_back(s.duration());
    for (const double tau : kinks) {
      const std::size_t k = s.sample_begin + static_cast<std::size_t>(std::llround(tau / dt));
      for (std::size_t d = 0; d + 1 < 2 * kKinkSamples; ++d) {
        if (k + d >= kKinkSamples && k + d - kKinkSamples >= s.sample_begin) single.push_back(k + d - kKinkSamples);
      }
    }
    std::sort(single.begin(), single.end());
    std::size_t lumped = 0;
    TransitionAccumulator accumulator(np_);
    std::size_t a = s.sample_begin;
    while (a < s.sample_end) {
      const std::size_t next_epoch = (a / m + 1) * m;
      std::size_t b = std::min({a + sub_samples, next_epoch, s.sample_end});
      // A sub-interval that would reach a sample taken singly stops before it, or is that sample.
      const auto next_single = std::upper_bound(single.begin(), single.end(), a);
      if (std::binary_search(single.begin(), single.end(), a + 1)) {
        b = a + 1;
      } else if (next_single != single.end() && *next_single <= b) {
        b = *next_single - 1;
      }
      // F at the middle of (a, b]: the middle sample's, or the mean of the two middle samples' when
      // the count is even (the midpoint to second order, as F is linear in C_n_b and the increments).
      const std::size_t k = a + (b - a + 1) / 2;
      ErrorDynamics F = sample_dynamics(k);
      Matrix6 Q_c = nav_process_noise(trajectory_.at(trajectory_.sample_time(k) - 0.5 * dt).C_n_b, model_.noise);
      if ((b - a) % 2 == 0) {
        const ErrorDynamics F_next = sample_dynamics(k + 1);
        F.F_nn = 0.5 * (F.F_nn + F_next.F_nn);
        F.F_np = 0.5 * (F.F_np + F_next.F_np);
        Q_c = 0.5 * (Q_c + nav_process_noise(trajectory_.at(trajectory_.sample_time(k) + 0.5 * dt).C_n_b, model_.noise));
      }
      const double h = static_cast<double>(b - a) * dt;
      accumulator.reset();
      accumulator.add_step(F, h);
      pending_.then(accumulator.A(), accumulator.B(), Q_c * h, h);
      a = b;
      if (is_epoch(b)) {
        ++lumped;
        // An epoch next to a kink is not lumped with others: its information is placed in time.
        const auto has_kink = [&](std::size_t end) {
          const auto it = std::upper_bound(single.begin(), single.end(), end >= m ? end - m : 0);
          return it != single.end() && *it <= end;
        };
        if (lumped == group || b == last_epoch || has_kink(b) || has_kink(b + m)) {
          epoch(lumped);
          lumped = 0;
        }
      }
    }
  }

  const ScoringModel& model_;
  const TurntableTrajectory& trajectory_;
  const ScoringOptions& options_;
  int n_;
  int np_;
  ErrorStateKalman kf_;
  Pending pending_;
  std::size_t epoch_samples_ = 1;
  std::size_t epochs_ = 0;
  Matrix3 R_v_;
  Matrix3 R_a_;
};

}  // namespace

Eigen::MatrixXd RiccatiMap::apply(const Eigen::MatrixXd& X) const {
  const Eigen::Index n = X.rows();
  // X (I + G X)^-1 = (I + X G)^-1 X (push-through identity), symmetric for symmetric X, G.
  const Eigen::MatrixXd I_XG = Eigen::MatrixXd::Identity(n, n) + X * G;
  const Eigen::MatrixXd Y = I_XG.partialPivLu().solve(X);
  Eigen::MatrixXd out = Q;
  out.noalias() += A * Y * A.transpose();
  return 0.5 * (out + out.transpose());
}

RiccatiMap compose(const RiccatiMap& first, const RiccatiMap& second) {
  const Eigen::Index n = first.A.rows();
  const Eigen::MatrixXd I_QG = Eigen::MatrixXd::Identity(n, n) + first.Q * second.G;
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(I_QG);
  const Eigen::MatrixXd W_A1 = lu.solve(first.A);
  const Eigen::MatrixXd W_Q1 = lu.solve(first.Q);
  RiccatiMap out;
  out.A.noalias() = second.A * W_A1;
  out.G = first.G;
  out.G.noalias() += first.A.transpose() * (second.G * W_A1);
  out.G = (0.5 * (out.G + out.G.transpose())).eval();
  out.Q = second.Q;
  out.Q.noalias() += second.A * W_Q1 * second.A.transpose();
  out.Q = (0.5 * (out.Q + out.Q.transpose())).eval();
  return out;
}

RiccatiMap power(const RiccatiMap& map, std::size_t count) {
  if (count == 0) throw std::invalid_argument("power: the count must be at least 1");
  RiccatiMap base = map;
  bool have = false;
  RiccatiMap result;
  while (true) {
    if (count & 1U) {
      result = have ? compose(result, base) : base;
      have = true;
    }
    count >>= 1U;
    if (count == 0) break;
    base = compose(base, base);
  }
  return result;
}

ScoringModel scoring_model(const CalibrationConfig& config) {
  if (!(config.filter_rate_hz > 0.0)) throw std::invalid_argument("design: the filter rate must be positive");
  if (!(config.noise.velocity_observation > 0.0) ||
      (config.observe == Observation::velocity_attitude && !(config.noise.attitude_observation > 0.0))) {
    throw std::invalid_argument("design: the observation noise must be positive");
  }
  if (config.extra_terms.table_lever_arm) {
    throw std::invalid_argument("design: the table lever arm (term table-lever-arm) is not modelled by the scorer");
  }
  if (!pack(config.initial.gyro).isZero(0.0) || !pack(config.initial.accel).isZero(0.0)) {
    throw std::invalid_argument("design: the scorer linearises about zero sensor errors (no initial estimate)");
  }
  ScoringModel model;
  model.layout = calibration_layout(config);
  const Eigen::MatrixXd P0 = prior_covariance(model.layout, config);
  if (!P0.isDiagonal() || !(P0.diagonal().minCoeff() > 0.0)) {
    throw std::invalid_argument("design: every prior sigma must be positive");
  }
  model.prior_sigma = P0.diagonal().cwiseSqrt();
  model.noise = config.noise.white_noise();
  model.observe = config.observe;
  model.velocity_noise = config.noise.velocity_observation;
  model.attitude_noise = config.noise.attitude_observation;
  model.filter_rate_hz = config.filter_rate_hz;
  model.extra = config.initial.extra;
  const int np = model.layout.parameter_size();
  model.q_param_rate = Eigen::VectorXd::Zero(np);
  for (int i = 0; i < 3; ++i) {
    model.q_param_rate(model.layout.gyro().offset - NavIdx::size + i) =
        config.noise.gyro_bias_random_walk * config.noise.gyro_bias_random_walk;
    model.q_param_rate(model.layout.accelerometer().offset - NavIdx::size + i) =
        config.noise.accel_bias_random_walk * config.noise.accel_bias_random_walk;
  }
  return model;
}

Prediction predict_covariance(const ScoringModel& model, const TurntableTrajectory& trajectory,
                              const ScoringOptions& options) {
  if (model.filter_rate_hz > trajectory.rate_hz() * (1.0 + 1e-12)) {
    throw std::invalid_argument("design: the filter rate exceeds the IMU rate");
  }
  Recursion recursion(model, trajectory, options);
  return recursion.run();
}

}  // namespace sinscal::design
