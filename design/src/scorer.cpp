#include "sinscal/design/scorer.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <unsupported/Eigen/MatrixFunctions>

#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/kalman.hpp"
#include "sinscal/filter/no_reference.hpp"
#include "sinscal/filter/replay.hpp"
#include "sinscal/filter/table_lever_arm.hpp"
#include "sinscal/observability/nominal_linearisation.hpp"

namespace sinscal::design {

namespace {

using Matrix12 = Eigen::Matrix<double, 12, 12>;

// Samples on either side of a kink of a rotation's rate profile that the scorer takes one by one.
constexpr std::size_t kKinkSamples = 3;

// The filter's error dynamics at one IMU interval with the columns of the real-data terms
// (imu_extra_states.hpp) from the nominal raw increments of the interval and its neighbours
// (nominal_sample_window), the linearisation of observability.cpp's covariance analysis (zero
// sensor errors).
ErrorDynamics dynamics_at(const ScoringModel& model, const ErrorModelPoint& point, const ErrorModelPoint& prev,
                          const ErrorModelPoint* next) {
  const ImuParameters zero;
  ErrorDynamics F = error_dynamics(model.layout, point, zero.gyro, zero.accelerometer);
  if (!has_imu_extra_groups(model.layout)) return F;
  const CompensatedSample compensated =
      compensate_sample(zero.gyro, zero.accelerometer, model.extra, nominal_sample_window(prev, point, next));
  add_imu_extra_columns(model.layout, point.C_n_b, imu_extra_jacobian(zero.gyro, zero.accelerometer, model.extra,
                                                                      compensated, point.dt), F);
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
  M.topLeftCorner<NavIdx::size, NavIdx::size>() = F.F_nn * tau;
  M.topRightCorner<NavIdx::size, NavIdx::size>() = Matrix6::Identity() * tau;
  const Matrix12 E = M.exp();
  A = E.topLeftCorner<NavIdx::size, NavIdx::size>();
  const Matrix6 integral = E.topRightCorner<NavIdx::size, NavIdx::size>();
  B.noalias() = integral * F.F_np;
}

// The observations of one (possibly lumped) filter epoch: `epochs` epochs' updates at one predicted
// state, and with an estimated table lever arm the block of each one's velocity observation at the
// lever arm's states (observation_models.hpp: H = [0 I .. -J_v_r ..]; none in dwells, where
// omega_nb_b = 0 and the block vanishes).
// With the program reference (scorer.hpp) the velocity is observed in the dwells only, and the
// epoch at the end of a rotation observes its commanded change.
struct ProgramChange {
  Matrix3 L_n = Matrix3::Identity();  // navigation-axis rotation (commanded_transition.hpp) [-]
  Matrix3 R = Matrix3::Zero();        // its noise [rad^2]
};
struct EpochObservations {
  std::size_t epochs = 1;
  std::vector<Matrix3> lever_arm_blocks;  // -J_v_r per epoch; empty: none
  bool velocity = true;                   // the zero velocity observed
  std::optional<ProgramChange> change;    // the commanded change observed (once, not per epoch)
};

// Where the recursion's epochs go: the filter (the stepwise recursion) or a Riccati map (a unit of
// the cached scorer).
class EpochSink {
 public:
  virtual ~EpochSink() = default;
  virtual void epoch(const Pending& pending, const EpochObservations& observations) = 0;
};

// What the walks over a trajectory share: the model, the epoch grid, the scaling.
struct Context {
  Context(const ScoringModel& m, const TurntableTrajectory& t, const ScoringOptions& o)
      : model(m),
        trajectory(t),
        options(o),
        n(m.replay_layout.size()),
        np(m.layout.parameter_size()),
        epoch_samples(m.epoch_samples(t.sample_interval())) {
    const StateGroup* clone = model.program_clone();
    clone_offset = clone != nullptr ? clone->offset : -1;
    const StateGroup* arm = model.layout.find_group(kTableLeverArmGroup);
    lever_arm_offset = arm != nullptr ? arm->offset : -1;
    aligned_first_dwell = model.program_alignment.has_value() && !trajectory.segments().empty() &&
                          !trajectory.segments().front().rotating;
  }
  bool is_epoch(std::size_t k) const { return k % epoch_samples == 0; }
  // The sample where the filter starts: 0, or the aligned first dwell's last epoch.
  std::size_t first_epoch_sample() const {
    return aligned_first_dwell ? (trajectory.segments().front().sample_end / epoch_samples) * epoch_samples : 0;
  }

