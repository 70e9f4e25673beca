// The design objective: the largest predicted 1-sigma / target over the parameter states.
//
// Targets per parameter group (Targets): gyro bias, accelerometer bias, scale factors, installation
// entries (or misalignment angles) and, for the real-data terms (optional state groups), a fraction
// of their prior 1-sigma. The navigation states (attitude and velocity error) are not scored.
//
// With velocity-only observations no program observes the common misalignment zeta (coupling.hpp:
// a common small rotation of both installation matrices with the attitude error C_n_b(t0) zeta
// leaves every velocity unchanged). Its three directions would keep every installation sigma near
// its prior whatever the program, so the objective scores the installation after removing the
// common rotation: the state re-referenced so that its common misalignment is zero,
//     x' = Pi x,   Pi = I - D (L D)^-1 L,   P' = Pi P Pi^T,
// with D the three coupling directions (common_misalignment_directions) and L the three rows
// c_axis of misalignment_functional(common): L x' = 0 and Pi D = 0. This is the covariance of the
// installation a user compensates when the body frame is taken to be the one the two triads agree
// on (the common misalignment then belongs to the mounting, which a velocity-only calibration
// cannot see). Biases and scale factors have no component in D and are unchanged. With attitude
// observations (or a model that cannot represent the rotation: lower-triangular) nothing is removed.
//
// The objective compares programs by their group ratios (the largest sigma / target of each group,
// group_ratios) against a baseline's: no group worse than the baseline's first, then the largest
// group ratio, then the geometric mean of the group ratios (Assessment, assessed_better). A group
// within kFloorBand of a floor that no program of the duration can beat (the gyro bias at
// ARW / sqrt(T) with attitude observations) counts as at (1 + kFloorBand) times the floor, so that
// the comparison goes on to the groups a program can still improve.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "sinscal/design/scorer.hpp"

