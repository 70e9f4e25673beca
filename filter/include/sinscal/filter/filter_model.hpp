// The calibration filter's model, built and validated once from the settings: the state layout,
// the prior, the process noise (the sensors' white noise and the parameter random walks), the
// observation noise and the epoch rule. calibrate() (through the Replay), the observability
// analysis (the Replay on the nominal trajectory) and the design scorer (its closed-form
// recursion) take this one value, so that the three covariance recursions cannot drift apart.
//
// With the program reference (commanded_program.hpp) the replay's layout appends the clone of the
// attitude (kProgramCloneGroup, commanded_transition.hpp) after the result's states; the result
// and the analyses report the result's states only.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>

#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/settings.hpp"
#include "sinscal/filter/state_layout.hpp"

namespace sinscal {

/// What is wrong with the settings a filter model is built from.
enum class FilterModelProblem {
  filter_rate,           // not positive
  filter_rate_above_imu, // above the IMU rate (FilterModel::require_imu_rate)
  observation_noise,     // a used observation's 1-sigma not positive
  prior,                 // a prior sigma not positive (FilterModelOptions::positive_prior)
  program_observation,   // the program reference with an attitude observation
  program_sigma,         // the program reference's angle sigma not positive
};

/// The typed error of filter_model (a std::invalid_argument: callers that catch bad settings as
/// such keep working). The message is the sentence without a prefix.
class FilterModelError : public std::invalid_argument {
 public:
  FilterModelError(FilterModelProblem problem, const std::string& message)
      : std::invalid_argument(message), problem_(problem) {}
  FilterModelProblem problem() const { return problem_; }

 private:
  FilterModelProblem problem_;
};

/// What the consumer needs beyond the settings.
struct FilterModelOptions {
  /// Set: the program reference (commanded_program.hpp), each commanded angle known to this
  /// 1-sigma [rad]; the replay's layout holds the clone, the observation is the velocity only.
  std::optional<double> program_angle_sigma;
  /// The covariance analyses work in coordinates normalised by the prior (observability.hpp,
  /// design/scorer.hpp): every prior sigma must then be positive.
  bool positive_prior = false;
  /// Names the consumer at the start of the error messages ("design: ..."); empty: none.
  std::string context;
};

struct FilterModel {
  StateLayout layout{InstallationModel::full};         // the result's states: calibration_layout(config)
  StateLayout replay_layout{InstallationModel::full};  // the layout, with the program's clone last
  Eigen::MatrixXd prior;           // P0 over replay_layout (prior_covariance), SI
  Eigen::VectorXd prior_sigma;     // sqrt(diag P0) over layout, SI
  NavProcessNoise noise;           // the sensors' white noise (ARW / VRW)
  bool isotropic_noise = true;     // Q_c does not depend on the attitude (is_isotropic)
  Eigen::VectorXd q_param_rate;    // random-walk PSD per state of replay_layout, navigation 0 (SI per s)
  Observation observe = Observation::velocity_attitude;
  double velocity_noise = 0.0;     // zero-velocity observation 1-sigma [m/s]
  double attitude_noise = 0.0;     // reference attitude observation 1-sigma [rad]
  double filter_rate_hz = 10.0;    // [Hz]
  double filter_interval = 0.1;    // 1 / filter_rate_hz [s]
  ImuExtraErrors extra;            // initial estimate (linearisation point) of the real-data terms
  std::optional<double> program_angle_sigma;  // FilterModelOptions::program_angle_sigma [rad]

  /// The epoch rule: an epoch when the time since the last one, `since` [s], reaches the filter
  /// interval less half the IMU interval `dt` [s] (so that a filter interval that is a whole
  /// number of IMU intervals gives an epoch every that many samples).
  bool epoch_due(double since, double dt) const { return since >= filter_interval - 0.5 * dt; }
  /// The same rule at a constant IMU interval `dt`: an epoch every this many samples (>= 1).
  std::size_t epoch_samples(double dt) const;
  /// Throws FilterModelError (filter_rate_above_imu) if the filter rate exceeds `imu_rate_hz`.
  void require_imu_rate(double imu_rate_hz) const;
  std::string context;             // FilterModelOptions::context
  /// The program's clone in replay_layout (nullptr without the program reference).
  const StateGroup* program_clone() const;
};

/// The model of the settings. Throws FilterModelError on a non-positive filter rate or observation
/// noise, a program reference with an attitude observation or a non-positive angle sigma, and
/// (options.positive_prior) a non-positive prior sigma.
FilterModel filter_model(const CalibrationConfig& config, const FilterModelOptions& options = {});

/// The variance added to the program's clone when it is taken [rad^2], at least kCloneJitter^2
/// and kCloneRelativeJitter of the attitude's largest variance `attitude_variance` [rad^2]: an
/// exact copy of the attitude rows makes P singular (filter_model.cpp gives the numbers).
double clone_jitter_variance(double attitude_variance);

}  // namespace sinscal