  const ScoringModel& model;
  const TurntableTrajectory& trajectory;
  const ScoringOptions& options;
  int n;   // the layout's states, and the program's clone
  int np;  // the layout's parameter states
  std::size_t epoch_samples;  // the filter's epoch rule (FilterModel::epoch_samples)
  int clone_offset = -1;  // first state of the program's clone (after the layout's); -1: no program
  int lever_arm_offset = -1;  // first state of the estimated table lever arm; -1: none
  bool aligned_first_dwell = false;  // the first dwell is the coarse alignment's (scorer.hpp)
};

// The error dynamics of IMU sample k on the nominal trajectory, with its neighbours for the
// real-data terms (the interval itself at the ends of the data).
ErrorDynamics sample_dynamics(const Context& c, std::size_t k) {
  const ErrorModelPoint point = nominal_error_model_point(c.trajectory, k);
  if (!has_imu_extra_groups(c.model.layout)) return dynamics_at(c.model, point, point, &point);
  const ErrorModelPoint prev = k > 1 ? nominal_error_model_point(c.trajectory, k - 1) : point;
  if (k == c.trajectory.sample_count()) return dynamics_at(c.model, point, prev, nullptr);
  const ErrorModelPoint next = nominal_error_model_point(c.trajectory, k + 1);
  return dynamics_at(c.model, point, prev, &next);
}

// The velocity observation's block at the table lever arm of the epoch at sample k: -C_n_b
// [omega_nb_b x] of the epoch's last IMU interval, omega_nb_b its mean rate less the Earth rate
// (replay.cpp's observe()).
Matrix3 lever_arm_block(const Context& c, std::size_t k) {
  const ErrorModelPoint point = nominal_error_model_point(c.trajectory, k);
  const Vector3 omega_nb_b = point.dtheta_meas / point.dt - point.C_n_b.transpose() * point.earth.omega_ie_n;
  return -table_lever_arm_jacobian(point.C_n_b, omega_nb_b);
}

// The commanded change of rotation j (commanded_transition.hpp, one rotation between two rests):
// a navigation-axis turn L_n = C_n_b(end) C_n_b(start)^T; a body-axis one L_n = I, its axis in n
// at the end C_n_b(end) u_b. R = angle_sigma^2 d d^T + axis_sigma^2 I with axis_sigma =
// angle_sigma (commanded_program.cpp's program_observations).
ProgramChange program_change(const Context& c, std::size_t j) {
  const TurntableSegment& s = c.trajectory.segments()[j];
  const Matrix3 C_start = s.q_n_b_start.toRotationMatrix();
  const Matrix3 C_end = s.q_n_b_end.toRotationMatrix();
  ProgramChange change;
  Vector3 d_n = s.axis_n;
  if (s.frame == RotationFrame::navigation) {
    change.L_n = C_end * C_start.transpose();
  } else {
    d_n = C_end * s.axis_b;
  }
  const double var = *c.model.program_angle_sigma * *c.model.program_angle_sigma;
  change.R = var * (d_n * d_n.transpose() + Matrix3::Identity());
  return change;
}

// H = [I at the attitude, -L_n at the clone] of a commanded change (commanded_transition.hpp).
Eigen::MatrixXd change_jacobian(const Context& c, const ProgramChange& change) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, c.n);
  H.middleCols<3>(NavIdx::att).setIdentity();
  H.middleCols<3>(c.clone_offset) = -change.L_n;
  return H;
}

// The clone's variance added when it is taken [rad^2], of the prior attitude variance (so that the
// map of a rotation does not depend on the covariance it is applied to).
double clone_variance(const Context& c) {
  return clone_jitter_variance(c.model.prior_sigma.segment<3>(NavIdx::att).cwiseAbs2().maxCoeff());
}

// With the program reference: two rotations without a dwell between them, or a dwell without a
// filter epoch, are one commanded motion in calibrate(), which the scorer does not compose.
void check_program_shape(const Context& c) {
  if (c.clone_offset < 0) return;
  const std::vector<TurntableSegment>& segments = c.trajectory.segments();
  for (std::size_t j = 0; j < segments.size(); ++j) {
    const TurntableSegment& s = segments[j];
    if (s.rotating && j > 0 && segments[j - 1].rotating) {
      throw std::invalid_argument("design: with the program reference every rotation must follow a dwell (step " +
                                  std::to_string(s.step_index) + ")");
    }
    if (!s.rotating && (s.sample_begin / c.epoch_samples + 1) * c.epoch_samples > s.sample_end) {
      throw std::invalid_argument("design: with the program reference every dwell must last a filter interval (step " +
                                  std::to_string(s.step_index) + ")");
    }
  }
}

// The prior in normalised coordinates: I, and with the aligned first dwell the attitude's block and
// its cross-covariance from the coarse alignment over it (calibrate_with_program's first pass,
// replay.cpp's aligned_prior: the alignment's error is a function of the parameter errors).
Eigen::MatrixXd normalised_prior(const Context& c) {
  Eigen::MatrixXd X = Eigen::MatrixXd::Identity(c.n, c.n);
  if (!c.aligned_first_dwell) return X;
  const TurntableSegment& first = c.trajectory.segments().front();
  const AlignedAttitude aligned =
      nominal_alignment(*c.model.program_alignment, first.q_n_b_start.toRotationMatrix(), first.duration());
  const Eigen::VectorXd& S = c.model.prior_sigma;
  const int n = c.model.layout.size();
  const Eigen::MatrixXd P0 = aligned_prior(c.model.layout, S.cwiseAbs2().asDiagonal(), aligned);
  X.topLeftCorner(n, n) = S.cwiseInverse().asDiagonal() * P0 * S.cwiseInverse().asDiagonal();
  return X;
}

