// Observability analysis of a turntable sequence for the calibration filter (docs/observability.md).
//
// The error model is the filter's own: the analysis runs the calibration filter's Replay
// (filter/replay.hpp: the same states, calibration_layout(config); the same error dynamics with the
// real-data terms' columns; the same transition, process noise, observation models, prior and
// closed loop) along the nominal trajectory (nominal_linearisation.hpp) of an IMU whose errors are
// the config's initial estimate (initial.gyro, initial.accel projected on the model and
// initial.extra, as calibrate() starts; zero by default), compensated exactly, with zero residuals.
// The real-data terms' columns come from the compensated sample of each interval's nominal raw
// increments and its neighbours' (their angular acceleration, the size effect); the nominal raw
// increments do not contain the terms' own effect (second order: the columns change by the terms
// times themselves). The table lever arm (term table-lever-arm) enters through the replay's
// zero-velocity observation with its block -C_n_b [omega_nb_b x] (table_lever_arm.hpp), which
// depends on the epoch's attitude and rate: the information rows are the whitened rows of the
// replay's observation models at each epoch.
//
// 1. Information matrix over the whole trajectory, rotations included (deterministic observability:
//    no process noise, no prior):
//        I = sum_k Phi(t_k, t_0)^T H_k^T R^-1 H_k Phi(t_k, t_0)      (filter epochs t_k)
//    normalised by the prior, I_n = S I S with S = P0^{1/2}: an eigenvalue of I_n is the information
//    along a direction in units of the prior information (1: the data alone would halve the prior
//    variance). It is accumulated as its triangular square root (SquareRootInformation) and the
//    rank decided on the singular values of that root (numerical_rank). The unobservable directions
//    x0 (H Phi(t_k, t0) x0 = 0 for all k) are reported at t0, mapped back to SI: d = S d_n / |S d_n|.
// 2. PWCS analysis (Goshen-Meskin & Bar-Itzhack 1992) over the static segments: in a dwell F_j is
//    constant; instead of the Krylov matrix O_j = [H; H F_j; ...; H F_j^(n-1)] (entries from 1 to
//    (7e-5)^29 in these units: its rank cannot be read off) the analysis uses the discrete
//    observability Gramian of the dwell with the exact transition, W_j = sum_k (H e^{F_j k D})^T
//    R^-1 (H e^{F_j k D}) over the dwell's filter epochs (D = 1 / filter_rate_hz), normalised like I.
//    Its null space equals that of O_j (Cayley-Hamilton, and no two eigenvalues of F_j differ by a
//    multiple of 2 pi i / D: they are 0, the Earth rate and the Schuler frequency, all << pi / D).
//    The stripped observability matrix stacks the dwells' square roots: SOM^T SOM = sum_j W_j.
//    Theorem (G-M & B-I 1992): if N(O_j) is contained in N(F_j) for every segment j, then the null
//    space of the total observability matrix equals that of the SOM. The SOM here leaves out the
//    rotations, which are not constant segments: it treats the state as unchanged from one dwell to
//    the next, which holds for N(O_j) states only when the rotations leave them unchanged too. The
//    condition is checked for the dwells and reported. For comparison the analysis also stacks the
//    dwells' blocks with the exact transitions from t0 (rotations included), the total observability
//    matrix of the dwells (TOM): W = sum_j Phi(t_j, t0)^T W_j Phi(t_j, t0).
// 3. Interpretation: principal angles between the null spaces and the analytic common-misalignment
//    subspace (coupling.hpp), in normalised and in SI coordinates.
// 4. Covariance analysis: the replay's covariance recursion (the config's Q, R, P0 at the filter
//    rate, one pass, no gating) along the nominal trajectory: the predicted final 1-sigma of every
//    state and the degree of observability prior sigma / predicted sigma (1: nothing learned).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/turntable.hpp"
#include "sinscal/observability/subspace.hpp"

