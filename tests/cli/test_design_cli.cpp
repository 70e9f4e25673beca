#include <catch2/catch.hpp>
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/mechanization/turntable.hpp"

using namespace sinscal;
using nlohmann::json;
using test::CommandResult;
using test::run_command;
using test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
const std::string kTwoAxis = kSource + "/data/tables/two_axis.json";
// The design's predicted sigma against `sinscal observability` on the written file: the scorer's
// coarse rotation step (tests/design/test_scorer.cpp: at most 6.1e-4 measured, 2e-3 allowed).
constexpr double kScorerTolerance = 2e-3;
// A few candidates keep the test short; the search itself is tested in tests/design.
const std::string kEvaluations = "12";

std::vector<double> to_vector(const json& array) {
  std::vector<double> v;
  for (const json& x : array) v.push_back(x.get<double>());
  return v;
}
}  // namespace

TEST_CASE("design on a two-axis table writes a sequence the other commands accept", "[design_cli]") {
  const TemporaryDirectory dir;
  const CommandResult result =
      run_command({kExe, "design", "--duration", "10 min", "--out", dir.file("seq.json"), "--table", kTwoAxis,
                   "--json", dir.file("report.json"), "--evaluations", kEvaluations, "--frontier", "6 min", "--seed",
                   "3"});
  INFO(result.describe());
  REQUIRE(result.exit_status == 0);
  CHECK_THAT(result.err, Catch::Contains("candidates, best worst sigma/target"));  // the progress line
  CHECK_THAT(result.out, Catch::Contains("gyro.bias[0]"));
  CHECK_THAT(result.out, Catch::Contains("deg/h"));
  CHECK_THAT(result.out, Catch::Contains("frontier"));

  // A plain SPEC sequence within the budget, with the table's rotations only.
  const TurntableSequence sequence = io::load_sequence(dir.file("seq.json"));
  const TurntableTrajectory trajectory(sequence);
  CHECK(trajectory.duration() <= 600.0);
  for (const TurntableStep& step : sequence.steps) {
    if (step.kind != TurntableStep::Kind::rotate) continue;
    const bool inner = step.axis == RotationAxis::z && step.frame == RotationFrame::body;
    const bool outer = step.axis == RotationAxis::x && step.frame == RotationFrame::navigation;
    CHECK((inner || outer));
    CHECK(step.accel.has_value());  // the table's 5 deg/s^2
  }

  // The report: the SPEC shape, and the objective is the largest ratio.
  const json report = json::parse(test::read_text_file(dir.file("report.json")));
  const std::vector<std::string> states = report.at("design").at("states").get<std::vector<std::string>>();
  REQUIRE(states.size() == 30);
  const std::vector<double> sigma = to_vector(report.at("design").at("predicted_sigma"));
  const std::vector<double> ratio = to_vector(report.at("design").at("ratio"));
  REQUIRE(sigma.size() == 30);
  REQUIRE(to_vector(report.at("baseline").at("predicted_sigma")).size() == 30);
  double worst = 0.0;
  for (double r : ratio) worst = std::max(worst, r);
  CHECK(report.at("design").at("worst_ratio").get<double>() == worst);
  CHECK(report.at("frontier").size() == 2);

  // observability accepts the file and its full-rate covariance analysis agrees with the design's.
  const CommandResult obs = run_command({kExe, "observability", dir.file("seq.json"), "--json", dir.file("obs.json")});
  INFO(obs.describe());
  REQUIRE(obs.exit_status == 0);
  const std::vector<double> full = to_vector(json::parse(test::read_text_file(dir.file("obs.json"))).at("predicted_sigma"));
  REQUIRE(full.size() == 30);
  for (std::size_t i = 6; i < 30; ++i) {
    INFO(states[i]);
    CHECK(std::abs(sigma[i] / full[i] - 1.0) < kScorerTolerance);
  }

  // simulate and calibrate accept it.
  const CommandResult sim = run_command({kExe, "simulate", dir.file("seq.json"), "--imu",
                                         kSource + "/data/imus/navigation_grade.json", "--out", dir.file("run"),
                                         "--seed", "5"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  const CommandResult cal =
      run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("result.json")});
  INFO(cal.describe());
  CHECK(cal.exit_status == 0);
}

TEST_CASE("design is reproducible (the same seed gives the same files)", "[design_cli]") {
  const TemporaryDirectory dir;
  for (const std::string name : {"a", "b"}) {
    const CommandResult r = run_command({kExe, "design", "--duration", "8 min", "--out", dir.file(name + ".json"),
                                         "--json", dir.file(name + "_report.json"), "--evaluations", kEvaluations,
                                         "--frontier", "none", "--observe", "velocity"});
    INFO(r.describe());
    REQUIRE(r.exit_status == 0);
    CHECK_THAT(r.out, Catch::Contains("removing the common misalignment"));
  }
  CHECK(test::read_text_file(dir.file("a.json")) == test::read_text_file(dir.file("b.json")));
  // The reports differ only in the name of the sequence file they describe.
  json a = json::parse(test::read_text_file(dir.file("a_report.json")));
  json b = json::parse(test::read_text_file(dir.file("b_report.json")));
  CHECK(a["design"]["sequence"] == dir.file("a.json"));
  a["design"].erase("sequence");
  b["design"].erase("sequence");
  CHECK(a.dump() == b.dump());
}

