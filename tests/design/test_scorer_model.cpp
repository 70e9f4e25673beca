// The design scorer and the observability analysis (the calibration filter's Replay on the nominal
// trajectory) take one FilterModel (filter_model.hpp): the same states, prior, process noise with the
// bias random walks, observation noise and epoch rule give the same covariance.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "sinscal/design/scorer.hpp"
#include "sinscal/filter/filter_model.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/observability/observability.hpp"

using namespace sinscal;
using namespace sinscal::design;

namespace {

// With one-sample rotation steps and no lumping the scorer is the filter's recursion: round-off
// and the filter's second-order transition at 100 Hz remain (tests/design/test_scorer.cpp's
// kExactTolerance, measured there at 1e-9 without the random walks).
constexpr double kExactTolerance = 1e-7;
// With the program reference the scorer observes the change of a turn that ends on an epoch one
// filter interval early (scorer.hpp): measured 2.7e-6 here, the tolerance four times that.
constexpr double kProgramTolerance = 1e-5;
// The bias random walks change the predicted sigma of some parameter by far more than that, so a
// consumer that dropped them (or took another epoch rule's interval) would fail.
constexpr double kRandomWalkEffect = 1e-4;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string sequence_path(const std::string& name) {
  return std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/" + name;
}

// The largest |a / b - 1| over the parameter states.
double largest_parameter_ratio(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double worst = 0.0;
  for (Eigen::Index i = NavIdx::size; i < a.size(); ++i) worst = std::max(worst, std::abs(a(i) / b(i) - 1.0));
  return worst;
}

}  // namespace

TEST_CASE("the scorer and the observability analysis see one filter model", "[filter_model]") {
  const TurntableTrajectory trajectory(io::load_sequence(sequence_path("short.json")));
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.observe = Observation::velocity;
  config.noise.gyro_bias_random_walk = 1e-8;   // [rad/s/sqrt(s)]
  config.noise.accel_bias_random_walk = 1e-5;  // [m/s^2/sqrt(s)]
  ScoringOptions fine;
  fine.rotation_substep = 0.0;
  fine.rotation_update_epochs = 1;
  ObservabilityOptions options;
  options.pwcs = false;

  for (const bool program : {false, true}) {
    INFO((program ? "with" : "without") << " the program reference");
    std::optional<double> angle_sigma;
    if (program) angle_sigma = 0.01 * kDeg;
    options.program_angle_sigma = angle_sigma;
    const ObservabilityReport full = analyse_observability(trajectory, config, options);
    ScoringModel model = scoring_model(config, angle_sigma);
    // The analysis runs the filter from t = 0 with the config's prior (no coarse alignment).
    model.program_alignment.reset();
    CHECK(model.layout.names() == full.layout.names());
    CHECK(model.prior_sigma == full.scale);
    const Prediction fast = predict_covariance(model, trajectory, fine);
    CHECK(fast.epochs == full.epochs);
    const double difference = largest_parameter_ratio(fast.sigma, full.covariance.predicted_sigma);
    WARN("largest relative sigma difference " << difference);
    CHECK(difference < (program ? kProgramTolerance : kExactTolerance));

    // The random walks matter at this size: without them the scorer is far off.
    CalibrationConfig without = config;
    without.noise.gyro_bias_random_walk = 0.0;
    without.noise.accel_bias_random_walk = 0.0;
    ScoringModel still = scoring_model(without, angle_sigma);
    still.program_alignment.reset();
    const Prediction no_walk = predict_covariance(still, trajectory, fine);
    CHECK(largest_parameter_ratio(no_walk.sigma, full.covariance.predicted_sigma) > kRandomWalkEffect);
  }
}
