// The design scorer with the program reference (ScoringModel::program_angle_sigma, issue 30)
// against the full covariance analysis with the same reference (analyse_observability with
// program_angle_sigma: the filter's Replay with the clone, at the IMU rate), and the cached scorer
// against the stepwise recursion.
#include <catch2/catch.hpp>
#include <cmath>
#include <optional>
#include <string>

#include "sinscal/design/objective.hpp"
#include "sinscal/design/scorer.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/observability/observability.hpp"

using namespace sinscal;
using namespace sinscal::design;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kArcsec = kPi / 180.0 / 3600.0;

// As tests/design/test_scorer.cpp's kScorerTolerance (the coarse rotation step, 6.1e-4 measured
// there); the program's change observed one filter interval early where a turn ends on an epoch
// (scorer.hpp) adds the attitude error's motion over 0.1 s, far below it.
constexpr double kScorerTolerance = 2e-3;
// The cached scorer is the same algebra rearranged (test_scorer.cpp's kCachedTolerance).
constexpr double kCachedTolerance = 1e-8;

std::string sequence_path(const std::string& name) {
  return std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/" + name;
}

// A two-axis table's program: body-axis turns of the inner axis (x) and navigation-axis turns of
// the vertical outer axis, each followed by a dwell.
TurntableSequence two_axis_program() {
  TurntableSequence s;
  s.site.latitude = 45.75 * kPi / 180.0;
  s.site.longitude = 126.63 * kPi / 180.0;
  s.site.height = 150.0;
  s.rate_hz = 100.0;
  s.steps.push_back(TurntableStep::dwell(200.0));
  const double rate = 10.0 * kPi / 180.0;
  for (int k = 0; k < 4; ++k) {
    s.steps.push_back(TurntableStep::rotate(RotationAxis::x, RotationFrame::body, kPi / 2.0, rate));
    s.steps.push_back(TurntableStep::dwell(60.0));
    s.steps.push_back(TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, kPi / 2.0, rate));
    s.steps.push_back(TurntableStep::dwell(61.3));  // the turns' ends off the epoch grid
  }
  s.steps.push_back(TurntableStep::rotate(RotationAxis::y, RotationFrame::body, kPi / 2.0, rate));
  s.steps.push_back(TurntableStep::dwell(60.0));
  return s;
}

// The largest |scorer sigma / analysis sigma - 1| over the parameter states.
double largest_parameter_difference(const TurntableTrajectory& trajectory, double angle_sigma) {
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.observe = Observation::velocity;
  ObservabilityOptions options;
  options.pwcs = false;
  options.program_angle_sigma = angle_sigma;
  const ObservabilityReport full = analyse_observability(trajectory, config, options);
  // The analysis runs the filter from t = 0 with the config's prior: so does the scorer without
  // the coarse alignment over the first dwell (scorer.hpp).
  ScoringModel model = scoring_model(config, angle_sigma);
  model.program_alignment.reset();
  const Prediction fast = predict_covariance(model, trajectory);
  REQUIRE(fast.epochs == full.epochs);
  REQUIRE(fast.sigma.size() == full.layout.size());
  double worst = 0.0;
  std::string worst_state;
  for (int i = NavIdx::size; i < full.layout.size(); ++i) {
    const double difference = std::abs(fast.sigma(i) / full.covariance.predicted_sigma(i) - 1.0);
    if (difference > worst) {
      worst = difference;
      worst_state = full.layout.names()[static_cast<std::size_t>(i)];
    }
  }
  WARN("program reference at " << angle_sigma / kArcsec << " arcsec: largest relative sigma difference " << worst
                               << " (" << worst_state << ")");
  return worst;
}

}  // namespace

TEST_CASE("with the program reference the scorer agrees with the full covariance analysis", "[program]") {
  const TurntableTrajectory imupos19(io::load_sequence(sequence_path("imupos19.json")));
  CHECK(largest_parameter_difference(imupos19, 2.0 * kArcsec) < kScorerTolerance);
  CHECK(largest_parameter_difference(imupos19, 60.0 * kArcsec) < kScorerTolerance);
  CHECK(largest_parameter_difference(TurntableTrajectory(two_axis_program()), 2.0 * kArcsec) < kScorerTolerance);
}

