// A calibration whose result does not fit names the likely cause on the command line: the
// shipped tactical-grade IMU with the default (navigation-grade) priors fails and names the shipped
// config whose priors fit; PSINS's demo without a reference converges with the terms it holds and
// fails naming the missing --terms without them.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "run_command.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;
using test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kData = std::string(SINSCAL_SOURCE_DIR) + "/data/";
}  // namespace

TEST_CASE("calibrate: the tactical-grade IMU with the default priors fails naming the priors and the config that fits",
          "[cli][calibrate][diagnosis]") {
  const TemporaryDirectory dir;
  const CommandResult sim = run_command({kExe, "simulate", kData + "sequences/imupos19.json", "--imu",
                                         kData + "imus/tactical_grade.json", "--out", dir.file("run"), "--seed", "1"});
  REQUIRE(sim.exit_status == 0);
  const CommandResult bad = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("bad.json")});
  INFO(bad.describe());
  CHECK(bad.exit_status == 1);
  CHECK_THAT(bad.err, Catch::Contains("the priors are too tight for this IMU"));
  CHECK_THAT(bad.err, Catch::Contains("try --config ") && Catch::Contains("configs/tactical_grade.json"));
  CHECK_FALSE(std::filesystem::exists(dir.file("bad.json")));
  const CommandResult good = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("good.json"),
                                          "--config", "tactical_grade", "--quiet"});
  INFO(good.describe());
  REQUIRE(good.exit_status == 0);
  CHECK(nlohmann::json::parse(read_text_file(dir.file("good.json")))["converged"] == true);
}

TEST_CASE("calibrate without a reference, PSINS's demo: converged with its terms, a failure naming them without",
          "[cli][calibrate][diagnosis][psins]") {
  const TemporaryDirectory dir;
  const CommandResult sim = run_command({kExe, "simulate", kData + "sequences/psins19.json", "--imu",
                                         kData + "imus/psins_demo.json", "--out", dir.file("run"), "--no-noise"});
  REQUIRE(sim.exit_status == 0);
  nlohmann::json manifest = nlohmann::json::parse(read_text_file(dir.file("run/run.json")));
  manifest.erase("reference");
  manifest["reference_kind"] = "none";
  write_text_file(dir.file("run/none.json"), manifest.dump());

  const CommandResult good =
      run_command({kExe, "calibrate", dir.file("run/none.json"), "--out", dir.file("good.json"), "--terms",
                   "size-effect,quadratic-scale-factor,time-offset"});
  INFO(good.describe());
  REQUIRE(good.exit_status == 0);
  CHECK_THAT(good.out, Catch::Contains("converged"));
  CHECK_THAT(good.err, !Catch::Contains("NOT converged"));
  const nlohmann::json result = nlohmann::json::parse(read_text_file(dir.file("good.json")));
  CHECK(result["converged"] == true);
  CHECK_FALSE(result.contains("not_converged"));

  // One pass only: the result fits but has not converged, written with a warning and its cause.
  write_text_file(dir.file("one_pass.json"), R"({"passes": {"max": 1}})");
  const CommandResult one = run_command({kExe, "calibrate", dir.file("run/none.json"), "--out", dir.file("one.json"),
                                         "--terms", "size-effect,quadratic-scale-factor,time-offset", "--config",
                                         dir.file("one_pass.json"), "--quiet"});
  INFO(one.describe());
  REQUIRE(one.exit_status == 0);
  CHECK_THAT(one.err, Catch::Contains("warning") && Catch::Contains("NOT converged after 1 pass(es)") &&
                          Catch::Contains("allow more"));
  const nlohmann::json partial = nlohmann::json::parse(read_text_file(dir.file("one.json")));
  CHECK(partial["converged"] == false);
  CHECK(partial["not_converged"]["likely_cause"] == "passes_exhausted");

  const CommandResult bad = run_command({kExe, "calibrate", dir.file("run/none.json"), "--out", dir.file("bad.json")});
  INFO(bad.describe());
  CHECK(bad.exit_status == 1);
  CHECK_THAT(bad.err, Catch::Contains("largest right after the turns"));
  CHECK_THAT(bad.err, Catch::Contains("--terms size-effect,time-offset,quadratic-scale-factor"));
  CHECK_FALSE(std::filesystem::exists(dir.file("bad.json")));
}
