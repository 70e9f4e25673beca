#include "sinscal/observability/observability.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "sinscal/filter/commanded_program.hpp"
#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/filter_model.hpp"
#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/kalman.hpp"
#include "sinscal/filter/observation_models.hpp"
#include "sinscal/filter/replay.hpp"
#include "sinscal/observability/coupling.hpp"
#include "sinscal/observability/nominal_linearisation.hpp"

namespace sinscal {

namespace {

// The PWCS condition N(O_j) in N(F_j) is taken to hold when |F_j N_j| / |F_j| is below this.
// The null basis N_j of a dwell's Gramian is accurate to about largest dropped / smallest kept
// singular value (Wedin 1972), 1e-10 or less here; measured residuals: 6e-14 (imupos19 dwells),
// 4e-11 (short.json's 10 s dwells). A violated condition gives residuals of order 1.
constexpr double kPwcsConditionTolerance = 1e-6;

// The observations of one filter epoch at rest on a dwell, whitened: R^-1/2 H (m x n), in the
// filter's update order (observation_models.hpp; the residuals do not enter).
Eigen::MatrixXd whitened_observation(const StateLayout& layout, const CalibrationConfig& config) {
  const int n = layout.size();
  const Eigen::MatrixXd H_v = zero_velocity_observation(Vector3::Zero(), config.noise.velocity_observation).whitened_H(n);
  if (config.observe == Observation::velocity) return H_v;
  const Eigen::MatrixXd H_a =
      reference_attitude_observation(Matrix3::Identity(), Matrix3::Identity(), config.noise.attitude_observation)
          .whitened_H(n);
  Eigen::MatrixXd H(H_v.rows() + H_a.rows(), n);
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

// The replay's interval on the nominal trajectory: the point and, with the real-data terms, the
// compensated sample of the nominal raw increments of the interval and its neighbours
// (nominal_sample_window). The navigation velocity is zero (the IMU is held at the site).
ReplayInterval nominal_interval(const ErrorModelPoint& point, const ErrorModelPoint& prev, const ErrorModelPoint* next,
                                const ClosedLoopEstimate& estimate, bool extras) {
  ReplayInterval interval;
  interval.point = point;
  if (extras) {
    interval.compensated = compensate_sample(estimate.gyro(), estimate.accelerometer(), estimate.extra(),
                                             nominal_sample_window(prev, point, next));
    interval.dtheta_b = interval.compensated->dtheta_b;
  } else {
    interval.dtheta_b = compensate_increment(estimate.gyro(), point.dtheta_meas, point.dt);
  }
  return interval;
}

ImuParameters nominal_parameters(const ClosedLoopEstimate& estimate) {
  ImuParameters nominal;
  nominal.gyro = estimate.gyro();
  nominal.accelerometer = estimate.accelerometer();
  return nominal;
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
  const ClosedLoopEstimate& estimate;      // the linearisation point (the replay's estimate)
  bool extras;                             // the layout holds real-data terms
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
  const ErrorModelPoint point = static_error_model_point(c.trajectory, j, nominal_parameters(c.estimate));
  // A dwell: the neighbouring intervals are the same (no angular acceleration).
  const ReplayInterval interval = nominal_interval(point, point, &point, c.estimate, c.extras);
  const Eigen::MatrixXd F = dense_dynamics(interval_dynamics(c.layout, interval, c.estimate), n);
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

// What the sweep over the nominal trajectory leaves for sections 1 and 2.
struct Sweep {
  SquareRootInformation information;
  // Phi(t_start of segment j, t0), normalised (S^-1 Phi S), for the PWCS total observability matrix.
  std::vector<Eigen::MatrixXd> segment_start_transition;
};

// Phi(t, t0) = [[A, B], [0, I]] from the epoch transitions: Phi <- Phi_step Phi.
void chain_transition(const Matrix6& A_step, const NavParamMatrix& B_step, Matrix6& A, NavParamMatrix& B) {
  const Matrix6 A_new = A_step * A;
  NavParamMatrix B_new = B_step;
  B_new.noalias() += A_step * B;
  A = A_new;
  B = B_new;
}

// The whitened rows R^-1/2 H of the replay's observations at this epoch mapped to t0 by Phi(t_k, t0),
// over the report's first n states; a program's copy (the last three states) by `Phi_clone`, the
// attitude rows of Phi at the epoch the copy was taken.
Eigen::MatrixXd information_rows(const Replay& replay, const Eigen::MatrixXd& Phi_total, const Eigen::MatrixXd* Phi_clone,
                                 int n) {
  const int n_replay = static_cast<int>(Phi_total.cols());
  Eigen::MatrixXd H_w(3 * static_cast<Eigen::Index>(replay.observations().size()), n_replay);
  for (std::size_t o = 0; o < replay.observations().size(); ++o) {
    H_w.middleRows<3>(3 * static_cast<Eigen::Index>(o)) = replay.observations()[o].whitened_H(n_replay);
  }
  Eigen::MatrixXd rows = H_w * Phi_total;
  if (Phi_clone != nullptr) {
    const Eigen::MatrixXd H_clone = H_w.rightCols<3>();
    rows -= H_clone * Phi_total.bottomRows<3>();
    rows += H_clone * *Phi_clone;
  }
  return rows.leftCols(n);
}

// Section 4's result: the replay's final covariance over the report's states.
void finish_covariance(const Replay& replay, ObservabilityReport& report) {
  const StateLayout& layout = report.layout;
  const int n = layout.size();
  replay.filter().require_healthy("observability covariance analysis");
  CovarianceAnalysis& c = report.covariance;
  c.covariance = replay.filter().P().topLeftCorner(n, n);
  c.prior_sigma = report.scale;
  c.predicted_sigma = c.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  c.degree_of_observability = c.prior_sigma.cwiseQuotient(c.predicted_sigma);
  c.parameter_sigma.gyro = spec_sigma(layout.gyro(), c.covariance);
  c.parameter_sigma.accelerometer = spec_sigma(layout.accelerometer(), c.covariance);
  c.extra_sigma = imu_extra_from_state(layout, c.predicted_sigma, ImuExtraErrors{});
}

// Phi(t_k, t0) at a segment's last sample, normalised (S^-1 Phi S): Phi(t_k, t_last_epoch) Phi(t_last_epoch, t0).
Eigen::MatrixXd segment_end_transition(const Replay& replay, const Matrix6& A_total, const NavParamMatrix& B_total,
                                       const Eigen::VectorXd& scale) {
  Matrix6 A_now = A_total;
  NavParamMatrix B_now = B_total;
  chain_transition(replay.transition().A(), replay.transition().B(), A_now, B_now);
  const Eigen::Index n = scale.size();
  Eigen::MatrixXd Phi_now = Eigen::MatrixXd::Identity(n, n);
  fill_transition(A_now, B_now, Phi_now);
  return scale.cwiseInverse().asDiagonal() * Phi_now * scale.asDiagonal();
}

// Sections 1 and 4 in one sweep at the IMU rate: the filter's Replay (the calibration filter's
// steps, observation models and closed loop) along the nominal trajectory with zero residuals, so
// the covariance recursion is calibrate()'s for every layout; at each epoch the whitened rows
// R^-1/2 H of the replay's observation models, mapped to t0 by Phi(t_k, t0), enter the information.
// The rests of the nominal trajectory for a program: consecutive dwells are one rest.
std::vector<RestInterval> dwell_rests(const TurntableTrajectory& trajectory) {
  std::vector<RestInterval> rests;
  bool previous_dwell = false;
  for (const TurntableSegment& s : trajectory.segments()) {
    if (!s.rotating && previous_dwell) {
      rests.back().t_end = s.t_end;
    } else if (!s.rotating) {
      rests.push_back({s.t_start, s.t_end});
    }
    previous_dwell = !s.rotating;
  }
  return rests;
}

// What a program reference observes on the nominal trajectory (ObservabilityOptions::program_angle_sigma;
// empty without one).
CommandedProgramSettings program_settings(const TurntableTrajectory& trajectory, const ObservabilityOptions& options) {
  if (!options.program_angle_sigma) return {};
  const TableProgram table_program = program_of_sequence(trajectory.sequence(), *options.program_angle_sigma);
  return program_observations(table_program, program_transitions(table_program, dwell_rests(trajectory)));
}

// Sections 1 and 4 in one sweep at the IMU rate: the filter's Replay (the calibration filter's
// steps, observation models and closed loop) along the nominal trajectory with zero residuals, so
// the covariance recursion is calibrate()'s for every layout; at each epoch the whitened rows
// R^-1/2 H of the replay's observation models, mapped to t0 by Phi(t_k, t0), enter the information.
// With a program the copy's columns are mapped by Phi_att at the epoch it was taken.
Sweep sweep_trajectory(const TurntableTrajectory& trajectory, const CalibrationConfig& config, const FilterModel& model,
                       const ObservabilityOptions& options, ObservabilityReport& report) {
  const StateLayout& layout = report.layout;
  const int n = layout.size();
  const Eigen::VectorXd& scale = report.scale;
  const bool program = options.program_angle_sigma.has_value();
  const int n_replay = model.replay_layout.size();
  const CommandedProgramSettings settings = program_settings(trajectory, options);
  // linearised at the config's initial estimate, as calibrate() starts
  Replay replay(config, model, false, program ? &settings : nullptr);
  replay.begin_pass(1, model.prior);
  const ImuParameters nominal = nominal_parameters(replay.estimate());
  const bool extras = has_imu_extra_groups(layout);
  Matrix6 A_total = Matrix6::Identity();  // Phi(t_k, t_0) = [[A_total, B_total], [0, I]]
  NavParamMatrix B_total = NavParamMatrix::Zero(NavIdx::size, model.replay_layout.parameter_size());
  Eigen::MatrixXd Phi_total = Eigen::MatrixXd::Identity(n_replay, n_replay);
  // The attitude rows of Phi at the copy's epoch (a program: taken at the start and at every rest epoch).
  Eigen::MatrixXd Phi_clone = Phi_total.middleRows<3>(NavIdx::att);
  if (program) replay.clone_attitude(trajectory.at(0.0).C_n_b);
  const std::vector<TurntableSegment>& segments = trajectory.segments();
  Sweep sweep{SquareRootInformation(n), std::vector<Eigen::MatrixXd>(segments.size())};
  sweep.segment_start_transition[0] = Eigen::MatrixXd::Identity(n, n);
  EpochMeasurements nominal_epoch;
  nominal_epoch.zero_residuals = true;
  const std::size_t samples = trajectory.sample_count();
  // The real-data terms need the neighbouring intervals (calibrate() reads one sample ahead).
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
    ReplayInterval interval =
        nominal_interval(point, previous, have_ahead ? &ahead : nullptr, replay.estimate(), extras);
    interval.t = trajectory.sample_time(k);
    const std::size_t segment = trajectory.segment_of_sample(k);
    if (replay.step(interval)) {
      ++report.epochs;
      chain_transition(replay.epoch_A(), replay.epoch_B(), A_total, B_total);
      fill_transition(A_total, B_total, Phi_total);
      if (program) {
        // As calibrate_with_program: the zero velocity inside the dwells, the attitude for the
        // commanded changes' noise (body-axis angles turn with it).
        nominal_epoch.at_rest = !segments[segment].rotating;
        nominal_epoch.C_n_b_estimate = point.C_n_b;
      }
      replay.observe(nominal_epoch);
      sweep.information.add_rows(information_rows(replay, Phi_total, program ? &Phi_clone : nullptr, n) *
                                 scale.asDiagonal());
      replay.feed_back();  // x stays zero: zero residuals
      if (program && nominal_epoch.at_rest) Phi_clone = Phi_total.middleRows<3>(NavIdx::att);
    }
    if (k != segments[segment].sample_end) continue;
    if (options.pwcs && !program && segment + 1 < segments.size()) {
      sweep.segment_start_transition[segment + 1] = segment_end_transition(replay, A_total, B_total, scale);
    }
    if (options.covariance_analysis) {
      SigmaRecord record;
      record.step_index = segments[segment].step_index;
      record.t = trajectory.sample_time(k);
      record.sigma = replay.filter().P().diagonal().head(n).cwiseMax(0.0).cwiseSqrt();
      report.covariance.history.push_back(record);
    }
  }
  if (options.covariance_analysis) finish_covariance(replay, report);
  return sweep;
}

}  // namespace

ObservabilityReport analyse_observability(const TurntableTrajectory& trajectory, const CalibrationConfig& config,
                                          const ObservabilityOptions& options) {
  FilterModelOptions model_options;
  model_options.program_angle_sigma = options.program_angle_sigma;
  model_options.positive_prior = true;  // the analysis is normalised by the prior
  model_options.context = "observability";
  const FilterModel model = filter_model(config, model_options);
  model.require_imu_rate(trajectory.rate_hz());
  ObservabilityReport report;
  // The calibrator's layout: the SPEC triads and the optional groups the config turns on.
  report.layout = model.layout;
  const StateLayout& layout = report.layout;
  report.observe = config.observe;
  report.filter_rate_hz = config.filter_rate_hz;
  report.duration = trajectory.duration();
  report.samples = trajectory.sample_count();
  report.scale = model.prior_sigma;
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

  // ---- 1 and 4: the replay over the nominal trajectory (no data: zero residuals, no gate) ----
  CalibrationConfig sweep_config = config;
  sweep_config.gate.probability = 0.0;
  const Sweep sweep = sweep_trajectory(trajectory, sweep_config, model, options, report);
  report.information = analyse_factor(sweep.information.factor(), static_cast<double>(sweep.information.rows()),
                                      scale, coupling, bases, options);

  // ---- 2: PWCS / SOM over the dwells ----
  for (const TurntableSegment& s : trajectory.segments()) {
    if (!s.rotating) ++report.static_segments;
  }
  if (options.pwcs && !options.program_angle_sigma && report.static_segments > 0) {
    // In a dwell the table does not turn: the observation rows are constant (a table lever arm's
    // block C_n_b [omega_nb_b x] is zero), R^-1/2 H S of whitened_observation.
    const Eigen::MatrixXd H_ws = whitened_observation(layout, config) * scale.asDiagonal();
    const ClosedLoopEstimate estimate(layout, config);
    const DwellContext context{trajectory, layout, estimate, has_imu_extra_groups(layout), scale, H_ws,
                               model.filter_interval, options};
    report.pwcs = analyse_dwells(context, sweep.segment_start_transition, coupling, bases);
  }
  return report;
}

}  // namespace sinscal
