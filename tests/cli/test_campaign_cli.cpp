// sinscal campaign, compensate --params MODEL.json and export of a model, run as processes: results
// written here with a known polynomial (exact values, so the model is known), the model applied by
// compensate at the run's temperature, the input errors (a result without a temperature, other
// states, too few runs), and run.json's temperature_c reaching the result.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/params_json.hpp"

using sinscal::test::CommandResult;
using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kRoot = SINSCAL_SOURCE_DIR;
const std::string kShort = kRoot + "/data/sequences/short.json";
const std::string kNavigation = kRoot + "/data/imus/navigation_grade.json";

const std::vector<double> kTemperatures = {-20.0, 0.0, 25.0, 25.0, 40.0, 60.0};

/// The 24 parameter states of --model full with the navigation states first, as a result has them.
std::vector<std::string> state_names() {
  std::vector<std::string> names;
  for (int i = 0; i < 3; ++i) names.push_back("attitude_error[" + std::to_string(i) + "]");
  for (int i = 0; i < 3; ++i) names.push_back("velocity_error[" + std::to_string(i) + "]");
  for (const std::string sensor : {"gyro", "accelerometer"}) {
    for (int i = 0; i < 3; ++i) names.push_back(sensor + ".bias[" + std::to_string(i) + "]");
    for (int i = 0; i < 3; ++i) names.push_back(sensor + ".scale_factor_error[" + std::to_string(i) + "]");
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (i != j) names.push_back(sensor + ".installation[" + std::to_string(i) + "][" + std::to_string(j) + "]");
      }
    }
  }
  return names;
}

/// The value of a state in a parameter document (a truth.json).
double parameter_value(const nlohmann::json& truth, const std::string& state) {
  const std::size_t dot = state.find('.');
  const std::size_t bracket = state.find('[');
  const nlohmann::json& member = truth.at(state.substr(0, dot)).at(state.substr(dot + 1, bracket - dot - 1));
  const int i = state[bracket + 1] - '0';
  if (state.size() > bracket + 3 && state[bracket + 3] == '[') return member.at(i).at(state[bracket + 4] - '0').get<double>();
  return member.at(i).get<double>();
}

/// A calibration result whose parameters are p(T) = truth + slope (T - T_truth) exactly, with a diagonal
/// covariance of 1e-3 of each value's size (or 1e-12 for a zero).
nlohmann::json synthetic_result(const nlohmann::json& truth, double T, double T_truth, double slope) {
  const std::vector<std::string> names = state_names();
  nlohmann::json estimate = nlohmann::json::object();
  nlohmann::json matrix = nlohmann::json::array();
  for (std::size_t a = 0; a < names.size(); ++a) {
    const bool navigation = a < 6;
    const double base = navigation ? 0.0 : parameter_value(truth, names[a]);
    const double value = base * (1.0 + slope * (T - T_truth));
    if (!navigation) estimate[names[a]] = value;
    const double sigma = base != 0.0 ? 1e-3 * std::abs(base) : 1e-12;
    nlohmann::json row = nlohmann::json::array();
    for (std::size_t b = 0; b < names.size(); ++b) row.push_back(a == b ? sigma * sigma : 0.0);
    matrix.push_back(row);
  }
  return {{"covariance", {{"states", names}, {"matrix", matrix}}},
          {"state_estimate", estimate},
          {"run", {{"temperature_c", {{"mean", T}, {"min", T}, {"max", T}, {"source", "run.json"}}}}}};
}

CommandResult run(const std::vector<std::string>& args) {
  std::vector<std::string> command = {kExe};
  command.insert(command.end(), args.begin(), args.end());
  return run_command(command);
}

}  // namespace

