#include "sinscal/observability/observability.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/kalman.hpp"
#include "sinscal/observability/coupling.hpp"
#include "sinscal/observability/nominal_linearisation.hpp"

namespace sinscal {

namespace {

// The PWCS condition N(O_j) in N(F_j) is taken to hold when |F_j N_j| / |F_j| is below this.
// The null basis N_j of a dwell's Gramian is accurate to about largest dropped / smallest kept
// singular value (Wedin 1972), 1e-10 or less here; measured residuals: 6e-14 (imupos19 dwells),
// 4e-11 (short.json's 10 s dwells). A violated condition gives residuals of order 1.
constexpr double kPwcsConditionTolerance = 1e-6;

// The observations of one filter epoch, whitened: R^-1/2 H (m x n), in the filter's update order.
Eigen::MatrixXd whitened_observation(const StateLayout& layout, const CalibrationConfig& config) {
  const Eigen::MatrixXd H_v = velocity_observation_matrix(layout) / config.velocity_noise;
  if (config.observe == Observation::velocity) return H_v;
  const Eigen::MatrixXd H_a = attitude_observation_matrix(layout) / config.attitude_noise;
  Eigen::MatrixXd H(H_v.rows() + H_a.rows(), layout.size());
  H << H_v, H_a;
  return H;
}

// Phi = [[A, B], [0, I]] as a dense n x n matrix.
void fill_transition(const Matrix6& A, const NavParamMatrix& B, Eigen::MatrixXd& Phi) {
  Phi.topLeftCorner<NavIdx::size, NavIdx::size>() = A;
  Phi.topRightCorner(NavIdx::size, B.cols()) = B;
}

// Full continuous-time F (n x n) of an error-dynamics block pair.
Eigen::MatrixXd dense_dynamics(const ErrorDynamics& F, int n) {
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
  dense.topLeftCorner<NavIdx::size, NavIdx::size>() = F.F_nn;
  dense.topRightCorner(NavIdx::size, F.F_np.cols()) = F.F_np;
  return dense;
}

// The parameters a model can hold closest to `errors` (least squares in the 12 SPEC parameters; exact
// for the modelled entries), as calibrate() projects its initial estimate.
TriadErrors project_on_model(const TriadStateBlock& block, const TriadErrors& errors) {
  const Eigen::VectorXd theta = block.J_param_state.colPivHouseholderQr().solve(pack(errors));
  const TriadParamVector p = block.J_param_state * theta;
  return unpack(p);
}

// The filter's error dynamics at one IMU interval, with the columns of the real-data terms the
// layout holds (imu_extra_states.hpp) as calibrate() adds them: the compensated sample of the
// nominal raw increments of the interval and its neighbours (`prev`, `next`: the interval itself
// at the ends of the data, as in calibrate()); `span` the time between the neighbours' centres.
ErrorDynamics dynamics_at(const StateLayout& layout, const ErrorModelPoint& point, const ErrorModelPoint& prev,
                          const ErrorModelPoint& next, double span, const ImuParameters& nominal,
                          const ImuExtraErrors& extra) {
  ErrorDynamics F = error_dynamics(layout, point, nominal.gyro, nominal.accelerometer);
  if (!has_imu_extra_groups(layout)) return F;
  SampleWindow window;
  window.dtheta = point.dtheta_meas;
  window.dv = point.dv_meas;
  window.dt = point.dt;
  window.dtheta_prev = prev.dtheta_meas;
  window.dv_prev = prev.dv_meas;
  window.dtheta_next = next.dtheta_meas;
  window.dv_next = next.dv_meas;
  window.span = span;
  const CompensatedSample compensated = compensate_sample(nominal.gyro, nominal.accelerometer, extra, window);
  add_imu_extra_columns(layout, point.C_n_b, imu_extra_jacobian(nominal.accelerometer, extra, compensated, point.dt), F);
  return F;
}

struct CouplingBases {
  Eigen::MatrixXd normalised;  // orthonormal basis of S^-1 D
  Eigen::MatrixXd si;          // orthonormal basis of D
};

// Rank, null space and interpretation of a square-root information factor T (normalised).
SubspaceAnalysis analyse_factor(const Eigen::MatrixXd& T, double effective_rows, const Eigen::VectorXd& scale,
                                const CouplingSubspace& coupling, const CouplingBases& bases,
                                const ObservabilityOptions& options) {
  SubspaceAnalysis a;
  const Eigen::Index n = T.cols();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(T, Eigen::ComputeFullV);
  const Eigen::VectorXd root = svd.singularValues();
  a.decision = numerical_rank(root, effective_rows, options.rank_safety, std::sqrt(options.information_floor));
  a.rank = a.decision.rank;
  a.singular_values = root.cwiseProduct(root);
  const Eigen::Index d = n - a.rank;
  a.null_normalised = svd.matrixV().rightCols(d);

  if (coupling.representable && d > 0) {
    a.coupling_angles_normalised = principal_angles(a.null_normalised, bases.normalised);
    const Eigen::MatrixXd null_si = orthonormal_basis(scale.asDiagonal() * a.null_normalised);
    a.coupling_angles_si = principal_angles(null_si, bases.si);
    const bool small = a.coupling_angles_normalised.maxCoeff() < options.coupling_angle &&
                       a.coupling_angles_si.maxCoeff() < options.coupling_angle;
    a.matches_coupling = d == bases.normalised.cols() && small;
    if (small && d >= bases.normalised.cols()) {
      // Rotate the null basis N within its span: N [U_3 V^T, U_rest] with N^T A = U S V^T puts
      // the best approximations of the analytic directions (zeta = e_x, e_y, e_z) first (orthogonal
      // Procrustes, Golub & Van Loan 2013 sec. 6.4.1).
      const Eigen::Index k = bases.normalised.cols();
      // The analytic directions themselves (not an arbitrary orthonormal basis of them) in
      // normalised coordinates, orthonormalised by the symmetric (Loewdin) factor so that column k
      // stays closest to zeta = e_k.
      const Eigen::MatrixXd A = scale.cwiseInverse().asDiagonal() * coupling.directions;
      const Eigen::JacobiSVD<Eigen::MatrixXd> a_svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
      const Eigen::MatrixXd A_orth = a_svd.matrixU() * a_svd.matrixV().transpose();
      const Eigen::MatrixXd M = a.null_normalised.transpose() * A_orth;
      const Eigen::JacobiSVD<Eigen::MatrixXd> m_svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::MatrixXd rotation(d, d);
      rotation.leftCols(k) = m_svd.matrixU().leftCols(k) * m_svd.matrixV().transpose();
      rotation.rightCols(d - k) = m_svd.matrixU().rightCols(d - k);
      a.null_normalised = (a.null_normalised * rotation).eval();
      a.aligned_to_coupling = true;
    }
  }
  a.participation = a.null_normalised.rowwise().squaredNorm();
  // Readable basis: the coupling directions, then the echelon form of the rest.
  const Eigen::Index k = a.aligned_to_coupling ? bases.normalised.cols() : 0;
  std::vector<Eigen::Index> pivots;
  Eigen::MatrixXd readable(n, d);
  readable.leftCols(k) = a.null_normalised.leftCols(k);
  readable.rightCols(d - k) = echelon_basis(a.null_normalised.rightCols(d - k), &pivots);
  a.unobservable = unit_columns(scale.asDiagonal() * readable);
  a.pivot_states.assign(static_cast<std::size_t>(k), -1);
  for (const Eigen::Index p : pivots) a.pivot_states.push_back(static_cast<int>(p));
  if (a.aligned_to_coupling) {
    // Keep the sign of the analytic direction (zeta = +e_k) rather than the largest-entry rule.
    for (Eigen::Index c = 0; c < k; ++c) {
      if (a.unobservable.col(c).dot(coupling.directions.col(c)) < 0.0) a.unobservable.col(c) *= -1.0;
    }
  }
  return a;
}

// What the PWCS analysis of the dwells needs.
struct DwellContext {
  const TurntableTrajectory& trajectory;
  const StateLayout& layout;
  const ImuParameters& nominal;            // IMU errors of the linearisation point
  const ImuExtraErrors& extra;             // real-data terms of the linearisation point
  const Eigen::VectorXd& scale;            // S = sqrt(diag P0)
  const Eigen::MatrixXd& H_ws;             // R^-1/2 H S
  double filter_interval;                  // D [s]
  const ObservabilityOptions& options;
};

// The Gramian of one dwell (square root), its rank and the PWCS condition.
SegmentObservability analyse_dwell(const DwellContext& c, std::size_t j, const Eigen::MatrixXd& start_transition,
                                   SquareRootInformation& gramian, SquareRootInformation& tom) {
  const int n = c.layout.size();
  const TurntableSegment& s = c.trajectory.segments()[j];
  const ErrorModelPoint point = static_error_model_point(c.trajectory, j, c.nominal);
  // A dwell: the neighbouring intervals are the same (no angular acceleration).
  const Eigen::MatrixXd F =
      dense_dynamics(dynamics_at(c.layout, point, point, point, 2.0 * point.dt, c.nominal, c.extra), n);
  // Normalised coordinates x = S x_n: F_n = S^-1 F S; the exact transition of one filter interval.
  const Eigen::MatrixXd F_n = c.scale.cwiseInverse().asDiagonal() * F * c.scale.asDiagonal();
  const Eigen::MatrixXd Phi_step = (F_n * c.filter_interval).exp();
  SegmentObservability seg;
  seg.step_index = s.step_index;
  seg.t_start = s.t_start;
  seg.t_end = s.t_end;
  seg.epochs =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(s.duration() / c.filter_interval + 1e-9)));
  Eigen::MatrixXd rows = c.H_ws;
  for (std::size_t e = 0; e < seg.epochs; ++e) {
    rows = (rows * Phi_step).eval();  // R^-1/2 H S e^{F_n (e+1) D}
    gramian.add_rows(rows);
    tom.add_rows(rows * start_transition);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(gramian.factor(), Eigen::ComputeFullV);
  const RankDecision r = numerical_rank(svd.singularValues(), static_cast<double>(gramian.rows()),
                                        c.options.rank_safety, std::sqrt(c.options.information_floor));
  seg.rank = r.rank;
  if (r.rank < n) {
    const Eigen::MatrixXd N_j = svd.matrixV().rightCols(n - r.rank);
    const double F_norm = Eigen::JacobiSVD<Eigen::MatrixXd>(F_n).singularValues()(0);
    const Eigen::MatrixXd FN = F_n * N_j;
    seg.condition_residual = Eigen::JacobiSVD<Eigen::MatrixXd>(FN).singularValues()(0) / F_norm;
  }
  seg.condition_holds = seg.condition_residual <= kPwcsConditionTolerance;
  return seg;
}

// Every dwell, the SOM (the dwells stacked) and the TOM of the dwells (with their transitions from t0).
PwcsAnalysis analyse_dwells(const DwellContext& c, const std::vector<Eigen::MatrixXd>& start_transitions,
                            const CouplingSubspace& coupling, const CouplingBases& bases) {
  const int n = c.layout.size();
  PwcsAnalysis pwcs;
  SquareRootInformation som(n);
  SquareRootInformation tom(n);
  double rows = 0.0;
  pwcs.condition_holds = true;
  const std::vector<TurntableSegment>& segments = c.trajectory.segments();
  for (std::size_t j = 0; j < segments.size(); ++j) {
    if (segments[j].rotating) continue;
    SquareRootInformation gramian(n);
    const SegmentObservability seg = analyse_dwell(c, j, start_transitions[j], gramian, tom);
    pwcs.condition_holds = pwcs.condition_holds && seg.condition_holds;
    som.add(gramian);
    rows += static_cast<double>(gramian.rows());
    pwcs.segments.push_back(seg);
  }
  pwcs.som = analyse_factor(som.factor(), rows, c.scale, coupling, bases, c.options);
  pwcs.tom = analyse_factor(tom.factor(), rows, c.scale, coupling, bases, c.options);
  return pwcs;
}

}  // namespace

