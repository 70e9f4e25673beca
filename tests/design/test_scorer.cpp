// The design scorer against the full covariance analysis (analyse_observability at the filter rate,
// the filter's own recursion) and its doubling against step-by-step Riccati maps.
#include <Eigen/Cholesky>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>

#include "sinscal/io/option_names.hpp"
#include "sinscal/design/objective.hpp"
#include "sinscal/design/scorer.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/term_names.hpp"
#include "sinscal/observability/observability.hpp"

using namespace sinscal;
using namespace sinscal::design;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Doubling is an exact rearrangement of the same products: round-off only, grown over the
// log2(N) compositions of normalised matrices of norm ~1e2.
constexpr double kDoublingTolerance = 1e-9;

// The scorer's predicted sigma of every parameter state within this fraction of the full-rate
// analysis. Its two approximations are in rotations only: F at the middle of sub-intervals of 1 deg
// of rotation (second order, ~(omega h)^2 / 24 = 1e-5 of what a turn contributes) and five epochs'
// updates lumped into one (the state moves by f x phi over 0.5 s while the turn's information is
// collected). Measured: at most 6.1e-4 (imupos19 and the two-axis program, both observations, with
// and without the common misalignment removed); with one-sample sub-intervals and no lumping the
// difference is 1e-9 (the doubling and the exact dwell transition are exact), so the tolerance
// bounds the coarse rotation step alone, at three times the measured value.
constexpr double kScorerTolerance = 2e-3;

std::string sequence_path(const std::string& name) {
  return std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/" + name;
}

Eigen::MatrixXd random_spd(int n, std::mt19937& rng, double scale) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = normal(rng);
  return scale * (M * M.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n));
}

// A program a two-axis table can run: an inner axis fixed in the body (x) and a vertical outer
// axis fixed in n (z), every body axis brought up and down.
TurntableSequence two_axis_program() {
  TurntableSequence s;
  s.site.latitude = 45.75 * kDeg;
  s.site.longitude = 126.63 * kDeg;
  s.site.height = 150.0;
  s.rate_hz = 100.0;
  s.steps.push_back(TurntableStep::dwell(200.0));
  const double rate = 10.0 * kDeg;
  for (int round = 0; round < 2; ++round) {
    for (int k = 0; k < 4; ++k) {
      s.steps.push_back(TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90.0 * kDeg, rate));
      s.steps.push_back(TurntableStep::dwell(60.0));
    }
    for (int k = 0; k < 4; ++k) {
      s.steps.push_back(TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, 90.0 * kDeg, rate));
      s.steps.push_back(TurntableStep::dwell(60.0));
    }
    s.steps.push_back(TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90.0 * kDeg, rate));
    s.steps.push_back(TurntableStep::dwell(60.0));
    for (int k = 0; k < 4; ++k) {
      s.steps.push_back(TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, 90.0 * kDeg, rate));
      s.steps.push_back(TurntableStep::dwell(60.0));
    }
  }
  return s;
}

double largest_parameter_difference(const TurntableTrajectory& trajectory, const CalibrationConfig& config,
                                    const ScoringOptions& scoring = {}, bool projected = false) {
  ObservabilityOptions options;
  options.pwcs = false;
  const ObservabilityReport full = analyse_observability(trajectory, config, options);
  const ScoringModel model = scoring_model(config);
  const Prediction fast = predict_covariance(model, trajectory, scoring);
  REQUIRE(fast.epochs == full.epochs);
  Prediction reference_prediction;
  reference_prediction.covariance = full.covariance.covariance;
  const Matrix3 C_n_b0 = trajectory.at(0.0).C_n_b;
  const Score fast_score = score_prediction(model, fast, Targets{}, C_n_b0);
  const Score full_score = score_prediction(model, reference_prediction, Targets{}, C_n_b0);
  double worst = 0.0;
  std::string worst_state;
  for (int i = NavIdx::size; i < full.layout.size(); ++i) {
    const double reference = projected ? full_score.sigma(i) : full.covariance.predicted_sigma(i);
    const double value = projected ? fast_score.sigma(i) : fast.sigma(i);
    const double difference = std::abs(value / reference - 1.0);
    if (difference > worst) {
      worst = difference;
      worst_state = full.layout.names()[static_cast<std::size_t>(i)];
    }
  }
  WARN("largest relative sigma difference " << worst << (projected ? " (common misalignment removed)" : "") << " (" << worst_state << "), observe "
                                            << io::observation_name(config.observe));
  return worst;
}

}  // namespace

