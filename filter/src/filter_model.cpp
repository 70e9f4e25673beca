#include "sinscal/filter/filter_model.hpp"

#include <algorithm>
#include <cmath>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/commanded_transition.hpp"

namespace sinscal {

namespace {

// Added to the clone's own variance when it is taken: an exact copy of the attitude rows makes P
// singular until the next prediction (the health check factorises P). 1e-9 rad is 2e-4 arcsec,
// 1e-4 of the smallest attitude sigma a table gives, so no observation notices it.
constexpr double kCloneJitter = 1e-9;  // [rad]
// And at least this fraction of the attitude's largest variance: beside a variance of 1 rad^2 (a
// MEMS heading, gyrocompassed) 1e-18 rad^2 is below the round-off of double precision (2e-16 of
// it) and the exact copy is singular again (imucal's Ferraris session lost positive definiteness);
// 1e-10 of it (sigma 1e-5 of the attitude's) is still far below what any observation resolves.
constexpr double kCloneRelativeJitter = 1e-10;  // [-]

// A filter rate this much above the IMU rate is the IMU rate (the rates of a file are rounded).
constexpr double kRateRoundOff = 1e-12;  // [-]

[[noreturn]] void fail(const std::string& context, FilterModelProblem problem, const std::string& sentence) {
  throw FilterModelError(problem, context.empty() ? sentence : context + ": " + sentence);
}

void validate(const CalibrationConfig& config, const FilterModelOptions& options) {
  const std::string& c = options.context;
  if (!(config.filter_rate_hz > 0.0)) fail(c, FilterModelProblem::filter_rate, "the filter rate must be positive");
  if (options.program_angle_sigma && !(*options.program_angle_sigma > 0.0)) {
    fail(c, FilterModelProblem::program_sigma, "the program's angle sigma must be positive");
  }
  if (options.program_angle_sigma && config.observe != Observation::velocity) {
    fail(c, FilterModelProblem::program_observation,
         "a program reference observes the velocity (Observation::velocity)");
  }
  if (!(config.noise.velocity_observation > 0.0) ||
      (config.observe == Observation::velocity_attitude && !(config.noise.attitude_observation > 0.0))) {
    fail(c, FilterModelProblem::observation_noise, "the observation noise must be positive");
  }
}

}  // namespace

std::size_t FilterModel::epoch_samples(double dt) const {
  // The first k with k dt >= interval - dt / 2 (epoch_due), less a round-off margin.
  return static_cast<std::size_t>(std::max(1.0, std::ceil(filter_interval / dt - 0.5 - 1e-9)));
}

void FilterModel::require_imu_rate(double imu_rate_hz) const {
  if (filter_rate_hz > imu_rate_hz * (1.0 + kRateRoundOff)) {
    fail(context, FilterModelProblem::filter_rate_above_imu, "the filter rate exceeds the IMU rate");
  }
}

const StateGroup* FilterModel::program_clone() const { return replay_layout.find_group(kProgramCloneGroup); }

FilterModel filter_model(const CalibrationConfig& config, const FilterModelOptions& options) {
  validate(config, options);
  FilterModel model;
  model.context = options.context;
  model.layout = calibration_layout(config);
  model.replay_layout = model.layout;
  if (options.program_angle_sigma) {
    model.replay_layout.add_group(kProgramCloneGroup, Quantity::attitude,
                                  {std::string(kProgramCloneGroup) + "[0]", std::string(kProgramCloneGroup) + "[1]",
                                   std::string(kProgramCloneGroup) + "[2]"},
                                  Eigen::VectorXd::Constant(3, config.prior.attitude_sigma));
  }
  model.prior = prior_covariance(model.replay_layout, config);
  const int n = model.layout.size();
  model.prior_sigma = model.prior.diagonal().head(n).cwiseSqrt();
  if (options.positive_prior && !(model.prior.diagonal().head(n).minCoeff() > 0.0)) {
    fail(options.context, FilterModelProblem::prior, "every prior sigma must be positive");
  }
  model.noise = config.noise.white_noise();
  model.isotropic_noise = is_isotropic(model.noise);
  // The bias random walks: a random walk of rate s [unit/sqrt(s)] has the PSD s^2.
  model.q_param_rate = Eigen::VectorXd::Zero(model.replay_layout.size());
  model.q_param_rate.segment<3>(model.layout.gyro().bias_offset())
      .setConstant(config.noise.gyro_bias_random_walk * config.noise.gyro_bias_random_walk);
  model.q_param_rate.segment<3>(model.layout.accelerometer().bias_offset())
      .setConstant(config.noise.accel_bias_random_walk * config.noise.accel_bias_random_walk);
  model.observe = config.observe;
  model.velocity_noise = config.noise.velocity_observation;
  model.attitude_noise = config.noise.attitude_observation;
  model.filter_rate_hz = config.filter_rate_hz;
  model.filter_interval = 1.0 / config.filter_rate_hz;
  model.extra = config.initial.extra;
  model.program_angle_sigma = options.program_angle_sigma;
  return model;
}

double clone_jitter_variance(double attitude_variance) {
  return std::max(kCloneJitter * kCloneJitter, kCloneRelativeJitter * attitude_variance);
}

}  // namespace sinscal
