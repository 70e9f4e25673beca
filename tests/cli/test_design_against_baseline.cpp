// The designed program against the 19-position program it replaces (issue 28), simulated by the
// independent simulator and calibrated, at imupos19's duration: per group the largest calibrated
// sigma / target. Hidden ([.slow]: three default searches, six 40-min simulations and calibrations,
// ~5 min on the loaded 2-CPU VM): build/tests/cli/tests_cli "[issue28]". docs/design.md lists the numbers.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/design/objective.hpp"
#include "sinscal/design/scorer.hpp"
#include "sinscal/io/sequence_json.hpp"

using namespace sinscal;
using nlohmann::json;
using test::CommandResult;
using test::run_command;
using test::TemporaryDirectory;

namespace {

const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
const std::string kBaseline = kSource + "/data/sequences/imupos19.json";

// The criteria: no group worse than imupos19 by more than 2 %; with velocity and attitude
// the geometric mean of the six group ratios at least 10 % smaller (with --allow-worse 1.5: the
// gyro bias at its floor pays for it, docs/design.md) and every predicted sigma within 15 % of
// calibrate's; velocity-only the largest ratio at least 15 % smaller.
constexpr double kWorseAllowed = 1.02;
constexpr double kGeometricMeanWanted = 0.90;
constexpr double kWorstWanted = 0.85;
constexpr double kPredictionAgreement = 0.15;

struct Calibrated {
  std::vector<design::GroupRatio> groups;
  Eigen::VectorXd sigma;  // per layout state (the parameter states; after the common-misalignment removal)
};

// Simulates `sequence` with the navigation-grade IMU, calibrates it and scores calibrate's final
// covariance as the design scores a prediction (the same targets and, velocity-only, the same
// removal of the unobservable common misalignment).
Calibrated simulate_and_calibrate(const TemporaryDirectory& dir, const std::string& name, const std::string& sequence,
                                  const std::string& observe, int seed) {
  const std::string run = dir.file(name);
  const CommandResult sim = run_command({kExe, "simulate", sequence, "--imu", kSource + "/data/imus/navigation_grade.json",
                                         "--out", run, "--seed", std::to_string(seed)});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  const CommandResult cal =
      run_command({kExe, "calibrate", run + "/run.json", "--out", run + "/result.json", "--observe", observe});
  INFO(cal.describe());
  REQUIRE(cal.exit_status == 0);
  const json result = json::parse(test::read_text_file(run + "/result.json"));
  const TurntableSequence s = io::load_sequence(sequence);
  CalibrationConfig config;
  config.site = s.site;
  config.gravity = s.gravity;
  config.observe = observe == "velocity" ? Observation::velocity : Observation::velocity_attitude;
  const design::ScoringModel model = design::scoring_model(config);
  const std::vector<std::string>& names = model.layout.names();
  const std::vector<std::string> states = result.at("covariance").at("states").get<std::vector<std::string>>();
  const json& matrix = result.at("covariance").at("matrix");
  // calibrate's covariance of the parameter states in the layout's order; the navigation block (not
  // in the result) is left at the prior: the common-misalignment functional L has no navigation part.
  design::Prediction p;
  p.covariance = Eigen::MatrixXd::Zero(model.layout.size(), model.layout.size());
  for (int i = 0; i < NavIdx::size; ++i) p.covariance(i, i) = model.prior_sigma(i) * model.prior_sigma(i);
  std::vector<std::size_t> index;
  for (int i = NavIdx::size; i < model.layout.size(); ++i) {
    const auto it = std::find(states.begin(), states.end(), names[static_cast<std::size_t>(i)]);
    REQUIRE(it != states.end());
    index.push_back(static_cast<std::size_t>(it - states.begin()));
  }
  for (std::size_t r = 0; r < index.size(); ++r) {
    for (std::size_t c = 0; c < index.size(); ++c) {
      p.covariance(NavIdx::size + static_cast<Eigen::Index>(r), NavIdx::size + static_cast<Eigen::Index>(c)) =
          matrix.at(index[r]).at(index[c]).get<double>();
    }
  }
  const TurntableTrajectory trajectory(s);
  const design::Score score = design::score_prediction(model, p, design::Targets{}, trajectory.at(0.0).C_n_b);
  return {design::group_ratios(model, score, trajectory.duration()), score.sigma};
}

double worst(const std::vector<design::GroupRatio>& groups) {
  double w = 0.0;
  for (const design::GroupRatio& g : groups) w = std::max(w, g.ratio);
  return w;
}

}  // namespace