TEST_CASE("campaign: results with an exact linear temperature dependence, the model and its use", "[cli][campaign]") {
  // The fit of exact values reproduces them to round-off of the normal equations (scaled, well
  // conditioned): 1e-9 relative on every parameter at every temperature.
  constexpr double kFitRoundOff = 1e-9;
  constexpr double kSlope = 2e-3;  // relative change per degC
  const TemporaryDirectory dir;
  const CommandResult simulated = run({"simulate", kShort, "--imu", kNavigation, "--out", dir.file("run"), "--no-noise", "--quiet"});
  REQUIRE(simulated.exit_status == 0);
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("run/truth.json")));
  // The truth is the model at 40 degC.
  std::vector<std::string> results;
  for (std::size_t j = 0; j < kTemperatures.size(); ++j) {
    results.push_back(dir.file("result" + std::to_string(j) + ".json"));
    write_text_file(results.back(), synthetic_result(truth, kTemperatures[j], 40.0, kSlope).dump());
  }
  std::vector<std::string> args = {"campaign"};
  args.insert(args.end(), results.begin(), results.end());
  args.insert(args.end(), {"--out", dir.file("model.json"), "--degree", "1"});
  const CommandResult fitted = run(args);
  INFO(fitted.describe());
  REQUIRE(fitted.exit_status == 0);
  CHECK_THAT(fitted.out, Catch::Contains("6 results, 5 temperatures from -20 to 60 degC"));
  const nlohmann::json model = nlohmann::json::parse(read_text_file(dir.file("model.json")));
  CHECK(model["reference_temperature_c"] == 25.0);
  CHECK(model["degree"] == 1);
  CHECK(model["temperature_range_c"] == nlohmann::json::array({-20.0, 60.0}));
  CHECK(model["runs"].size() == kTemperatures.size());
  CHECK(model["runs"][4]["temperature_c"] == 40.0);
  CHECK(model["parameters"].size() == 24);
  CHECK_FALSE(model["parameters"].contains("attitude_error[0]"));
  for (const auto& item : model["parameters"].items()) {
    const double base = parameter_value(truth, item.key());
    const double c0 = base * (1.0 + kSlope * (25.0 - 40.0));
    const double c1 = base * kSlope;
    INFO(item.key());
    CHECK(std::abs(item.value()["coefficients"][0].get<double>() - c0) <= kFitRoundOff * std::abs(base));
    CHECK(std::abs(item.value()["coefficients"][1].get<double>() - c1) <= kFitRoundOff * std::abs(base));
    CHECK(item.value()["repeatability"].get<double>() == 0.0);
    CHECK(item.value()["sigma"].size() == 2);
  }
  CHECK(model["coefficient_covariance"]["coefficients"].size() == 48);

  SECTION("compensate evaluates the model at run.json's temperature_c: the truth at 40 degC") {
    nlohmann::json manifest = nlohmann::json::parse(read_text_file(dir.file("run/run.json")));
    manifest["temperature_c"] = 40.0;
    write_text_file(dir.file("run/run.json"), manifest.dump());
    const CommandResult with_model = run({"compensate", dir.file("run/run.json"), "--params", dir.file("model.json"), "--out", dir.file("a")});
    INFO(with_model.describe());
    REQUIRE(with_model.exit_status == 0);
    CHECK_THAT(with_model.out, Catch::Contains("model.json at 40 degC"));
    REQUIRE(run({"compensate", dir.file("run/run.json"), "--params", dir.file("run/truth.json"), "--out", dir.file("b"), "--quiet"}).exit_status == 0);
    // Both compensations agree to the fit's round-off: 1e-9 of the parameters' effect, which is at most
    // 1e-3 of an increment (bias, scale factor and installation terms of the navigation-grade IMU).
    constexpr double kIncrementAgreement = 1e-9 * 1e-3;
    sinscal::io::ImuCsvReader a(dir.file("a/imu.csv"));
    sinscal::io::ImuCsvReader b(dir.file("b/imu.csv"));
    sinscal::ImuSample sa, sb;
    std::size_t rows = 0;
    double worst = 0.0;
    while (a.next(sa)) {
      REQUIRE(b.next(sb));
      worst = std::max(worst, (sa.dtheta - sb.dtheta).cwiseAbs().maxCoeff() / sb.dtheta.cwiseAbs().maxCoeff());
      worst = std::max(worst, (sa.dv - sb.dv).cwiseAbs().maxCoeff() / sb.dv.cwiseAbs().maxCoeff());
      ++rows;
    }
    CHECK_FALSE(b.next(sb));
    CHECK(rows == 26400);
    CHECK(worst <= kIncrementAgreement);

    // Outside the model's range: refused unless --extrapolate.
    manifest["temperature_c"] = 70.0;
    write_text_file(dir.file("run/run.json"), manifest.dump());
    const CommandResult outside = run({"compensate", dir.file("run/run.json"), "--params", dir.file("model.json"), "--out", dir.file("c")});
    CHECK(outside.exit_status == 1);
    CHECK_THAT(outside.err, Catch::Contains("model.json: temperature_range_c: the run's temperature 70") &&
                                Catch::Contains("outside the model's range [-20"));
    CHECK_FALSE(std::filesystem::exists(dir.file("c")));
    CHECK(run({"compensate", dir.file("run/run.json"), "--params", dir.file("model.json"), "--out", dir.file("c"), "--extrapolate", "--quiet"}).exit_status == 0);
    // The temp_c column of imu.csv wins over run.json: a column of 40 degC with temperature_c 70.
    {
      std::string with_column;
      std::istringstream lines(sinscal::test::read_text_file(dir.file("run/imu.csv")));
      std::string line;
      bool header = true;
      while (std::getline(lines, line)) {
        with_column += line + (header ? ",temp_c\n" : ",40\n");
        header = false;
      }
      write_text_file(dir.file("run/imu_t.csv"), with_column);
      nlohmann::json with_imu_column = manifest;
      with_imu_column["imu"] = "imu_t.csv";
      write_text_file(dir.file("run/run_t.json"), with_imu_column.dump());
      const CommandResult column = run({"compensate", dir.file("run/run_t.json"), "--params", dir.file("model.json"), "--out", dir.file("e")});
      INFO(column.describe());
      CHECK(column.exit_status == 0);
      CHECK_THAT(column.out, Catch::Contains("model.json at 40 degC"));
      CHECK(read_text_file(dir.file("e/imu.csv")) == read_text_file(dir.file("a/imu.csv")));
    }
    // A run without a temperature.
    manifest.erase("temperature_c");
    write_text_file(dir.file("run/run.json"), manifest.dump());
    const CommandResult without = run({"compensate", dir.file("run/run.json"), "--params", dir.file("model.json"), "--out", dir.file("d")});
    CHECK(without.exit_status == 1);
    CHECK_THAT(without.err, Catch::Contains("run.json: temperature_c: missing: a campaign model is evaluated at the run's temperature"));
  }

  SECTION("export: json carries the model, the other formats say they have no place for it") {
    const CommandResult json = run({"export", dir.file("model.json"), "--format", "json", "--temperature", "40"});
    INFO(json.describe());
    REQUIRE(json.exit_status == 0);
    const nlohmann::json exported = nlohmann::json::parse(json.out);
    CHECK(exported["temperature_model_evaluated_at_c"] == 40.0);
    CHECK(exported["temperature_model"]["degree"] == 1);
    const CommandResult kalibr = run({"export", dir.file("model.json"), "--format", "openvins-kalibr"});
    CHECK(kalibr.exit_status == 0);
    CHECK_THAT(kalibr.err, Catch::Contains("warning: openvins-kalibr: a temperature model has no place in this format: the "
                                           "parameters are the campaign model's values at 25 degC"));
    CHECK_THAT(kalibr.out, Catch::Contains("# Note: a temperature model has no place in this format"));
    const CommandResult outside = run({"export", dir.file("model.json"), "--format", "text", "--temperature", "80"});
    CHECK(outside.exit_status == 1);
    CHECK_THAT(outside.err, Catch::Contains("outside the model's range"));
    const CommandResult not_a_model = run({"export", dir.file("run/truth.json"), "--format", "text", "--temperature", "30"});
    CHECK(not_a_model.exit_status == 1);
    CHECK_THAT(not_a_model.err, Catch::Contains("--temperature applies to a campaign model"));
  }
}

