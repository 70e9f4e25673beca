// The predicted covariance of a turntable sequence, fast enough to score thousands of candidate
// programs: the calibration filter's covariance recursion (ErrorStateKalman predict / update with the
// config's Q, R and P0, no data) along the nominal trajectory (nominal_linearisation.hpp), computed
//
//   in dwells, exactly and in closed form: F is constant, so the transition of one filter interval D
//     is Phi = exp(F D) (Van Loan 1978: exp([[F_nn, I], [0, 0]] D) gives exp(F_nn D) and
//     int_0^D exp(F_nn s) ds, and B = (that integral) F_np) and the process noise Qd = Q_c D (the
//     filter's sum of Q_c dt over the interval). The N epochs of a dwell (predict, then the velocity
//     and attitude updates with the information G = H^T R^-1 H) are the N-fold composition of one
//     Riccati map, done by doubling in O(log N) compositions: the map
//         X -> Q + A X (I + G X)^-1 A^T        (update, then predict)
//     is closed under composition, (A2, G2, Q2) after (A1, G1, Q1) being
//         A = A2 W A1,  G = G1 + A1^T G2 W A1,  Q = Q2 + A2 W Q1 A2^T,  W = (I + Q1 G2)^-1
//     (the structure-preserving doubling algorithm, Chu, Fan & Lin 2005, Linear Algebra Appl. 396;
//     Anderson & Moore 1979 sec. 6.7 for the Riccati doubling), so X after N - 1 maps is N - 1 in
//     binary: ~2 log2 N compositions of n x n matrices instead of N predicts and updates;
//   in rotations, with a coarser step: F at the middle of sub-intervals of at most
//     `rotation_substep` seconds or `rotation_substep_angle` of table rotation (the middle sample's,
//     or the mean of the two middle samples'), accumulated with the filter's TransitionAccumulator,
//     and the updates of `rotation_update_epochs` filter epochs lumped into one with R divided by
//     their number (the same information; the error of lumping is second order in the state's
//     change over the group). The samples next to a kink of the rate profile (start, stop, ramp
//     ends) are taken one by one and their epochs are not lumped: the angular acceleration there
//     is what the size effect of the real-data terms sees. tests/design/test_scorer.cpp checks
//     the whole against analyse_observability's covariance analysis at the full rate.
//
// With the program reference (commanded_program.hpp, commanded_transition.hpp; ScoringModel::
// program_angle_sigma) the velocity is observed in the dwells only, the attitude error at the last
// epoch of each dwell is copied into a clone (three more states, after the layout's, as calibrate()
// appends them), and the first epoch at or after the end of each rotation observes the commanded
// change r = phi1 - L_n phi0 (H = [I at the attitude, -L_n at the clone], R = angle_sigma^2 (I +
// d d^T) with d the rotation axis in n there). A rotation that ends on an epoch is observed at
// that epoch, one filter interval before calibrate()'s first epoch at rest (the attitude error
// moves by the gyro bias over 0.1 s meanwhile: far below any angle sigma). As calibrate_with_program
// runs, the first dwell is the coarse alignment's (no_reference.hpp): the filter starts at its last
// epoch with the alignment's attitude prior (nominal_alignment over the dwell, aligned_prior) and the
// first dwell observes nothing else (ScoringModel::program_alignment; unset, the filter runs from
// t = 0 with the config's prior, as the observability analysis does).
//
// Everything is in normalised coordinates x_n = S^-1 x (S = sqrt(diag P0)), where the information
// of a velocity observation (1e8 per (m/s)^2) and the prior of a gyro bias (1e-13 (rad/s)^2) meet
// at order one.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/filter_model.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/turntable.hpp"

