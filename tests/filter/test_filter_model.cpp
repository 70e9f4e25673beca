// FilterModel: the calibration filter's model built and validated once (filter_model.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <optional>
#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/commanded_transition.hpp"
#include "sinscal/filter/filter_model.hpp"

using namespace sinscal;

namespace {

// The problem filter_model reports for `config` (and `options`), or nullopt if it accepts them.
std::optional<FilterModelProblem> problem_of(const CalibrationConfig& config, const FilterModelOptions& options = {}) {
  try {
    filter_model(config, options);
  } catch (const FilterModelError& e) {
    return e.problem();
  }
  return std::nullopt;
}

// The first sample at which the time since the last epoch, accumulated sample by sample as the
// replay does, makes an epoch due.
std::size_t first_due_sample(const FilterModel& model, double dt) {
  double since = 0.0;
  for (std::size_t k = 1;; ++k) {
    since += dt;
    if (model.epoch_due(since, dt)) return k;
  }
}

}  // namespace

TEST_CASE("filter model: bad settings give the typed error", "[filter_model]") {
  const CalibrationConfig good;
  CHECK_FALSE(problem_of(good).has_value());

  CalibrationConfig config = good;
  config.filter_rate_hz = 0.0;
  CHECK(problem_of(config) == FilterModelProblem::filter_rate);
  config.filter_rate_hz = std::nan("");
  CHECK(problem_of(config) == FilterModelProblem::filter_rate);

  config = good;
  config.noise.velocity_observation = 0.0;
  CHECK(problem_of(config) == FilterModelProblem::observation_noise);
  config = good;
  config.noise.attitude_observation = -1.0;
  CHECK(problem_of(config) == FilterModelProblem::observation_noise);
  // The attitude's noise does not matter when only the velocity is observed.
  config.observe = Observation::velocity;
  CHECK_FALSE(problem_of(config).has_value());

  // The program reference observes the velocity, with a positive angle sigma.
  FilterModelOptions program;
  program.program_angle_sigma = 1e-4;
  CHECK(problem_of(good, program) == FilterModelProblem::program_observation);
  config = good;
  config.observe = Observation::velocity;
  CHECK_FALSE(problem_of(config, program).has_value());
  program.program_angle_sigma = 0.0;
  CHECK(problem_of(config, program) == FilterModelProblem::program_sigma);

  // A zero prior sigma: fine for the filter, not for the analyses that normalise by the prior.
  config = good;
  config.prior.gyro.bias = 0.0;
  CHECK_FALSE(problem_of(config).has_value());
  FilterModelOptions analysis;
  analysis.positive_prior = true;
  CHECK(problem_of(config, analysis) == FilterModelProblem::prior);

  // The IMU rate is the trajectory's or the data's: checked on the built model.
  const FilterModel model = filter_model(good);
  CHECK_NOTHROW(model.require_imu_rate(good.filter_rate_hz));
  try {
    model.require_imu_rate(0.5 * good.filter_rate_hz);
    FAIL("a filter rate above the IMU rate was accepted");
  } catch (const FilterModelError& e) {
    CHECK(e.problem() == FilterModelProblem::filter_rate_above_imu);
  }

  // The consumer's name leads the message; the error is an invalid_argument for older callers.
  analysis.context = "design";
  CHECK_THROWS_WITH(filter_model(config, analysis), "design: every prior sigma must be positive");
  CHECK_THROWS_AS(filter_model(config, analysis), std::invalid_argument);
}

TEST_CASE("filter model: the layout, prior and noise of the settings", "[filter_model]") {
  CalibrationConfig config;
  config.observe = Observation::velocity;
  config.extra_terms.size_effect = true;
  config.noise.gyro_bias_random_walk = 1e-9;
  config.noise.accel_bias_random_walk = 1e-7;
  config.prior.attitude_sigma_n = Vector3(1e-4, 2e-4, 3e-4);
  FilterModelOptions options;
  options.program_angle_sigma = 1e-4;
  const FilterModel model = filter_model(config, options);

  const StateLayout layout = calibration_layout(config);
  CHECK(model.layout.names() == layout.names());
  // The replay's layout: the layout's states, then the program's clone.
  const StateGroup* clone = model.program_clone();
  REQUIRE(clone != nullptr);
  CHECK(clone->name == kProgramCloneGroup);
  CHECK(clone->offset == layout.size());
  CHECK(model.replay_layout.size() == layout.size() + 3);
  CHECK(filter_model(config).program_clone() == nullptr);

  // The prior is prior_covariance's, exactly; the clone's is the attitude sigma's.
  const Eigen::MatrixXd P0 = prior_covariance(model.replay_layout, config);
  CHECK(model.prior == P0);
  CHECK(model.prior_sigma == P0.diagonal().head(layout.size()).cwiseSqrt());
  const double clone_variance = config.prior.attitude_sigma * config.prior.attitude_sigma;
  CHECK(model.prior.diagonal().segment<3>(clone->offset) == Eigen::Vector3d::Constant(clone_variance));

  // The random walks sit on the bias states only.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.replay_layout.size());
  q.segment<3>(layout.gyro().bias_offset()).setConstant(1e-9 * 1e-9);
  q.segment<3>(layout.accelerometer().bias_offset()).setConstant(1e-7 * 1e-7);
  CHECK(model.q_param_rate == q);
  CHECK(model.isotropic_noise);
}

TEST_CASE("filter model: the epoch rule sample by sample and at a constant rate agree", "[filter_model]") {
  CalibrationConfig config;
  for (const double imu_rate : {100.0, 128.0, 200.0, 400.0}) {
    for (const double filter_rate : {1.0, 7.0, 10.0, 30.0, 33.0, 64.0, imu_rate}) {
      if (filter_rate > imu_rate) continue;
      config.filter_rate_hz = filter_rate;
      const FilterModel model = filter_model(config);
      const double dt = 1.0 / imu_rate;
      INFO("IMU " << imu_rate << " Hz, filter " << filter_rate << " Hz");
      CHECK(model.epoch_samples(dt) == first_due_sample(model, dt));
    }
  }
}