TEST_CASE("design rejects bad input with the file, the place and what was expected", "[design_cli]") {
  const TemporaryDirectory dir;
  const auto design = [&](std::vector<std::string> extra) {
    std::vector<std::string> argv{kExe, "design", "--out", dir.file("seq.json"), "--evaluations", "2", "--frontier",
                                  "none"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run_command(argv);
  };
  const CommandResult unit = design({"--duration", "40 parsecs"});
  CHECK(unit.exit_status == 2);  // a bad option value: usage (docs/formats.md section 7)
  CHECK_THAT(unit.err, Catch::Contains("--duration") && Catch::Contains("unknown unit"));

  const CommandResult short_budget = design({"--duration", "5 s"});
  CHECK(short_budget.exit_status == 1);
  CHECK_THAT(short_budget.err, Catch::Contains("fits in the duration"));

  test::write_text_file(dir.file("typo.json"),
                        R"({"kind": "two-axis", "rotations": [{"axis": "x", "frame": "body"}], "max_rate_dps": 10,
                            "min_dwell_s": 10, "max_rate": 3})");
  const CommandResult typo = design({"--duration", "10 min", "--table", dir.file("typo.json")});
  CHECK(typo.exit_status == 1);
  CHECK_THAT(typo.err, Catch::Contains("typo.json") && Catch::Contains("max_rate"));

  test::write_text_file(dir.file("single.json"),
                        R"({"kind": "single-axis", "rotations": [{"axis": "x", "frame": "body"},
                            {"axis": "z", "frame": "navigation"}], "max_rate_dps": 10, "min_dwell_s": 10})");
  const CommandResult single = design({"--duration", "10 min", "--table", dir.file("single.json")});
  CHECK(single.exit_status == 1);
  CHECK_THAT(single.err, Catch::Contains("single.json: rotations") && Catch::Contains("at most 1"));

  test::write_text_file(dir.file("axis.json"),
                        R"({"kind": "two-axis", "rotations": [{"axis": "w", "frame": "body"}], "max_rate_dps": 10,
                            "min_dwell_s": 10})");
  const CommandResult axis = design({"--duration", "10 min", "--table", dir.file("axis.json")});
  CHECK(axis.exit_status == 1);
  CHECK_THAT(axis.err, Catch::Contains("rotations[0].axis"));

  const CommandResult usage = design({});
  CHECK(usage.exit_status == 2);  // --duration is required
  CHECK(dir.entries().size() == 3);  // the three table files only: nothing written
}

