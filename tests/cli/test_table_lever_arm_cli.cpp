// sinscal simulate + calibrate with the table lever arm end to end: the IMU spec's
// "table_lever_arm", truth.json, the config's known value, the term table-lever-arm, the result's
// "table_lever_arm" and the table in mm, the refusal with a useful message when it is left out, and
// the observability analysis of the term.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "scenario_files.hpp"

using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
// The issue's acceptance criterion for a consistent filter.
constexpr double kThreeSigma = 3.0;
// The predicted sigma of the table lever arm against calibrate's on the same sequence and terms
// (tests/observability/test_observability.cpp: the 1 % of every state; measured here 0.5 %, a
// noisy run linearised at its estimate against the prediction at zero errors).
constexpr double kSigmaAgreement = 0.01;
// The lever arm written in the spec as "5 cm", "-8 cm", "12 cm" [m].
const double kLeverArm[3] = {0.05, -0.08, 0.12};

// short.json's 18 rotations with 60 deg/s^2 ramps, navigation_grade.json mounted at kLeverArm.
void simulate_offset(const TemporaryDirectory& dir) {
  sinscal::test::write_ramped_short_sequence(kSource, dir.file("seq.json"), 60.0);
  nlohmann::json imu = nlohmann::json::parse(read_text_file(kSource + "/data/imus/navigation_grade.json"));
  imu["table_lever_arm"] = {"5 cm", "-8 cm", "12 cm"};
  write_text_file(dir.file("imu.json"), imu.dump());
  const auto sim = run_command({kExe, "simulate", dir.file("seq.json"), "--imu", dir.file("imu.json"), "--out",
                                dir.file("run"), "--seed", "6", "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
}
}  // namespace

TEST_CASE("simulate + calibrate: the table lever arm known, estimated and left out", "[cli][calibrate][table_lever_arm]") {
  const TemporaryDirectory dir;
  simulate_offset(dir);
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("run/truth.json")));
  REQUIRE(truth.contains("table_lever_arm"));
  for (std::size_t i = 0; i < 3; ++i) CHECK(truth["table_lever_arm"][i].get<double>() == Approx(kLeverArm[i]).epsilon(1e-12));

  SECTION("known: the config's value, every parameter within 3 sigma") {
    write_text_file(dir.file("cal.json"), R"({"table_lever_arm": {"value_m": [0.05, -0.08, 0.12]}})");
    const auto run = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--config",
                                  dir.file("cal.json"), "--truth", dir.file("run/truth.json")});
    INFO(run.describe());
    REQUIRE(run.exit_status == 0);
    CHECK_THAT(run.out, Catch::Contains("24 of 24 parameters within 3 sigma of the truth"));
    const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("r.json")));
    CHECK(r["table_lever_arm"]["estimated"] == false);
    CHECK(r["table_lever_arm"]["value_m"][2].get<double>() == 0.12);
    CHECK(r["settings"]["table_lever_arm"]["value_m"][1].get<double>() == -0.08);
    CHECK(r["covariance"]["states"].size() == 30);
  }
  SECTION("estimated: the term table-lever-arm, r within 3 sigma, shown in mm") {
    const auto run = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--terms",
                                  "table-lever-arm", "--truth", dir.file("run/truth.json")});
    INFO(run.describe());
    REQUIRE(run.exit_status == 0);
    CHECK_THAT(run.out, Catch::Contains("27 of 27 parameters within 3 sigma of the truth"));
    CHECK_THAT(run.out, Catch::Contains("table_lever_arm[2]    mm"));
    const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("r.json")));
    CHECK(r["settings"]["terms"] == "table-lever-arm");
    CHECK(r["table_lever_arm"]["estimated"] == true);
    CHECK(r["covariance"]["states"].back() == "table_lever_arm[2]");
    for (std::size_t i = 0; i < 3; ++i) {
      const double error = r["table_lever_arm"]["value_m"][i].get<double>() - kLeverArm[i];
      const double sigma = r["table_lever_arm"]["sigma_m"][i].get<double>();
      INFO("component " << i << ": error " << error * 1e3 << " mm, sigma " << sigma * 1e3 << " mm");
      CHECK(sigma > 0.0);
      CHECK(std::abs(error) < kThreeSigma * sigma);
    }
  }
  SECTION("left out: refused, the message names the table lever arm, nothing written") {
    const auto run = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--quiet"});
    INFO(run.describe());
    CHECK(run.exit_status == 1);
    CHECK_THAT(run.err, Catch::Contains("calibration failed, nothing written"));
    CHECK_THAT(run.err, Catch::Contains("largest while the table turns"));
    CHECK_THAT(run.err, Catch::Contains("\"table_lever_arm\": {\"value_m\": [x, y, z]}"));
    CHECK_FALSE(std::filesystem::exists(dir.file("r.json")));
  }
}

TEST_CASE("observability analyses the table lever arm and agrees with calibrate", "[cli][observability][table_lever_arm]") {
  const TemporaryDirectory dir;
  simulate_offset(dir);
  const auto cal = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--terms",
                                "table-lever-arm", "--quiet"});
  INFO(cal.describe());
  REQUIRE(cal.exit_status == 0);
  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("r.json")));

  const auto obs = run_command({kExe, "observability", dir.file("seq.json"), "--terms", "table-lever-arm", "--json",
                                dir.file("obs.json")});
  INFO(obs.describe());
  REQUIRE(obs.exit_status == 0);
  const nlohmann::json j = nlohmann::json::parse(read_text_file(dir.file("obs.json")));
  const std::vector<std::string> states = j["states"].get<std::vector<std::string>>();
  REQUIRE(states.size() == 30 + 3);  // the SPEC states and the table lever arm
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t k = states.size() - 3 + i;
    CHECK(states[k] == "table_lever_arm[" + std::to_string(i) + "]");
    const double predicted = j["predicted_sigma"][k].get<double>();
    const double actual = r["table_lever_arm"]["sigma_m"][i].get<double>();
    INFO("table_lever_arm[" << i << "]: predicted " << predicted * 1e3 << " mm, calibrate " << actual * 1e3 << " mm");
    CHECK(std::abs(predicted / actual - 1.0) < kSigmaAgreement);
  }

  // The config's "terms" turn it on as well.
  write_text_file(dir.file("cal.json"), R"({"terms": ["table-lever-arm"]})");
  const auto config = run_command({kExe, "observability", dir.file("seq.json"), "--config", dir.file("cal.json"),
                                   "--json", dir.file("obs2.json")});
  INFO(config.describe());
  REQUIRE(config.exit_status == 0);
  CHECK(nlohmann::json::parse(read_text_file(dir.file("obs2.json")))["states"].back() == "table_lever_arm[2]");
}