// The dwell's constant dynamics over `samples` IMU intervals added to what is pending.
void dwell_piece(const Context& c, std::size_t j, std::size_t samples, Pending& pending) {
  if (samples == 0) return;
  const ErrorModelPoint point = static_error_model_point(c.trajectory, j);
  const ErrorDynamics F = dynamics_at(c.model, point, point, &point);
  const Matrix6 Q_c = nav_process_noise(point.C_n_b, c.model.noise);
  const double tau = static_cast<double>(samples) * c.trajectory.sample_interval();
  Matrix6 A;
  NavParamMatrix B(NavIdx::size, c.np);
  constant_transition(F, tau, A, B);
  pending.then(A, B, Q_c * tau, tau);
}

// The samples of rotation j at the coarser step (the file comment of scorer.hpp), its epochs to `sink`.
void walk_rotation(const Context& c, std::size_t j, Pending& pending, EpochSink& sink) {
  const TurntableTrajectory& trajectory = c.trajectory;
  const TurntableSegment& s = trajectory.segments()[j];
  const double dt = trajectory.sample_interval();
  // Sub-interval length in samples: at most rotation_substep and rotation_substep_angle.
  double sub = c.options.rotation_substep / dt;
  if (s.peak_rate > 0.0) sub = std::min(sub, c.options.rotation_substep_angle / (s.peak_rate * dt));
  const std::size_t sub_samples = static_cast<std::size_t>(std::max(1.0, std::floor(sub)));
  const std::size_t m = c.epoch_samples;
  const std::size_t last_epoch = (s.sample_end / m) * m;
  // With an estimated table lever arm the epochs are not lumped: its observation block turns with
  // the table (measured against the full analysis: 4.3e-3 lumped, 1.8e-4 not).
  const std::size_t group =
      c.lever_arm_offset >= 0 ? 1 : static_cast<std::size_t>(std::max(1, c.options.rotation_update_epochs));
  // The samples next to a kink of the rate profile (the segment's ends, the ramp ends) one by one:
  // there the angular acceleration, which the size effect of the real-data terms sees through the
  // neighbouring increments, changes from one sample to the next.
  std::vector<std::size_t> single;
  std::vector<double> kinks = trajectory.breakpoints(j);
  kinks.push_back(0.0);
  kinks.push_back(s.duration());
  for (const double tau : kinks) {
    const std::size_t k = s.sample_begin + static_cast<std::size_t>(std::llround(tau / dt));
    for (std::size_t d = 0; d + 1 < 2 * kKinkSamples; ++d) {
      if (k + d >= kKinkSamples && k + d - kKinkSamples >= s.sample_begin) single.push_back(k + d - kKinkSamples);
    }
  }
  std::sort(single.begin(), single.end());
  EpochObservations observations;
  observations.epochs = 0;
  const bool program = c.clone_offset >= 0;
  observations.velocity = !program;
  TransitionAccumulator accumulator(c.np);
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
    ErrorDynamics F = sample_dynamics(c, k);
    Matrix6 Q_c = nav_process_noise(trajectory.at(trajectory.sample_time(k) - 0.5 * dt).C_n_b, c.model.noise);
    if ((b - a) % 2 == 0) {
      const ErrorDynamics F_next = sample_dynamics(c, k + 1);
      F.F_nn = 0.5 * (F.F_nn + F_next.F_nn);
      F.F_np = 0.5 * (F.F_np + F_next.F_np);
      Q_c = 0.5 * (Q_c + nav_process_noise(trajectory.at(trajectory.sample_time(k) + 0.5 * dt).C_n_b, c.model.noise));
    }
    const double h = static_cast<double>(b - a) * dt;
    accumulator.reset();
    accumulator.add_step(F, h);
    pending.then(accumulator.A(), accumulator.B(), Q_c * h, h);
    a = b;
    if (c.is_epoch(b)) {
      ++observations.epochs;
      if (c.lever_arm_offset >= 0 && !program) observations.lever_arm_blocks.push_back(lever_arm_block(c, b));
      // A rotation ending on an epoch: its change is observed there (scorer.hpp).
      if (program && b == s.sample_end) observations.change = program_change(c, j);
      // An epoch next to a kink is not lumped with others: its information is placed in time.
      const auto has_kink = [&](std::size_t end) {
        const auto it = std::upper_bound(single.begin(), single.end(), end >= m ? end - m : 0);
        return it != single.end() && *it <= end;
      };
      if (observations.epochs == group || b == last_epoch || has_kink(b) || has_kink(b + m)) {
        sink.epoch(pending, observations);
        pending.reset();
        observations.epochs = 0;
        observations.lever_arm_blocks.clear();
        observations.change.reset();
      }
    }
  }
}

// The filter's update of one (lumped) epoch (calibrator.cpp's observations, zero residuals).
void filter_update(const Context& c, ErrorStateKalman& kf, const EpochObservations& o, const Matrix3& R_v,
                   const Matrix3& R_a) {
  const double k = static_cast<double>(o.epochs);
  if (!o.velocity) {
    // the program reference: no zero velocity while the table turns
  } else if (o.lever_arm_blocks.empty()) {
    kf.update_selected(NavIdx::dv, Vector3::Zero(), R_v / k, 0.0);
  } else {
    for (const Matrix3& H_block : o.lever_arm_blocks) {
      kf.update_selected_with_block(NavIdx::dv, c.lever_arm_offset, H_block, Vector3::Zero(), R_v, 0.0);
    }
  }
  if (c.model.observe == Observation::velocity_attitude) {
    kf.update_selected(NavIdx::att, Vector3::Zero(), R_a / k, 0.0);
  }
  if (o.change) kf.update(change_jacobian(c, *o.change), Eigen::VectorXd::Zero(3), o.change->R, 0.0);
}