TEST_CASE("campaign: bad inputs are refused with the file and the JSON path", "[cli][campaign]") {
  const TemporaryDirectory dir;
  REQUIRE(run({"simulate", kShort, "--imu", kNavigation, "--out", dir.file("run"), "--no-noise", "--quiet"}).exit_status == 0);
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("run/truth.json")));
  std::vector<std::string> results;
  for (std::size_t j = 0; j < kTemperatures.size(); ++j) {
    results.push_back(dir.file("result" + std::to_string(j) + ".json"));
    write_text_file(results.back(), synthetic_result(truth, kTemperatures[j], 25.0, 1e-3).dump());
  }
  const auto campaign = [&](const std::vector<std::string>& files, const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {"campaign"};
    args.insert(args.end(), files.begin(), files.end());
    args.insert(args.end(), {"--out", dir.file("model.json")});
    args.insert(args.end(), extra.begin(), extra.end());
    return run(args);
  };
  SECTION("a result without run.temperature_c") {
    nlohmann::json r = synthetic_result(truth, 10.0, 25.0, 1e-3);
    r.erase("run");
    write_text_file(results[1], r.dump());
    const CommandResult c = campaign(results);
    CHECK(c.exit_status == 1);
    CHECK_THAT(c.err, Catch::Contains("result1.json: run.temperature_c: missing: the calibration has no temperature"));
  }
  SECTION("results with other states") {
    nlohmann::json r = synthetic_result(truth, 10.0, 25.0, 1e-3);
    r["covariance"]["states"][10] = "gyro.misalignment[0]";
    r["state_estimate"]["gyro.misalignment[0]"] = 0.0;
    write_text_file(results[2], r.dump());
    const CommandResult c = campaign(results);
    CHECK(c.exit_status == 1);
    CHECK_THAT(c.err, Catch::Contains("result2.json: covariance.states: has no state gyro.scale_factor_error[1]"));
  }
  SECTION("too few runs or temperatures for the degree") {
    const CommandResult c = campaign({results[0], results[1], results[2]});
    CHECK(c.exit_status == 1);
    CHECK_THAT(c.err, Catch::Contains("degree 2 needs at least 4 runs (one more than the coefficients, for the repeatability), got 3"));
    const CommandResult d = campaign({results[2], results[3], results[4], results[4]});
    CHECK(d.exit_status == 1);
    CHECK_THAT(d.err, Catch::Contains("degree 2 needs at least 3 distinct temperatures, the runs have 2"));
  }
  SECTION("a covariance that is not positive definite names its file") {
    nlohmann::json r = synthetic_result(truth, 10.0, 25.0, 1e-3);
    r["covariance"]["matrix"][7][7] = -1.0;
    write_text_file(results[3], r.dump());
    const CommandResult c = campaign(results);
    CHECK(c.exit_status == 1);
    CHECK_THAT(c.err, Catch::Contains("result3.json: covariance: the covariance is not positive definite"));
  }
  SECTION("bad usage") {
    CHECK(campaign(results, {"--degree", "-1"}).exit_status == 2);
    CHECK(campaign(results, {"--reference-temperature", "x"}).exit_status == 2);
    CHECK(run({"campaign", "--out", dir.file("model.json")}).exit_status == 2);
  }
  CHECK_FALSE(std::filesystem::exists(dir.file("model.json")));
}