namespace sinscal {

struct ObservabilityOptions {
  /// The rank threshold on the normalised information (eigenvalues of I_n) is the larger of
  ///   the round-off floor:  (sigma_max * rows * eps * rank_safety)^2, sigma of the square root, and
  ///   information_floor:    a direction whose information is below this fraction of its prior
  ///                         information cannot shrink its prior variance by more than that fraction.
  /// The second covers the truncation of the filter's second-order transition through rotations,
  /// which leaves the exactly unobservable directions with ~1e-7 of their prior information
  /// (docs/observability.md has the numbers behind both defaults).
  double rank_safety = 1e3;
  double information_floor = 1e-2;
  /// Largest principal angle [rad] for which a null space is reported as the coupling subspace and
  /// its basis rotated onto the analytic directions (zeta = e_x, e_y, e_z).
  double coupling_angle = 1e-2;
  bool pwcs = true;                 // also run the PWCS / SOM analysis
  bool covariance_analysis = true;  // also run the covariance recursion
  /// If set: the sequence is the program reference (commanded_program.hpp) with each angle known to
  /// this 1-sigma [rad]: the zero velocity observed inside the dwells only, each commanded motion
  /// between two dwells as an observation of the attitude change (commanded_transition.hpp), as
  /// calibrate_with_program runs (config.observe must be velocity). The information rows of a change,
  /// r = phi(t1) - L_n phi(t0), are H_att Phi(t1, t0') - L_n Phi_att(t0, t0'), the copy's block mapped
  /// by the transition to the end of the rest before. The PWCS analysis (dwells only) is not run.
  std::optional<double> program_angle_sigma;
};

/// The rank analysis of one (normalised, square-root) information matrix.
struct SubspaceAnalysis {
  int rank = 0;
  RankDecision decision;                // on the singular values of the square root
  Eigen::VectorXd singular_values;      // of the normalised information matrix (squares), descending
  Eigen::MatrixXd null_normalised;      // n x (n - rank), orthonormal basis, normalised coordinates
  /// A readable basis of the same subspace in SI state coordinates, unit columns: the analytic
  /// coupling directions first when the subspace contains them (aligned_to_coupling), then the
  /// echelon basis (echelon_basis, normalised coordinates) of the rest: one direction per pivot state.
  Eigen::MatrixXd unobservable;
  std::vector<int> pivot_states;        // the pivot state of each echelon column (-1 for coupling ones)
  Eigen::VectorXd participation;        // per state: |row of null_normalised|^2 in [0, 1] (1: unobservable)
  /// Principal angles [rad] to the analytic coupling subspace, ascending, min(n - rank, 3) of them
  /// (empty if the model cannot represent the coupling).
  Eigen::VectorXd coupling_angles_normalised;
  Eigen::VectorXd coupling_angles_si;
  bool matches_coupling = false;        // n - rank == 3 and every angle below options.coupling_angle
  /// True if the basis was rotated within the null space onto the analytic directions (then
  /// column k of unobservable belongs to zeta = e_k).
  bool aligned_to_coupling = false;
};

/// One dwell of the PWCS analysis.
struct SegmentObservability {
  std::size_t step_index = 0;  // index into TurntableSequence::steps
  double t_start = 0.0;        // [s]
  double t_end = 0.0;          // [s]
  std::size_t epochs = 0;      // filter epochs in the dwell
  int rank = 0;                // of the dwell's Gramian (= rank of O_j)
  /// max |F_j N_j| / |F_j| (2-norms, normalised coordinates) over the dwell's null basis N_j:
  /// the PWCS condition N(O_j) in N(F_j) holds when this is at round-off level.
  double condition_residual = 0.0;
  bool condition_holds = false;
};

struct PwcsAnalysis {
  SubspaceAnalysis som;                      // stripped observability matrix of the dwells
  SubspaceAnalysis tom;                      // the dwells with the transitions from t0 (rotations included)
  std::vector<SegmentObservability> segments;
  bool condition_holds = false;              // for every dwell
};

/// Predicted 1-sigma after a step (users compare rotation schedules with it).
struct SigmaRecord {
  std::size_t step_index = 0;
  double t = 0.0;          // end of the step [s]
  Eigen::VectorXd sigma;   // per state, SI
};

struct CovarianceAnalysis {
  Eigen::VectorXd prior_sigma;             // per state, SI (sqrt of diag P0)
  Eigen::VectorXd predicted_sigma;         // per state at the end, SI
  Eigen::VectorXd degree_of_observability; // prior_sigma / predicted_sigma
  Eigen::MatrixXd covariance;              // final covariance, SI
  ImuParameters parameter_sigma;           // 1-sigma of every SPEC parameter (0 where not estimated)
  ImuExtraErrors extra_sigma;              // 1-sigma of the real-data terms in the layout (0 where not estimated)
  std::vector<SigmaRecord> history;        // at the end of every step
};

struct ObservabilityReport {
  StateLayout layout{InstallationModel::full};
  Observation observe = Observation::velocity_attitude;
  double filter_rate_hz = 0.0;        // [Hz]
  double duration = 0.0;              // [s]
  std::size_t samples = 0;            // IMU intervals
  std::size_t epochs = 0;             // filter epochs
  std::size_t static_segments = 0;
  Eigen::VectorXd scale;              // S = sqrt(diag P0), per state, SI
  bool coupling_representable = false;
  Eigen::MatrixXd coupling_directions;  // n x 3 analytic directions at t0, SI, unit columns
  SubspaceAnalysis information;       // whole trajectory
  PwcsAnalysis pwcs;                  // static segments (empty if options.pwcs is false)
  CovarianceAnalysis covariance;      // (empty if options.covariance_analysis is false)
};

/// Runs the analysis on the filter's model (filter_model.hpp, with a positive prior). Throws
/// FilterModelError for bad settings: a filter rate that is not positive or above the IMU rate, a
/// non-positive observation noise or prior sigma, a program reference with the attitude observed.
ObservabilityReport analyse_observability(const TurntableTrajectory& trajectory, const CalibrationConfig& config,
                                          const ObservabilityOptions& options = {});

}  // namespace sinscal