// The map of one filter prediction (Phi = [[A, B], [0, I]], Qd) and of one epoch's updates (the
// information G = sum H^T R^-1 H) in normalised coordinates x_n = S^-1 x.
class Normaliser {
 public:
  // The clone is scaled as the attitude it copies.
  explicit Normaliser(const Context& c) : c_(c), S_(c.n), S_inv_(c.n) {
    S_.head(c.model.layout.size()) = c.model.prior_sigma;
    if (c.clone_offset >= 0) S_.segment<3>(c.clone_offset) = c.model.prior_sigma.segment<3>(NavIdx::att);
    S_inv_ = S_.cwiseInverse();
  }

  // Phi and Qd of `pending` (with the parameter random walks over its elapsed time), normalised.
  void transition(const Pending& p, Eigen::MatrixXd& Phi_n, Eigen::MatrixXd& Qd_n) const {
    const int n = c_.n;
    const int p0 = c_.model.layout.parameter_offset();
    Phi_n = Eigen::MatrixXd::Identity(n, n);
    Phi_n.topLeftCorner(NavIdx::size, NavIdx::size) = p.A;
    Phi_n.block(0, p0, NavIdx::size, c_.np) = p.B;
    Phi_n = (S_inv_.asDiagonal() * Phi_n * S_.asDiagonal()).eval();
    Qd_n = Eigen::MatrixXd::Zero(n, n);
    Qd_n.topLeftCorner(NavIdx::size, NavIdx::size) = p.Q;
    Qd_n.diagonal().segment(p0, c_.np) += c_.model.q_param_rate.segment(p0, c_.np) * p.elapsed;
    Qd_n = (S_inv_.asDiagonal() * Qd_n * S_inv_.asDiagonal()).eval();
  }

  // G = S H^T R^-1 H S of the epoch's observations.
  Eigen::MatrixXd information(const EpochObservations& o) const {
    const int n = c_.n;
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, n);
    const double k = static_cast<double>(o.epochs);
    const double info_v = 1.0 / (c_.model.velocity_noise * c_.model.velocity_noise);
    if (!o.velocity) {
      // the program reference: no zero velocity while the table turns
    } else if (o.lever_arm_blocks.empty()) {
      for (int i = 0; i < 3; ++i) G(NavIdx::dv + i, NavIdx::dv + i) = k * info_v;
    } else {
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, n);
      H.middleCols<3>(NavIdx::dv).setIdentity();
      for (const Matrix3& H_block : o.lever_arm_blocks) {
        H.middleCols<3>(c_.lever_arm_offset) = H_block;
        G.noalias() += info_v * H.transpose() * H;
      }
    }
    if (c_.model.observe == Observation::velocity_attitude) {
      const double info_a = k / (c_.model.attitude_noise * c_.model.attitude_noise);
      for (int i = 0; i < 3; ++i) G(NavIdx::att + i, NavIdx::att + i) += info_a;
    }
    if (o.change) {
      const Eigen::MatrixXd H = change_jacobian(c_, *o.change);
      G.noalias() += H.transpose() * o.change->R.ldlt().solve(H);
    }
    return S_.asDiagonal() * G * S_.asDiagonal();
  }

  // The clone taken (replay.cpp's clone_attitude): X -> T X T^T + J, T copying the attitude rows
  // into the clone's, J the jitter on the clone's diagonal.
  RiccatiMap clone_map() const {
    RiccatiMap map;
    map.A = Eigen::MatrixXd::Identity(c_.n, c_.n);
    map.G = Eigen::MatrixXd::Zero(c_.n, c_.n);
    map.Q = Eigen::MatrixXd::Zero(c_.n, c_.n);
    const double jitter = clone_variance(c_);
    for (int i = 0; i < 3; ++i) {
      map.A(c_.clone_offset + i, c_.clone_offset + i) = 0.0;
      // normalised: the clone's and the attitude's scales are equal
      map.A(c_.clone_offset + i, NavIdx::att + i) = 1.0;
      map.Q(c_.clone_offset + i, c_.clone_offset + i) = jitter * S_inv_(c_.clone_offset + i) * S_inv_(c_.clone_offset + i);
    }
    return map;
  }

  const Eigen::VectorXd& S() const { return S_; }

 private:
  const Context& c_;
  Eigen::VectorXd S_;
  Eigen::VectorXd S_inv_;
};

// map, then a prediction X -> Phi X Phi^T + Qd (compose() with G2 = 0: W = I).
void then_predict(RiccatiMap& map, const Eigen::MatrixXd& Phi, const Eigen::MatrixXd& Qd) {
  map.A = (Phi * map.A).eval();
  Eigen::MatrixXd Q = Qd;
  Q.noalias() += Phi * map.Q * Phi.transpose();
  map.Q = 0.5 * (Q + Q.transpose());
}