namespace {

// The calibrator's final sigma of every parameter within this fraction of the design's predicted
// sigma (the issue's criterion; the calibrator's passes and its linearisation at the estimate are
// what the prediction leaves out).
constexpr double kSigmaAgreement = 0.10;
// Two-sided 99.9 % chi-square bounds of a mean of squared normalised errors with `dof` degrees of
// freedom (Wilson & Hilferty 1931: chi2_p(k) / k ~ (1 - 2/(9k) + z_p sqrt(2/(9k)))^3).
constexpr double kNormalQuantile = 3.2905;  // z of 0.9995
double chi_square_mean_bound(double dof, double sign) {
  const double c = 2.0 / (9.0 * dof);
  return std::pow(1.0 - c + sign * kNormalQuantile * std::sqrt(c), 3);
}

double parameter_value(const json& triads, const std::string& state) {
  // "gyro.bias[1]", "accelerometer.installation[2][0]"
  const std::size_t dot = state.find('.');
  const std::size_t bracket = state.find('[');
  const json& group = triads.at(state.substr(0, dot)).at(state.substr(dot + 1, bracket - dot - 1));
  const int i = state[bracket + 1] - '0';
  if (state.size() > bracket + 3 && state[bracket + 3] == '[') return group.at(i).at(state[bracket + 4] - '0').get<double>();
  return group.at(i).get<double>();
}

// Designs a program, then simulates and calibrates it for `seeds` seeds and compares.
void check_prediction_is_honest(const std::string& duration, int seeds, const std::string& evaluations) {
  const TemporaryDirectory dir;
  const CommandResult design = run_command({kExe, "design", "--duration", duration, "--out", dir.file("seq.json"),
                                            "--json", dir.file("report.json"), "--evaluations", evaluations,
                                            "--frontier", "none"});
  INFO(design.describe());
  REQUIRE(design.exit_status == 0);
  const json report = json::parse(test::read_text_file(dir.file("report.json")));
  const std::vector<std::string> states = report.at("design").at("states").get<std::vector<std::string>>();
  const std::vector<double> predicted = to_vector(report.at("design").at("predicted_sigma"));
  double sum_z2 = 0.0;
  double sum_nees = 0.0;
  double worst_sigma_difference = 0.0;
  int count = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const std::string run = dir.file("run" + std::to_string(seed));
    const CommandResult sim = run_command({kExe, "simulate", dir.file("seq.json"), "--imu",
                                           kSource + "/data/imus/navigation_grade.json", "--out", run, "--seed",
                                           std::to_string(seed)});
    INFO(sim.describe());
    REQUIRE(sim.exit_status == 0);
    const CommandResult cal = run_command({kExe, "calibrate", run + "/run.json", "--out", run + "/result.json"});
    INFO(cal.describe());
    REQUIRE(cal.exit_status == 0);
    const json result = json::parse(test::read_text_file(run + "/result.json"));
    const json truth = json::parse(test::read_text_file(run + "/truth.json"));
    const std::vector<std::string> cov_states = result.at("covariance").at("states").get<std::vector<std::string>>();
    const json& matrix = result.at("covariance").at("matrix");
    Eigen::VectorXd error(24);
    Eigen::MatrixXd P(24, 24);
    std::vector<std::size_t> index;
    for (std::size_t i = 6; i < states.size(); ++i) {
      const std::size_t k = static_cast<std::size_t>(
          std::find(cov_states.begin(), cov_states.end(), states[i]) - cov_states.begin());
      REQUIRE(k < cov_states.size());
      index.push_back(k);
      const double e = parameter_value(result, states[i]) - parameter_value(truth, states[i]);
      const double sigma = parameter_value(result.at("sigma"), states[i]);
      worst_sigma_difference = std::max(worst_sigma_difference, std::abs(sigma / predicted[i] - 1.0));
      INFO(states[i] << ": calibrate sigma " << sigma << ", predicted " << predicted[i]);
      CHECK(std::abs(sigma / predicted[i] - 1.0) < kSigmaAgreement);
      error(static_cast<Eigen::Index>(i - 6)) = e;
      sum_z2 += (e / predicted[i]) * (e / predicted[i]);
      ++count;
    }
    for (std::size_t r = 0; r < index.size(); ++r) {
      for (std::size_t c = 0; c < index.size(); ++c) {
        P(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = matrix.at(index[r]).at(index[c]).get<double>();
      }
    }
    sum_nees += error.dot(P.ldlt().solve(error));
  }
  const double dof = static_cast<double>(count);
  const double mean_z2 = sum_z2 / dof;
  const double mean_nees = sum_nees / dof;
  WARN(seeds << " seeds: largest |calibrate sigma / predicted - 1| " << worst_sigma_difference
             << ", mean squared normalised error (predicted sigma) " << mean_z2 << ", mean NEES per dof " << mean_nees
             << ", 99.9 % bounds [" << chi_square_mean_bound(dof, -1.0) << ", " << chi_square_mean_bound(dof, 1.0)
             << "]");
  CHECK(mean_z2 > chi_square_mean_bound(dof, -1.0));
  CHECK(mean_z2 < chi_square_mean_bound(dof, 1.0));
  CHECK(mean_nees > chi_square_mean_bound(dof, -1.0));
  CHECK(mean_nees < chi_square_mean_bound(dof, 1.0));
}

}  // namespace

TEST_CASE("the design's prediction is honest: simulated and calibrated with 4 seeds", "[design_cli]") {
  check_prediction_is_honest("10 min", 4, "30");
}

TEST_CASE("the design's prediction is honest: simulated and calibrated with 20 seeds over 2442 s", "[.slow][design_cli]") {
  check_prediction_is_honest("2442 s", 20, "300");
}

TEST_CASE("design with the table lever arm and --allow-worse, and a negative allowance refused", "[design_cli]") {
  const TemporaryDirectory dir;
  const CommandResult arm = run_command({kExe, "design", "--duration", "6 min", "--terms", "all,table-lever-arm",
                                         "--evaluations", "3", "--frontier", "none", "--allow-worse", "1",
                                         "--out", dir.file("seq.json"), "--json", dir.file("report.json")});
  INFO(arm.describe());
  REQUIRE(arm.exit_status == 0);
  const json report = json::parse(test::read_text_file(dir.file("report.json")));
  const std::vector<std::string> states = report.at("design").at("states").get<std::vector<std::string>>();
  CHECK(std::find(states.begin(), states.end(), "table_lever_arm[2]") != states.end());
  CHECK(report.at("comparison").at("allowed_excess").get<double>() == 0.01);
  // 6 min against imupos19's 40.7 min: every candidate is worse in some group, and the report says so.
  CHECK_FALSE(report.at("comparison").at("within_baseline").get<bool>());
  CHECK_FALSE(report.at("comparison").at("worse_groups").empty());
  CHECK_THAT(arm.out, Catch::Contains("worse than the baseline in some group"));

  const CommandResult negative = run_command({kExe, "design", "--duration", "6 min", "--allow-worse", "-1", "--out",
                                              dir.file("seq2.json")});
  CHECK(negative.exit_status == 2);  // a command-line parse error (CLI11's range check), as --evaluations 0
  CHECK_THAT(negative.err, Catch::Contains("--allow-worse"));
}