TEST_CASE("the doubled Riccati map equals the step-by-step maps") {
  std::mt19937 rng(7);
  const int n = 12;
  RiccatiMap map;
  map.A = Eigen::MatrixXd::Identity(n, n) + 0.05 * random_spd(n, rng, 1.0);
  map.G = random_spd(n, rng, 2.0);
  map.Q = random_spd(n, rng, 0.01);
  const Eigen::MatrixXd X0 = random_spd(n, rng, 1.0);
  for (const std::size_t count : {std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{100}, std::size_t{1023}}) {
    Eigen::MatrixXd X = X0;
    for (std::size_t k = 0; k < count; ++k) X = map.apply(X);
    const Eigen::MatrixXd Y = power(map, count).apply(X0);
    INFO("count " << count);
    CHECK((Y - X).norm() / X.norm() < kDoublingTolerance);
  }
}

TEST_CASE("the scorer agrees with the full covariance analysis on imupos19") {
  const TurntableTrajectory trajectory(io::load_sequence(sequence_path("imupos19.json")));
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.observe = Observation::velocity_attitude;
  CHECK(largest_parameter_difference(trajectory, config) < kScorerTolerance);
  config.observe = Observation::velocity;
  CHECK(largest_parameter_difference(trajectory, config) < kScorerTolerance);
  CHECK(largest_parameter_difference(trajectory, config, ScoringOptions{}, true) < kScorerTolerance);
}

TEST_CASE("the scorer agrees with the full covariance analysis on a two-axis program") {
  const TurntableTrajectory trajectory(two_axis_program());
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.observe = Observation::velocity_attitude;
  CHECK(largest_parameter_difference(trajectory, config) < kScorerTolerance);
  config.observe = Observation::velocity;
  CHECK(largest_parameter_difference(trajectory, config) < kScorerTolerance);
  CHECK(largest_parameter_difference(trajectory, config, ScoringOptions{}, true) < kScorerTolerance);
}


TEST_CASE("with one-sample rotation steps and no lumping the scorer is the filter's recursion") {
  // The remaining differences are round-off and the filter's second-order transition at 100 Hz.
  constexpr double kExactTolerance = 1e-7;
  const TurntableTrajectory trajectory(io::load_sequence(sequence_path("short.json")));
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  ScoringOptions fine;
  fine.rotation_substep = 0.0;
  fine.rotation_update_epochs = 1;
  for (const Observation observe : {Observation::velocity_attitude, Observation::velocity}) {
    config.observe = observe;
    CHECK(largest_parameter_difference(trajectory, config, fine) < kExactTolerance);
  }
}

TEST_CASE("the scorer agrees with the full covariance analysis with the real-data terms") {
  const TurntableTrajectory trajectory(io::load_sequence(sequence_path("imupos19_ramped.json")));
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.extra_terms = io::parse_imu_extra_terms("all");
  config.observe = Observation::velocity_attitude;
  // The lever arm of the size effect is seen only in the angular accelerations of the ramps and of
  // the instant starts and stops; the scorer takes the samples there one by one and does not lump
  // their epochs, but the first samples of a dwell, whose neighbour window still holds the turn's
  // last increment, are in the dwell's closed form. Measured 9.2e-3 (accelerometer.lever_arm[2][0]),
  // 4.1e-3 with one-sample rotation steps.
  constexpr double kTermsTolerance = 0.02;
  CHECK(largest_parameter_difference(trajectory, config) < kTermsTolerance);
}