// map, then an update with the information G2 (compose() with A2 = I, Q2 = 0).
void then_update(RiccatiMap& map, const Eigen::MatrixXd& G2) {
  const Eigen::Index n = map.A.rows();
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(Eigen::MatrixXd::Identity(n, n) + map.Q * G2);
  const Eigen::MatrixXd W_A1 = lu.solve(map.A);
  map.G.noalias() += map.A.transpose() * (G2 * W_A1);
  map.G = (0.5 * (map.G + map.G.transpose())).eval();
  const Eigen::MatrixXd W_Q1 = lu.solve(map.Q);
  map.Q = 0.5 * (W_Q1 + W_Q1.transpose());
  map.A = W_A1;
}

RiccatiMap identity_map(int n) {
  RiccatiMap map;
  map.A = Eigen::MatrixXd::Identity(n, n);
  map.G = Eigen::MatrixXd::Zero(n, n);
  map.Q = Eigen::MatrixXd::Zero(n, n);
  return map;
}

// The epochs composed into one Riccati map (normalised coordinates).
class MapSink : public EpochSink {
 public:
  explicit MapSink(const Context& c) : normaliser_(c), map_(identity_map(c.n)) {}
  MapSink(const Context& c, RiccatiMap start) : normaliser_(c), map_(std::move(start)) {}
  void epoch(const Pending& pending, const EpochObservations& observations) override {
    Eigen::MatrixXd Phi;
    Eigen::MatrixXd Qd;
    normaliser_.transition(pending, Phi, Qd);
    then_predict(map_, Phi, Qd);
    then_update(map_, normaliser_.information(observations));
    epochs_ += observations.epochs;
  }
  const RiccatiMap& map() const { return map_; }
  std::size_t epochs() const { return epochs_; }

 private:
  Normaliser normaliser_;
  RiccatiMap map_;
  std::size_t epochs_ = 0;
};

// The stepwise recursion: the filter (SI, as calibrate() runs it) along the trajectory, with the
// dwells' epochs by doubling.
class Recursion : public EpochSink {
 public:
  Recursion(const ScoringModel& model, const TurntableTrajectory& trajectory, const ScoringOptions& options)
      : c_(model, trajectory, options), kf_(c_.n), pending_(c_.np) {
    check_program_shape(c_);
    const Normaliser normaliser(c_);
    const Eigen::VectorXd& S = normaliser.S();
    kf_.set_covariance(S.asDiagonal() * normalised_prior(c_) * S.asDiagonal());
    R_v_ = Matrix3::Identity() * (model.velocity_noise * model.velocity_noise);
    R_a_ = Matrix3::Identity() * (model.attitude_noise * model.attitude_noise);
  }

  Prediction run() {
    const std::vector<TurntableSegment>& segments = c_.trajectory.segments();
    for (std::size_t j = 0; j < segments.size(); ++j) {
      if (segments[j].rotating) {
        if (c_.clone_offset >= 0) take_clone();
        walk_rotation(c_, j, pending_, *this);
        // A rotation not ending on an epoch: its change at the dwell's first epoch (scorer.hpp).
        if (c_.clone_offset >= 0 && !c_.is_epoch(segments[j].sample_end)) pending_change_ = program_change(c_, j);
      } else if (j == 0 && c_.aligned_first_dwell) {
        // The filter starts at the dwell's last epoch (scorer.hpp).
        const TurntableSegment& s = segments[j];
        dwell_piece(c_, j, s.sample_end - (s.sample_end / c_.epoch_samples) * c_.epoch_samples, pending_);
      } else {
        dwell(j);
      }
    }
    kf_.require_healthy("design covariance prediction");
    Prediction p;
    const int n = c_.model.layout.size();
    p.covariance = kf_.P().topLeftCorner(n, n);
    p.sigma = p.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    p.epochs = epochs_;
    p.duration = c_.trajectory.sample_time(c_.first_epoch_sample() + epochs_ * c_.epoch_samples);
    return p;
  }

  // Predict with what is pending, then the updates of the (lumped) epoch.
  void epoch(const Pending& pending, const EpochObservations& observations) override {
    predict(pending);
    if (pending_change_) {
      EpochObservations with_change = observations;
      with_change.change = pending_change_;
      pending_change_.reset();
      filter_update(c_, kf_, with_change, R_v_, R_a_);
    } else {
      filter_update(c_, kf_, observations, R_v_, R_a_);
    }
    epochs_ += observations.epochs;
  }

  // The filter's prediction over what is pending; the program's clone (the last states) is constant.
  void predict(const Pending& pending) {
    const Eigen::VectorXd q = c_.model.q_param_rate.tail(c_.n - NavIdx::size) * pending.elapsed;
    if (c_.clone_offset < 0) {
      kf_.predict(pending.A, pending.B, pending.Q, q);
      return;
    }
    NavParamMatrix B = NavParamMatrix::Zero(NavIdx::size, c_.n - NavIdx::size);
    B.leftCols(c_.np) = pending.B;
    kf_.predict(pending.A, B, pending.Q, q);
  }