TEST_CASE("with the program reference the common misalignment is observed, less well than recorded", "[program]") {
  // Without a reference the common misalignment of both triads is a null direction (it keeps its
  // prior); the program's body-axis turns observe it; an attitude recorded at every epoch to
  // 2 arcsec is more than 18 changes known to 2 arcsec (and the velocity inside the turns besides).
  const TurntableTrajectory trajectory(io::load_sequence(sequence_path("imupos19.json")));
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.observe = Observation::velocity;
  const ScoringModel none = scoring_model(config);
  const ScoringModel program = scoring_model(config, 2.0 * kArcsec);
  config.observe = Observation::velocity_attitude;
  config.noise.attitude_observation = 2.0 * kArcsec;
  const ScoringModel recorded = scoring_model(config);
  const Prediction p_none = predict_covariance(none, trajectory);
  const Prediction p_program = predict_covariance(program, trajectory);
  const Prediction p_recorded = predict_covariance(recorded, trajectory);
  // The program must resolve the common misalignment at least this much better than the zero
  // velocity alone (measured: 24 to 77 times).
  constexpr double kResolved = 0.1;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::VectorXd L = misalignment_functional(none.layout, MisalignmentCombination::common, axis);
    const auto sigma = [&L](const Prediction& p) { return std::sqrt(L.dot(p.covariance * L)); };
    INFO("common misalignment " << axis << ": none " << sigma(p_none) << ", program " << sigma(p_program)
                                << ", recorded " << sigma(p_recorded) << " rad");
    CHECK(sigma(p_program) < kResolved * sigma(p_none));
    CHECK(sigma(p_recorded) < sigma(p_program));
  }
  // Round-off of the recursion, relative.
  constexpr double kRoundOff = 1e-9;
  for (int i = NavIdx::size; i < none.layout.size(); ++i) {
    INFO(none.layout.names()[static_cast<std::size_t>(i)]);
    CHECK(p_recorded.sigma(i) <= p_program.sigma(i) * (1.0 + kRoundOff));
  }
  // The program's score keeps the common misalignment (the result is in the table's frame).
  const Matrix3 C_n_b0 = trajectory.at(0.0).C_n_b;
  CHECK(score_prediction(none, p_none, Targets{}, C_n_b0).common_misalignment_removed);
  CHECK_FALSE(score_prediction(program, p_program, Targets{}, C_n_b0).common_misalignment_removed);
}

TEST_CASE("with the program reference the cached scorer is predict_covariance", "[program]") {
  CalibrationConfig config;
  config.observe = Observation::velocity;
  for (const TurntableSequence& s : {io::load_sequence(sequence_path("imupos19.json")), two_axis_program()}) {
    config.site = s.site;
    const ScoringModel model = scoring_model(config, 2.0 * kArcsec);
    CachedScorer cached(model);
    const TurntableTrajectory trajectory(s);
    const Prediction reference = predict_covariance(model, trajectory);
    for (int round = 0; round < 2; ++round) {  // the second from the cache
      const Prediction fast = cached.predict(trajectory);
      REQUIRE(fast.epochs == reference.epochs);
      REQUIRE(fast.sigma.size() == model.layout.size());
      double worst = 0.0;
      for (int i = NavIdx::size; i < model.layout.size(); ++i) {
        worst = std::max(worst, std::abs(fast.sigma(i) / reference.sigma(i) - 1.0));
      }
      CHECK(worst < kCachedTolerance);
    }
    CHECK(cached.statistics().stepwise == 0);
  }
}

TEST_CASE("the program reference's scoring model refuses what calibrate() cannot run", "[program]") {
  CalibrationConfig config;
  config.observe = Observation::velocity_attitude;
  CHECK_THROWS_WITH(scoring_model(config, 2.0 * kArcsec), Catch::Contains("observes the velocity"));
  config.observe = Observation::velocity;
  CHECK_THROWS_WITH(scoring_model(config, 0.0), Catch::Contains("must be positive"));
  // Two rotations without a dwell between them are one commanded motion, which the scorer does not compose.
  TurntableSequence s = two_axis_program();
  config.site = s.site;
  s.steps.erase(s.steps.begin() + 2);
  const ScoringModel model = scoring_model(config, 2.0 * kArcsec);
  CHECK_THROWS_WITH(predict_covariance(model, TurntableTrajectory(s)), Catch::Contains("must follow a dwell"));
}
