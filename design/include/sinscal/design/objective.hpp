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
};

/// Scores a prediction (see the file comment); `C_n_b0` is the attitude at the start of the program.
Score score_prediction(const ScoringModel& model, const Prediction& prediction, const Targets& targets,
                       const Matrix3& C_n_b0);

/// predict_covariance and score_prediction in one.
Score score_trajectory(const ScoringModel& model, const TurntableTrajectory& trajectory, const Targets& targets,
                       const ScoringOptions& options = {});

}  // namespace sinscal::design