ObservabilityReport analyse_observability(const TurntableTrajectory& trajectory, const CalibrationConfig& config,
                                          const ObservabilityOptions& options) {
  if (!(config.filter_rate_hz > 0.0)) throw std::invalid_argument("observability: the filter rate must be positive");
  if (config.filter_rate_hz > trajectory.rate_hz() * (1.0 + 1e-12)) {
    throw std::invalid_argument("observability: the filter rate exceeds the IMU rate");
  }
  if (!(config.velocity_noise > 0.0) ||
      (config.observe == Observation::velocity_attitude && !(config.attitude_noise > 0.0))) {
    throw std::invalid_argument("observability: the observation noise must be positive");
  }

  ObservabilityReport report;
  // The calibrator's layout: the SPEC triads and the optional groups the config turns on
  // (calibration_layout; the real-data terms of issue 9 with their F_np columns below).
  report.layout = calibration_layout(config);
  const StateLayout& layout = report.layout;
  const int n = layout.size();
  const int np = layout.parameter_size();
  report.observe = config.observe;
  report.filter_rate_hz = config.filter_rate_hz;
  report.duration = trajectory.duration();
  report.samples = trajectory.sample_count();

  const Eigen::MatrixXd P0 = prior_covariance(layout, config);
  if (!P0.isDiagonal() || !(P0.diagonal().minCoeff() > 0.0)) {
    throw std::invalid_argument("observability: every prior sigma must be positive");
  }
  report.scale = P0.diagonal().cwiseSqrt();
  const Eigen::VectorXd& scale = report.scale;

  const CouplingSubspace coupling = common_misalignment_directions(layout, trajectory.at(0.0).C_n_b);
  report.coupling_representable = coupling.representable;
  CouplingBases bases;
  if (coupling.representable) {
    report.coupling_directions = unit_columns(coupling.directions);
    for (Eigen::Index c = 0; c < 3; ++c) {
      if (report.coupling_directions.col(c).dot(coupling.directions.col(c)) < 0.0) {
        report.coupling_directions.col(c) *= -1.0;
      }
    }
    bases.normalised = orthonormal_basis(scale.cwiseInverse().asDiagonal() * coupling.directions);
    bases.si = orthonormal_basis(coupling.directions);
  }

  // Whitened and normalised observation rows: R^-1/2 H S.
  const Eigen::MatrixXd H_w = whitened_observation(layout, config);
  const Eigen::MatrixXd H_ws = H_w * scale.asDiagonal();

  // ---- 1 and 4: one sweep over the trajectory at the IMU rate ----
  // The nominal IMU errors: the config's initial estimate projected on the model, as calibrate()
  // starts from it (zero by default).
  ImuParameters nominal;
  nominal.gyro = project_on_model(layout.gyro(), config.gyro_initial);
  nominal.accelerometer = project_on_model(layout.accelerometer(), config.accel_initial);
  const ImuExtraErrors& extra = config.extra_initial;  // the terms' linearisation point (as calibrate())
  TransitionAccumulator interval(np);
  Matrix6 A_total = Matrix6::Identity();  // Phi(t_k, t_0) = [[A_total, B_total], [0, I]]
  NavParamMatrix B_total = NavParamMatrix::Zero(NavIdx::size, np);
  Eigen::MatrixXd Phi_total = Eigen::MatrixXd::Identity(n, n);
  SquareRootInformation information(n);

  ErrorStateKalman kf(n);
  kf.set_covariance(P0);
  const Matrix3 R_v = Matrix3::Identity() * (config.velocity_noise * config.velocity_noise);
  const Matrix3 R_a = Matrix3::Identity() * (config.attitude_noise * config.attitude_noise);
  Eigen::VectorXd q_param_rate = Eigen::VectorXd::Zero(np);  // as in calibrate()
  for (int i = 0; i < 3; ++i) {
    q_param_rate(layout.gyro().offset - NavIdx::size + i) = config.gyro_bias_random_walk * config.gyro_bias_random_walk;
    q_param_rate(layout.accelerometer().offset - NavIdx::size + i) =
        config.accel_bias_random_walk * config.accel_bias_random_walk;
  }
  Matrix6 Qd_nav = Matrix6::Zero();
  const double filter_interval = 1.0 / config.filter_rate_hz;
  double since_update = 0.0;

  const std::vector<TurntableSegment>& segments = trajectory.segments();
  // Phi(t_start of segment j, t0), normalised (S^-1 Phi S), for the PWCS total observability matrix.
  std::vector<Eigen::MatrixXd> segment_start_transition(segments.size());
  segment_start_transition[0] = Eigen::MatrixXd::Identity(n, n);
  // The real-data terms need the neighbouring intervals (calibrate() reads one sample ahead).
  const bool extras = has_imu_extra_groups(layout);
  const std::size_t samples = trajectory.sample_count();
  ErrorModelPoint point = nominal_error_model_point(trajectory, 1, nominal);
  ErrorModelPoint previous = point;
  ErrorModelPoint ahead;
  for (std::size_t k = 1; k <= samples; ++k) {
    if (k > 1) {
      previous = point;
      point = extras ? ahead : nominal_error_model_point(trajectory, k, nominal);
    }
    const bool have_ahead = extras && k < samples;
    if (have_ahead) ahead = nominal_error_model_point(trajectory, k + 1, nominal);
    if (extras) {
      const ErrorModelPoint& next = have_ahead ? ahead : point;
      const double span = point.dt + (have_ahead ? ahead.dt : 0.0);
      interval.add_step(dynamics_at(layout, point, previous, next, span, nominal, extra), point.dt);
    } else {
      interval.add_step(error_dynamics(layout, point, nominal.gyro, nominal.accelerometer), point.dt);
    }
    if (options.covariance_analysis) Qd_nav.noalias() += nav_process_noise(point.C_n_b, config.noise) * point.dt;
    since_update += point.dt;

    // The calibrator's epoch rule (filter/calibrator.cpp).
    if (since_update >= filter_interval - 0.5 * point.dt) {
      ++report.epochs;
      const Matrix6 A_new = interval.A() * A_total;
      NavParamMatrix B_new = interval.B();
      B_new.noalias() += interval.A() * B_total;
      A_total = A_new;
      B_total = B_new;
      fill_transition(A_total, B_total, Phi_total);
      information.add_rows(H_w * Phi_total * scale.asDiagonal());

      if (options.covariance_analysis) {
        kf.predict(interval.A(), interval.B(), Qd_nav, q_param_rate * since_update);
        // As calibrate(): velocity, then attitude, selection-form Joseph updates. The residual is
        // zero (no data) and no gate (nothing to reject).
        kf.update_selected(NavIdx::dv, Vector3::Zero(), R_v, 0.0);
        if (config.observe == Observation::velocity_attitude) {
          kf.update_selected(NavIdx::att, Vector3::Zero(), R_a, 0.0);
        }
      }
      interval.reset();
      Qd_nav.setZero();
      since_update = 0.0;
    }
    const std::size_t segment = trajectory.segment_of_sample(k);
    if (options.pwcs && k == segments[segment].sample_end && segment + 1 < segments.size()) {
      // Phi(t_k, t0) = Phi(t_k, t_last_epoch) Phi(t_last_epoch, t0).
      const Matrix6 A_now = interval.A() * A_total;
      NavParamMatrix B_now = interval.B();
      B_now.noalias() += interval.A() * B_total;
      Eigen::MatrixXd Phi_now = Eigen::MatrixXd::Identity(n, n);
      fill_transition(A_now, B_now, Phi_now);
      segment_start_transition[segment + 1] = scale.cwiseInverse().asDiagonal() * Phi_now * scale.asDiagonal();
    }
    if (options.covariance_analysis && k == segments[segment].sample_end) {
      SigmaRecord record;
      record.step_index = segments[segment].step_index;
      record.t = trajectory.sample_time(k);
      record.sigma = kf.P().diagonal().cwiseMax(0.0).cwiseSqrt();
      report.covariance.history.push_back(record);
    }
  }
  report.information = analyse_factor(information.factor(), static_cast<double>(information.rows()), scale,
                                      coupling, bases, options);

  if (options.covariance_analysis) {
    kf.require_healthy("observability covariance analysis");
    CovarianceAnalysis& c = report.covariance;
    c.covariance = kf.P();
    c.prior_sigma = scale;
    c.predicted_sigma = c.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    c.degree_of_observability = c.prior_sigma.cwiseQuotient(c.predicted_sigma);
    const auto spec_sigma = [&](const TriadStateBlock& block) {
      const Eigen::MatrixXd P_block = c.covariance.block(block.offset, block.offset, block.size, block.size);
      const TriadParamVector var = (block.J_param_state * P_block * block.J_param_state.transpose()).diagonal();
      return unpack(var.cwiseMax(0.0).cwiseSqrt());
    };
    c.parameter_sigma.gyro = spec_sigma(layout.gyro());
    c.parameter_sigma.accelerometer = spec_sigma(layout.accelerometer());
    c.extra_sigma = imu_extra_from_state(layout, c.predicted_sigma, ImuExtraErrors{});
  }

  // ---- 2: PWCS / SOM over the dwells ----
  for (const TurntableSegment& s : segments) {
    if (!s.rotating) ++report.static_segments;
  }
  if (options.pwcs && report.static_segments > 0) {
    const DwellContext context{trajectory, layout, nominal, extra, scale, H_ws, filter_interval, options};
    report.pwcs = analyse_dwells(context, segment_start_transition, coupling, bases);
  }
  return report;
}

}  // namespace sinscal