TEST_CASE("the designed program is better than imupos19, simulated and calibrated (issue 28)",
          "[.slow][issue28][design_cli]") {
  struct Case {
    std::string observe;
    std::string allow_worse;  // --allow-worse [%]
  };
  for (const Case& c : {Case{"velocity+attitude", "0"}, Case{"velocity+attitude", "1.5"}, Case{"velocity", "0"}}) {
    const TemporaryDirectory dir;
    const CommandResult design = run_command({kExe, "design", "--duration", "2442 s", "--observe", c.observe,
                                              "--allow-worse", c.allow_worse, "--out", dir.file("seq.json"), "--json",
                                              dir.file("report.json"), "--frontier", "none"});
    INFO(design.describe());
    REQUIRE(design.exit_status == 0);
    const json report = json::parse(test::read_text_file(dir.file("report.json")));
    CHECK(report.at("comparison").at("within_baseline").get<bool>());
    const std::vector<double> predicted = report.at("design").at("predicted_sigma").get<std::vector<double>>();
    const Calibrated d = simulate_and_calibrate(dir, "design", dir.file("seq.json"), c.observe, 1);
    const Calibrated b = simulate_and_calibrate(dir, "imupos19", kBaseline, c.observe, 1);
    REQUIRE(d.groups.size() == 6);
    REQUIRE(b.groups.size() == 6);
    const std::string label = c.observe + " --allow-worse " + c.allow_worse;
    double log_ratio = 0.0;
    for (std::size_t k = 0; k < d.groups.size(); ++k) {
      const double ratio = d.groups[k].ratio / b.groups[k].ratio;
      WARN(label << ": " << design::to_string(d.groups[k].group) << " calibrated " << d.groups[k].ratio
                 << " vs imupos19 " << b.groups[k].ratio << " (ratio " << ratio << ", floor " << d.groups[k].floor
                 << ")");
      CHECK(ratio <= kWorseAllowed);
      log_ratio += std::log(ratio);
    }
    const double geometric = std::exp(log_ratio / static_cast<double>(d.groups.size()));
    const double worst_ratio = worst(d.groups) / worst(b.groups);
    double largest_difference = 0.0;
    for (Eigen::Index i = NavIdx::size; i < d.sigma.size(); ++i) {
      largest_difference = std::max(largest_difference, std::abs(predicted[static_cast<std::size_t>(i)] / d.sigma(i) - 1.0));
    }
    WARN(label << ": geometric mean of the group ratios design / imupos19 " << geometric << ", worst ratio "
               << worst(d.groups) << " / " << worst(b.groups) << " = " << worst_ratio
               << ", largest |predicted / calibrated sigma - 1| " << largest_difference);
    CHECK(largest_difference < kPredictionAgreement);
    if (c.observe == "velocity+attitude" && c.allow_worse != "0") CHECK(geometric <= kGeometricMeanWanted);
    // Velocity-only the worst ratio at least kWorstWanted (the local refinement after the annealing,
    // docs/design.md), no group worse (above).
    if (c.observe == "velocity") {
      CHECK(worst_ratio <= kWorstWanted);
      WARN("velocity-only worst ratio " << worst_ratio << " against the issue's " << kWorstWanted);
    }
  }
}