TEST_CASE("calibrate: run.json's temperature_c is the result's run.temperature_c", "[cli][campaign]") {
  const TemporaryDirectory dir;
  REQUIRE(run({"simulate", kShort, "--imu", kNavigation, "--out", dir.file("run"), "--quiet"}).exit_status == 0);
  nlohmann::json manifest = nlohmann::json::parse(read_text_file(dir.file("run/run.json")));
  manifest["temperature_c"] = -12.5;
  write_text_file(dir.file("run/run.json"), manifest.dump());
  const CommandResult c = run({"calibrate", dir.file("run/run.json"), "--out", dir.file("result.json"), "--quiet"});
  INFO(c.describe());
  REQUIRE(c.exit_status == 0);
  const nlohmann::json result = nlohmann::json::parse(read_text_file(dir.file("result.json")));
  CHECK(result["run"]["temperature_c"]["mean"] == -12.5);
  CHECK(result["run"]["temperature_c"]["source"] == "run.json");
  manifest["temperature_c"] = 300.0;
  write_text_file(dir.file("run/run.json"), manifest.dump());
  const CommandResult kelvin = run({"calibrate", dir.file("run/run.json"), "--out", dir.file("result2.json")});
  CHECK(kelvin.exit_status == 1);
  CHECK_THAT(kelvin.err, Catch::Contains("run.json: temperature_c: expected a temperature in degC within [-273.15, 200], got 300"));
}