 private:
  // The clone taken at the last epoch before a rotation (replay.cpp's clone_attitude).
  void take_clone() {
    Eigen::MatrixXd P = kf_.P();
    const int c = c_.clone_offset;
    P.middleRows<3>(c) = P.middleRows<3>(NavIdx::att);
    P.middleCols<3>(c) = P.middleCols<3>(NavIdx::att);
    P.block<3, 3>(c, c) = P.block<3, 3>(NavIdx::att, NavIdx::att) + Matrix3::Identity() * clone_variance(c_);
    kf_.set_covariance(P);
  }

  void dwell(std::size_t j) {
    const TurntableSegment& s = c_.trajectory.segments()[j];
    const std::size_t m = c_.epoch_samples;
    const std::size_t first = (s.sample_begin / m + 1) * m;  // first epoch sample after the start
    if (first > s.sample_end) {
      dwell_piece(c_, j, s.sample_end - s.sample_begin, pending_);
      return;
    }
    dwell_piece(c_, j, first - s.sample_begin, pending_);
    epoch(pending_, EpochObservations{});
    pending_.reset();
    const std::size_t last = (s.sample_end / m) * m;
    const std::size_t remaining = (last - first) / m;
    if (remaining > 0) {
      // The first of the remaining epochs' predictions by the filter, then remaining - 1 maps
      // (update, predict) by doubling in normalised coordinates, then the last updates.
      Pending D(c_.np);
      dwell_piece(c_, j, m, D);
      predict(D);
      if (remaining > 1) {
        const Normaliser normaliser(c_);
        RiccatiMap step = identity_map(c_.n);
        then_update(step, normaliser.information(EpochObservations{}));
        Eigen::MatrixXd Phi;
        Eigen::MatrixXd Qd;
        normaliser.transition(D, Phi, Qd);
        then_predict(step, Phi, Qd);
        const Eigen::VectorXd& S = normaliser.S();
        const Eigen::MatrixXd X_n = S.cwiseInverse().asDiagonal() * kf_.P() * S.cwiseInverse().asDiagonal();
        const Eigen::MatrixXd Y_n = power(step, remaining - 1).apply(X_n);
        kf_.set_covariance(S.asDiagonal() * Y_n * S.asDiagonal());
      }
      // The last epoch's updates (its prediction is in the map or done above).
      filter_update(c_, kf_, EpochObservations{}, R_v_, R_a_);
      epochs_ += remaining;
    }
    dwell_piece(c_, j, s.sample_end - last, pending_);
  }

  Context c_;
  ErrorStateKalman kf_;
  Pending pending_;
  std::size_t epochs_ = 0;
  Matrix3 R_v_;
  Matrix3 R_a_;
  std::optional<ProgramChange> pending_change_;  // the last rotation's, for the next epoch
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

ScoringModel scoring_model(const CalibrationConfig& config, std::optional<double> program_angle_sigma) {
  ScoringModel model;
  static_cast<FilterModel&>(model) = filter_model(config, {program_angle_sigma, true, "design"});
  if (!pack(config.initial.gyro).isZero(0.0) || !pack(config.initial.accel).isZero(0.0)) {
    throw std::invalid_argument("design: the scorer linearises about zero sensor errors (no initial estimate)");
  }
  if (program_angle_sigma) model.program_alignment = config;
  return model;
}

Prediction predict_covariance(const ScoringModel& model, const TurntableTrajectory& trajectory,
                              const ScoringOptions& options) {
  model.require_imu_rate(trajectory.rate_hz());
  Recursion recursion(model, trajectory, options);
  return recursion.run();
}

// ---- the cached scorer ----

namespace {

// Attitudes whose DCM entries agree to this are the same in the keys of the caches (the attitudes of
// a program's dwells come out of products of rotations, equal to round-off, 1e-15).
constexpr double kAttitudeKeyResolution = 1e-9;
// The caches are emptied when they hold more unit maps than this (3 n x n matrices each, ~22 kB at
// n = 30: ~33 MB) or the maps of more dwell attitudes (~12 powers each; a table's mountings and the
// 24 orientations of the cube give at most 24 per mounting).
constexpr std::size_t kMaxCachedMaps = 1500;
constexpr std::size_t kMaxCachedAttitudes = 128;
// Recent predictions whose units and covariances are kept for the prefixes of the next ones.
constexpr std::size_t kPrefixHistories = 3;

void append_bytes(std::string& key, const void* data, std::size_t size) {
  key.append(static_cast<const char*>(data), size);
}
template <typename T>
void append_value(std::string& key, const T& value) {
  append_bytes(key, &value, sizeof(T));
}

void append_attitude(std::string& key, const Quaternion& q_n_b) {
  const Matrix3 C = q_n_b.toRotationMatrix();
  for (Eigen::Index i = 0; i < 9; ++i) append_value(key, std::llround(C(i) / kAttitudeKeyResolution));
}

}  // namespace

struct CachedScorer::Impl {
  // One unit of a trajectory: a dwell's epochs (between its first and last epoch), or a rotation with
  // the dwell samples around it up to the epochs on either side.
  struct Unit {
    RiccatiMap map;
    std::size_t epochs = 0;
  };
  struct History {
    std::vector<std::string> keys;
    std::vector<Eigen::MatrixXd> after;  // normalised covariance after each unit
  };
  // A dwell's maps at one attitude: one prediction, one update, and (update, predict)^(2^i).
  struct DwellMaps {
    RiccatiMap predict;
    RiccatiMap update;
    std::vector<RiccatiMap> powers;
  };

