// sinscal design --program-sigma-deg (issue 30): the candidates scored with the program reference,
// so that "record the attitude" and "trust the program" can be compared before booking the table.
// The designed program simulated by the independent simulator, its reference file removed and the
// program named instead, calibrated: every parameter's sigma within 15 % of the prediction (the
// design tests' criterion for the recorded reference, test_design_against_baseline.cpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"

using nlohmann::json;
using sinscal::test::CommandResult;
using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
// The agreement of calibrate's sigma with the prediction (measured: 1.5 %, the rests'
// trimmed ends and the calibrator's passes being what the prediction leaves out).
constexpr double kPredictionAgreement = 0.15;
// Each commanded angle to 2 arcsec, a turntable's.
const std::string kProgramSigmaDeg = "0.000555556";

double parameter_value(const json& triads, const std::string& state) {
  // "gyro.bias[1]", "accelerometer.installation[2][0]"
  const std::size_t dot = state.find('.');
  const std::size_t bracket = state.find('[');
  const json& group = triads.at(state.substr(0, dot)).at(state.substr(dot + 1, bracket - dot - 1));
  const int i = state[bracket + 1] - '0';
  if (state.size() > bracket + 3 && state[bracket + 3] == '[') return group.at(i).at(state[bracket + 4] - '0').get<double>();
  return group.at(i).get<double>();
}
}  // namespace

TEST_CASE("design --program-sigma-deg predicts calibrate's sigma with the program reference", "[design_cli][program]") {
  const TemporaryDirectory dir;
  const CommandResult design =
      run_command({kExe, "design", "--duration", "10 min", "--observe", "velocity", "--program-sigma-deg",
                   kProgramSigmaDeg, "--out", dir.file("seq.json"), "--json", dir.file("report.json"),
                   "--evaluations", "30", "--frontier", "none"});
  INFO(design.describe());
  REQUIRE(design.exit_status == 0);
  CHECK_THAT(design.out, Catch::Contains("reference: the program"));
  const json report = json::parse(read_text_file(dir.file("report.json")));
  CHECK(report.at("search").at("program_sigma_deg").get<double>() == std::stod(kProgramSigmaDeg));
  CHECK_FALSE(report.at("design").at("common_misalignment_removed").get<bool>());
  const std::vector<std::string> states = report.at("design").at("states").get<std::vector<std::string>>();
  const std::vector<double> predicted = report.at("design").at("predicted_sigma").get<std::vector<double>>();

  const std::string run = dir.file("run");
  const CommandResult sim = run_command({kExe, "simulate", dir.file("seq.json"), "--imu",
                                         kSource + "/data/imus/navigation_grade.json", "--out", run, "--seed", "1",
                                         "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  // The reference file removed, the program named instead (docs/reference_formats.md).
  REQUIRE(std::remove((run + "/reference.csv").c_str()) == 0);
  json manifest = json::parse(read_text_file(run + "/run.json"));
  manifest.erase("reference");
  manifest["reference_kind"] = "program";
  manifest["program"] = "program.json";
  manifest["program_sigma_deg"] = std::stod(kProgramSigmaDeg);
  std::ofstream(run + "/run.json") << manifest.dump();
  std::ofstream(run + "/program.json") << read_text_file(dir.file("seq.json"));
  const CommandResult cal = run_command({kExe, "calibrate", run + "/run.json", "--out", run + "/result.json"});
  INFO(cal.describe());
  REQUIRE(cal.exit_status == 0);
  const json result = json::parse(read_text_file(run + "/result.json"));
  CHECK(result.at("converged").get<bool>());
  double largest = 0.0;
  for (std::size_t i = 6; i < states.size(); ++i) {
    const double sigma = parameter_value(result.at("sigma"), states[i]);
    const double difference = std::abs(sigma / predicted[i] - 1.0);
    largest = std::max(largest, difference);
    INFO(states[i] << ": calibrate sigma " << sigma << ", predicted " << predicted[i]);
    CHECK(difference < kPredictionAgreement);
  }
  WARN("program reference: largest |calibrate sigma / predicted - 1| " << largest);
}

TEST_CASE("design --program-sigma-deg refuses a recorded attitude's observations and a non-positive sigma",
          "[design_cli][program]") {
  const TemporaryDirectory dir;
  const CommandResult attitude = run_command({kExe, "design", "--duration", "10 min", "--program-sigma-deg", "0.001",
                                              "--out", dir.file("seq.json"), "--evaluations", "1"});
  INFO(attitude.describe());
  CHECK(attitude.exit_status == 2);  // options that do not go together: usage (docs/formats.md section 7)
  CHECK_THAT(attitude.err, Catch::Contains("--program-sigma-deg") && Catch::Contains("expected --observe velocity"));
  const CommandResult zero = run_command({kExe, "design", "--duration", "10 min", "--observe", "velocity",
                                          "--program-sigma-deg", "0", "--out", dir.file("seq.json"), "--evaluations", "1"});
  INFO(zero.describe());
  CHECK(zero.exit_status == 2);  // a usage error, as every option's range check (CLI11)
  CHECK_THAT(zero.err, Catch::Contains("--program-sigma-deg") && Catch::Contains("> 0"));
  std::ifstream written(dir.file("seq.json"));
  CHECK_FALSE(written.good());  // nothing written on an error
}