namespace {

// The cached scorer rearranges the same predictions and updates into unit maps (composition is exact
// algebra): round-off only, grown over ~100 compositions of normalised matrices of norm ~1e2, as the
// doubling's.
constexpr double kCachedTolerance = 1e-8;

double largest_cached_difference(CachedScorer& cached, const ScoringModel& model, const TurntableTrajectory& trajectory) {
  const Prediction reference = predict_covariance(model, trajectory);
  const Prediction fast = cached.predict(trajectory);
  REQUIRE(fast.epochs == reference.epochs);
  CHECK(fast.duration == reference.duration);
  double worst = 0.0;
  for (int i = NavIdx::size; i < model.layout.size(); ++i) {
    worst = std::max(worst, std::abs(fast.sigma(i) / reference.sigma(i) - 1.0));
  }
  return worst;
}

// imupos19 with one dwell lengthened, one rotation reversed, or the dwells re-timed: what the
// search's moves do to a program.
std::vector<TurntableSequence> variants_of(const TurntableSequence& base) {
  std::vector<TurntableSequence> out{base};
  TurntableSequence longer = base;
  longer.steps[4].duration += 20.0;
  longer.steps.back().duration -= 20.0;
  out.push_back(longer);
  TurntableSequence reversed = base;
  reversed.steps[7].angle = -reversed.steps[7].angle;
  out.push_back(reversed);
  TurntableSequence retimed = base;
  for (std::size_t k = 0; k < retimed.steps.size(); k += 2) retimed.steps[k].duration += (k % 4 == 0) ? 1.0 : -1.0;
  out.push_back(retimed);
  out.push_back(base);  // again: every unit from the cache and the prefix
  return out;
}

}  // namespace

TEST_CASE("the cached scorer is predict_covariance, also on candidates that share units") {
  const TurntableSequence base = io::load_sequence(sequence_path("imupos19.json"));
  CalibrationConfig config;
  config.site = base.site;
  for (const Observation observe : {Observation::velocity_attitude, Observation::velocity}) {
    config.observe = observe;
    const ScoringModel model = scoring_model(config);
    CachedScorer cached(model);
    for (const TurntableSequence& s : variants_of(base)) {
      CHECK(largest_cached_difference(cached, model, TurntableTrajectory(s)) < kCachedTolerance);
    }
    const CachedScorer::Statistics& stats = cached.statistics();
    CHECK(stats.predictions == 5);
    CHECK(stats.stepwise == 0);
    CHECK(stats.cached_units > 0);
    CHECK(stats.shared_units > 0);
  }
  // A ramped program (the phase of the epochs changes at every turn), the two-axis program, and the
  // real-data terms.
  config.observe = Observation::velocity_attitude;
  config.extra_terms = io::parse_imu_extra_terms("all");
  const ScoringModel terms = scoring_model(config);
  CachedScorer cached_terms(terms);
  CHECK(largest_cached_difference(cached_terms, terms,
                                  TurntableTrajectory(io::load_sequence(sequence_path("imupos19_ramped.json")))) <
        kCachedTolerance);
  config.extra_terms = ImuExtraTerms{};
  const ScoringModel plain = scoring_model(config);
  CachedScorer cached_plain(plain);
  CHECK(largest_cached_difference(cached_plain, plain, TurntableTrajectory(two_axis_program())) < kCachedTolerance);
  // A program that starts with a turn is scored stepwise.
  TurntableSequence turn_first = two_axis_program();
  turn_first.steps.erase(turn_first.steps.begin());
  CHECK(largest_cached_difference(cached_plain, plain, TurntableTrajectory(turn_first)) == 0.0);
  CHECK(cached_plain.statistics().stepwise == 1);
}

TEST_CASE("the scorer agrees with the full covariance analysis with an estimated table lever arm") {
  // The lever arm is seen only while the table turns (H = -C_n_b [omega_nb_b x]); the lumped epochs
  // of a turn keep each epoch's block (the information is summed), so the tolerance is the one of
  // the SPEC states.
  const TurntableTrajectory trajectory(io::load_sequence(sequence_path("imupos19_ramped.json")));
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.extra_terms = io::parse_imu_extra_terms("table-lever-arm");
  for (const Observation observe : {Observation::velocity_attitude, Observation::velocity}) {
    config.observe = observe;
    CHECK(largest_parameter_difference(trajectory, config) < kScorerTolerance);
    const ScoringModel model = scoring_model(config);
    CachedScorer cached(model);
    CHECK(largest_cached_difference(cached, model, trajectory) < kCachedTolerance);
  }
}