namespace sinscal::design {

/// The kind of a parameter state, which decides its target.
enum class TargetGroup {
  navigation,            // attitude and velocity error: not scored
  gyro_bias,
  gyro_scale_factor,
  gyro_installation,
  accelerometer_bias,
  accelerometer_scale_factor,
  accelerometer_installation,
  real_data_term,        // a state of an optional group
};

const char* to_string(TargetGroup group);

/// Targets of the predicted 1-sigma, SI.
struct Targets {
  double gyro_bias = 2.42406840554768e-08;       // [rad/s] (0.005 deg/h)
  double accelerometer_bias = 2.941995e-05;      // [m/s^2] (3 ug)
  double scale_factor = 2e-6;                    // [-] (2 ppm)
  double installation = 4.84813681109536e-06;    // [rad] (1 arcsec)
  double real_data_prior_fraction = 0.1;         // real-data terms: this fraction of their prior [-]
};

/// The group of every state of a layout.
std::vector<TargetGroup> target_groups(const StateLayout& layout);

/// A scored prediction.
struct Score {
  Eigen::VectorXd sigma;         // per state, SI, after removing the common misalignment if removed
  Eigen::VectorXd target;        // per state, SI (0 for navigation states)
  Eigen::VectorXd ratio;         // sigma / target (0 for navigation states)
  double worst_ratio = 0.0;      // the objective: max ratio
  int worst_state = -1;          // its state index
  bool common_misalignment_removed = false;
  double duration = 0.0;         // time of the last filter epoch [s] (Prediction::duration)
};

/// The groups a design is scored by, in the order of the reports.
inline constexpr TargetGroup kScoredGroups[] = {
    TargetGroup::gyro_bias,          TargetGroup::gyro_scale_factor,          TargetGroup::gyro_installation,
    TargetGroup::accelerometer_bias, TargetGroup::accelerometer_scale_factor, TargetGroup::accelerometer_installation,
    TargetGroup::real_data_term};

/// What holds a group's largest ratio at a floor that no program of the duration can move.
enum class FloorCause {
  none,                  // no bound known
  angle_random_walk,     // gyro bias: sigma_i >= ARW_i / sqrt(T)
  velocity_random_walk,  // accelerometer bias: sigma_i >= VRW_i / sqrt(T)
  angle_random_walk_level,  // gyro bias, velocity only: max_i sigma_i >= ARW sqrt(3 / (T (2 + W T + (W T)^2 / 3)))
};
const char* to_string(FloorCause cause);

/// One group's largest sigma / target and its floor.
struct GroupRatio {
  TargetGroup group = TargetGroup::gyro_bias;
  double ratio = 0.0;   // largest sigma / target over the group's states
  double floor = 0.0;   // lower bound of `ratio` for every program of the same duration (0: none known)
  FloorCause cause = FloorCause::none;
  /// True if `ratio` is within kFloorBand of `floor`.
  bool at_floor() const;
};

/// A group whose ratio is within this fraction above its floor sits at the floor: no program can move
/// it by more, and the objective treats such ratios as equal.
inline constexpr double kFloorBand = 0.05;

/// The largest ratio of every group the layout has (kScoredGroups order) and its floor for a program
/// whose last filter epoch is at `duration` [s]. The floors are those of a perfectly known attitude
/// (gyro bias) or velocity (accelerometer bias) history: a constant bias b in b-frame integrates to
/// C_n_b b t in the attitude (velocity) error while the white noise of the sensor integrates to a
/// random walk of PSD ARW^2 (VRW^2), so the information on b over T is at most T / ARW^2 per axis
/// whatever the rotations (the Cramer-Rao bound of a drift in Brownian motion; Groves 2013
/// sec. 4.4.3 for the random walks); every other unknown and every noisier observation only adds.
/// With velocity observations alone (no program reference) the gyro bias has a tighter floor: with
/// every other unknown known and no accelerometer or velocity noise the velocity history gives the
/// level attitude error phi_h exactly (dv_dot = f_n x phi + known terms, f_n vertical at rest), so
/// that phi_dot = -C_n_b b - omega_ie_n x phi + w (Titterton & Weston 2004 eq. 12.6; w of PSD at
/// least ARW_min^2) observes b through the two level axes, and the heading psi (its start known as
/// well) only through the level part of omega_ie_n x phi, |omega_ie_n| = W (the Earth rate), psi
/// drifting by at most |b| t. The two level rows of the information then have norms at most 1 and
/// 1 + W t, so
///     trace I <= T (2 + W T + (W T)^2 / 3) / ARW_min^2 + sum_i 1 / prior_i^2,
/// and the largest of the three variances is at least 3 / trace I (diag(I^-1)_i >= 1 / I_ii).
/// At imupos19's 2442 s with the default config: 0.284 (the heading seen only through the Earth rate
/// costs nearly sqrt(3/2) over ARW / sqrt(T) = 0.243).
std::vector<GroupRatio> group_ratios(const ScoringModel& model, const Score& score, double duration);

/// The design objective of one program, against the baseline's group ratios (docs/design.md,
/// "Objective"): first no group worse than the baseline's (excess <= allowed_excess + kRatioTie), then the
/// smallest largest group ratio with the ratios at their floor raised to (1 + kFloorBand) times the
/// floor (so that a floor no program moves does not end the comparison), then the smallest geometric
/// mean of the group ratios.
struct Assessment {
  std::vector<GroupRatio> groups;
  double minimax = 0.0;         // max over groups of max(ratio, (1 + kFloorBand) floor)
  double geometric_mean = 0.0;  // of the group ratios
  double excess = 0.0;          // max over groups of ratio / baseline ratio - 1; 0 without a baseline
  double allowed_excess = 0.0;  // what a group may exceed the baseline's by and still be within it
  bool within_baseline() const;
};

/// Ratios of two programs closer than this (relative) count as equal.
inline constexpr double kRatioTie = 1e-3;

/// `baseline` empty: no constraint (excess 0). `allowed_excess` (>= 0): a group within
/// (1 + allowed_excess) times the baseline's counts as within it (0: no group may be worse).
Assessment assess(const std::vector<GroupRatio>& groups, const std::vector<GroupRatio>& baseline,
                  double allowed_excess = 0.0);

/// True if `a` comes before `b` in the objective's order (see Assessment); ties within kRatioTie.
bool assessed_better(const Assessment& a, const Assessment& b);

/// Scores a prediction (see the file comment); `C_n_b0` is the attitude at the start of the program.
Score score_prediction(const ScoringModel& model, const Prediction& prediction, const Targets& targets,
                       const Matrix3& C_n_b0);

/// predict_covariance and score_prediction in one.
Score score_trajectory(const ScoringModel& model, const TurntableTrajectory& trajectory, const Targets& targets,
                       const ScoringOptions& options = {});

}  // namespace sinscal::design