  ScoringModel model;
  ScoringOptions options;
  std::string context;  // site, gravity and rates the caches hold maps for
  std::map<std::string, Unit> units;
  std::map<std::string, DwellMaps> dwells;
  std::vector<History> histories;
  std::size_t next_history = 0;
  CachedScorer::Statistics statistics;

  // The trajectory's unit keys, or empty when it does not have the shape the units need (a dwell
  // first and last, every dwell at least two filter intervals long).
  std::vector<std::string> unit_keys(const Context& c) const {
    const std::vector<TurntableSegment>& segments = c.trajectory.segments();
    const std::size_t m = c.epoch_samples;
    std::vector<std::string> keys;
    if (segments.empty() || segments.front().rotating || segments.back().rotating) return {};
    std::size_t e = 0;  // the last epoch so far
    for (const TurntableSegment& s : segments) {
      std::string key;
      if (!s.rotating && keys.empty() && c.aligned_first_dwell) {
        // The coarse alignment's dwell: no epochs, the prior from its attitude and duration.
        key = "a";
        append_attitude(key, s.q_n_b_start);
        append_value(key, s.sample_end - s.sample_begin);
        e = (s.sample_end / m) * m;
      } else if (!s.rotating) {
        if (s.sample_end - s.sample_begin < 2 * m) return {};
        const std::size_t last = (s.sample_end / m) * m;
        if (e != ((s.sample_begin + m - 1) / m) * m) return {};
        key = "d";
        append_attitude(key, s.q_n_b_start);
        append_value(key, (last - e) / m);
        e = last;
      } else {
        key = "r";
        append_attitude(key, s.q_n_b_start);
        append_value(key, s.frame);
        for (Eigen::Index i = 0; i < 3; ++i) append_value(key, std::llround(s.axis_b(i) / kAttitudeKeyResolution));
        append_value(key, s.angle);
        append_value(key, s.peak_rate);
        append_value(key, s.accel);
        append_value(key, s.t_accel);
        append_value(key, s.sample_end - s.sample_begin);
        append_value(key, s.sample_begin - e);  // the phase of the epochs
        e = ((s.sample_end + m - 1) / m) * m;     // the first epoch at or after the end
      }
      keys.push_back(std::move(key));
    }
    return keys;
  }

  // The epochs of dwell j's unit: from the first epoch at or after its start (sample 0 for the first
  // dwell, whose prior stands for an epoch there) to the last one in it.
  static std::size_t dwell_epochs(const Context& c, std::size_t j) {
    const TurntableSegment& s = c.trajectory.segments()[j];
    const std::size_t m = c.epoch_samples;
    return ((s.sample_end / m) * m - ((s.sample_begin + m - 1) / m) * m) / m;
  }

  DwellMaps& dwell_maps(const Context& c, std::size_t j, const std::string& attitude) {
    auto it = dwells.find(attitude);
    if (it != dwells.end()) return it->second;
    const Normaliser normaliser(c);
    Pending D(c.np);
    dwell_piece(c, j, c.epoch_samples, D);
    Eigen::MatrixXd Phi;
    Eigen::MatrixXd Qd;
    normaliser.transition(D, Phi, Qd);
    DwellMaps maps;
    maps.predict = identity_map(c.n);
    then_predict(maps.predict, Phi, Qd);
    maps.update = identity_map(c.n);
    then_update(maps.update, normaliser.information(EpochObservations{}));
    RiccatiMap step = maps.update;
    then_predict(step, Phi, Qd);
    maps.powers.push_back(step);
    return dwells.emplace(attitude, std::move(maps)).first->second;
  }

  // The N epochs of dwell j from its first epoch: a prediction, (update, predict)^(N - 1), an update.
  Unit dwell_unit(const Context& c, std::size_t j, std::size_t epochs) {
    std::string attitude;
    append_attitude(attitude, c.trajectory.segments()[j].q_n_b_start);
    DwellMaps& maps = dwell_maps(c, j, attitude);
    Unit unit;
    unit.epochs = epochs;
    unit.map = maps.predict;
    std::size_t count = epochs - 1;
    for (std::size_t bit = 0; count != 0; ++bit, count >>= 1U) {
      if (bit == maps.powers.size()) maps.powers.push_back(compose(maps.powers.back(), maps.powers.back()));
      if (count & 1U) unit.map = compose(unit.map, maps.powers[bit]);
    }
    unit.map = compose(unit.map, maps.update);
    return unit;
  }