namespace sinscal::design {

/// The calibration filter's model (filter_model.hpp), with the program reference's alignment.
struct ScoringModel : FilterModel {
  // With the program reference: the config of the coarse alignment over the first dwell (above).
  std::optional<CalibrationConfig> program_alignment;
};

/// The scoring model of the calibration filter `config` describes (filter_model with a positive
/// prior; an estimated table lever arm adds its block -C_n_b [omega_nb_b x] to the velocity
/// observations while the table turns, observation_models.hpp). Throws FilterModelError on bad
/// settings (filter_model) and std::invalid_argument on an initial estimate other than zero (the
/// scorer linearises about zero sensor errors).
/// `program_angle_sigma` (optional, [rad]): the program reference as calibrate() runs it for
/// reference_kind "program" (config.observe must be velocity; a non-positive sigma is refused).
ScoringModel scoring_model(const CalibrationConfig& config, std::optional<double> program_angle_sigma = std::nullopt);

/// The coarser step of rotations (see the file comment).
struct ScoringOptions {
  double rotation_substep = 0.1;              // longest sub-interval of a rotation [s]
  double rotation_substep_angle = 0.0349066;  // ... or of at most this table rotation [rad] (2 deg)
  int rotation_update_epochs = 5;             // filter epochs lumped into one update in a rotation
};

/// The predicted covariance at the end of the sequence (after the last filter epoch).
struct Prediction {
  Eigen::MatrixXd covariance;   // n x n, SI
  Eigen::VectorXd sigma;        // sqrt of its diagonal, SI
  std::size_t epochs = 0;       // filter epochs of the full-rate filter
  double duration = 0.0;        // time of the last filter epoch [s]
};

/// The covariance recursion over `trajectory`. Throws FilterModelError if the filter rate exceeds
/// the IMU rate, std::invalid_argument if, with the program reference, two rotations follow each
/// other without a dwell; FilterDivergence if the covariance stops being positive definite.
Prediction predict_covariance(const ScoringModel& model, const TurntableTrajectory& trajectory,
                              const ScoringOptions& options = {});

/// predict_covariance for many trajectories that share dwells and turns (the candidates of a
/// search), cutting a trajectory into units that start and end at filter epochs: each dwell's epochs
/// (its first to its last), and each rotation with the dwell samples around it from the last epoch
/// before it to the first one after it. A unit is one Riccati map (A, G, Q) in normalised
/// coordinates, the composition of its predictions and updates (compose() with G = 0 for a
/// prediction, A = I and Q = 0 for an update), and is determined by what the key holds: the
/// attitude at its start, the rotation (frame, axis, angle, rate profile, samples) and the phase of
/// the epochs, or the dwell's attitude and its number of epochs. The maps are cached (a dwell's
/// (update, predict)^(2^i) per attitude), so that a candidate costs one application of each unit's
/// map, X -> Q + A X (I + G X)^-1 A^T, and none for the units at its start that a recent candidate
/// shares (their covariances are kept). Exact: the same recursion as predict_covariance, rearranged
/// (tests/design/test_scorer.cpp: 1e-9 relative); attitudes that agree to 1e-9 in every DCM entry
/// share the maps of the first one seen. A trajectory without that shape (a rotation first or last,
/// a dwell shorter than two filter intervals) is scored by predict_covariance.
class CachedScorer {
 public:
  explicit CachedScorer(const ScoringModel& model, const ScoringOptions& options = {});
  ~CachedScorer();
  CachedScorer(CachedScorer&&) noexcept;
  CachedScorer& operator=(CachedScorer&&) noexcept;

  /// As predict_covariance(model, trajectory, options).
  Prediction predict(const TurntableTrajectory& trajectory);

  struct Statistics {
    std::size_t predictions = 0;     // predict() calls
    std::size_t stepwise = 0;        // ... scored by predict_covariance
    std::size_t computed_units = 0;  // unit maps computed
    std::size_t cached_units = 0;    // unit maps found in the cache
    std::size_t shared_units = 0;    // units whose covariance came from a recent prediction
  };
  const Statistics& statistics() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One triple (A, G, Q) of the Riccati map X -> Q + A X (I + G X)^-1 A^T (exposed for the tests).
struct RiccatiMap {
  Eigen::MatrixXd A;
  Eigen::MatrixXd G;
  Eigen::MatrixXd Q;
  Eigen::MatrixXd apply(const Eigen::MatrixXd& X) const;
};

/// `second` after `first` (see the file comment).
RiccatiMap compose(const RiccatiMap& first, const RiccatiMap& second);
/// The map applied `count` >= 1 times, by doubling.
RiccatiMap power(const RiccatiMap& map, std::size_t count);

}  // namespace sinscal::design