  // Rotation j with the dwell samples from the last epoch before it to the first epoch after it.
  Unit rotation_unit(const Context& c, std::size_t j) {
    const std::vector<TurntableSegment>& segments = c.trajectory.segments();
    const TurntableSegment& s = segments[j];
    const std::size_t m = c.epoch_samples;
    // With the program reference the unit starts with the clone taken at the dwell's last epoch.
    const bool program = c.clone_offset >= 0;
    MapSink sink(c, program ? Normaliser(c).clone_map() : identity_map(c.n));
    Pending pending(c.np);
    dwell_piece(c, j - 1, s.sample_begin - (s.sample_begin / m) * m, pending);
    walk_rotation(c, j, pending, sink);
    const std::size_t after = ((s.sample_end + m - 1) / m) * m;
    if (after > s.sample_end) {
      dwell_piece(c, j + 1, after - s.sample_end, pending);
      EpochObservations observations;
      if (program) observations.change = program_change(c, j);
      sink.epoch(pending, observations);
    }
    return Unit{sink.map(), sink.epochs()};
  }

  const Unit& unit(const Context& c, std::size_t j, const std::string& key) {
    const auto it = units.find(key);
    if (it != units.end()) {
      ++statistics.cached_units;
      return it->second;
    }
    ++statistics.computed_units;
    if (units.size() >= kMaxCachedMaps) units.clear();
    if (dwells.size() >= kMaxCachedAttitudes) dwells.clear();
    const TurntableSegment& s = c.trajectory.segments()[j];
    if (s.rotating) return units.emplace(key, rotation_unit(c, j)).first->second;
    if (j == 0 && c.aligned_first_dwell) return units.emplace(key, Unit{identity_map(c.n), 0}).first->second;
    return units.emplace(key, dwell_unit(c, j, dwell_epochs(c, j))).first->second;
  }
};

CachedScorer::CachedScorer(const ScoringModel& model, const ScoringOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->model = model;
  impl_->options = options;
}

CachedScorer::~CachedScorer() = default;
CachedScorer::CachedScorer(CachedScorer&&) noexcept = default;
CachedScorer& CachedScorer::operator=(CachedScorer&&) noexcept = default;

const CachedScorer::Statistics& CachedScorer::statistics() const { return impl_->statistics; }

Prediction CachedScorer::predict(const TurntableTrajectory& trajectory) {
  Impl& impl = *impl_;
  impl.model.require_imu_rate(trajectory.rate_hz());
  ++impl.statistics.predictions;
  std::string context;
  append_value(context, trajectory.rate_hz());
  append_value(context, trajectory.sequence().site.latitude);
  append_value(context, trajectory.sequence().site.height);
  for (Eigen::Index i = 0; i < 3; ++i) append_value(context, trajectory.earth().omega_ie_n(i));
  append_value(context, trajectory.sequence().gravity.surveyed_gravity.value_or(-1.0));
  if (context != impl.context) {
    impl.units.clear();
    impl.dwells.clear();
    impl.histories.clear();
    impl.context = context;
  }
  const Context c(impl.model, trajectory, impl.options);
  check_program_shape(c);
  const std::vector<std::string> keys = impl.unit_keys(c);
  if (keys.empty()) {
    ++impl.statistics.stepwise;
    Recursion recursion(impl.model, trajectory, impl.options);
    return recursion.run();
  }
  // The longest prefix of units a recent prediction shares.
  std::size_t shared = 0;
  const Impl::History* from = nullptr;
  for (const Impl::History& h : impl.histories) {
    std::size_t k = 0;
    while (k < keys.size() && k < h.keys.size() && keys[k] == h.keys[k]) ++k;
    if (k > shared) {
      shared = k;
      from = &h;
    }
  }
  Impl::History history;
  history.keys = keys;
  history.after.reserve(keys.size());
  Eigen::MatrixXd X = normalised_prior(c);  // P0 in normalised coordinates
  std::size_t epochs = 0;
  for (std::size_t j = 0; j < keys.size(); ++j) {
    const Impl::Unit& u = impl.unit(c, j, keys[j]);  // also for the epochs of a shared unit
    if (j < shared) {
      X = from->after[j];
      ++impl.statistics.shared_units;
    } else {
      X = u.map.apply(X);
    }
    epochs += u.epochs;
    history.after.push_back(X);
  }
  if (impl.histories.size() < kPrefixHistories) {
    impl.histories.push_back(std::move(history));
  } else {
    impl.histories[impl.next_history] = std::move(history);
    impl.next_history = (impl.next_history + 1) % kPrefixHistories;
  }
  // The layout's states (the program's clone dropped, as calibrate() drops it).
  const Eigen::VectorXd& S = impl.model.prior_sigma;
  const Eigen::Index n = S.size();
  Prediction p;
  p.covariance = S.asDiagonal() * X.topLeftCorner(n, n) * S.asDiagonal();
  p.covariance = (0.5 * (p.covariance + p.covariance.transpose())).eval();
  const Eigen::LLT<Eigen::MatrixXd> llt(p.covariance);
  if (llt.info() != Eigen::Success || !p.covariance.allFinite()) {
    throw FilterDivergence("design covariance prediction: the covariance is not positive definite");
  }
  p.sigma = p.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  p.epochs = epochs;
  p.duration = trajectory.sample_time(c.first_epoch_sample() + epochs * c.epoch_samples);
  return p;
}

}  // namespace sinscal::design
