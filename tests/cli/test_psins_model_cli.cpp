// --model gyro-full-accel-lower (alias psins) on the command line: the layout's 27 states with the
// SPEC names of the entries estimated.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kShort = std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/short.json";
}  // namespace

TEST_CASE("observability --model psins: the gyro's six installation states, the accelerometer's lower three",
          "[cli][psins]") {
  const TemporaryDirectory dir;
  for (const std::string name : {"psins", "gyro-full-accel-lower"}) {
    const CommandResult r = run_command({kExe, "observability", kShort, "--observe", "velocity", "--model", name,
                                         "--json", dir.file("obs.json")});
    INFO(r.describe());
    REQUIRE(r.exit_status == 0);
    CHECK_THAT(r.out, Catch::Contains("model gyro-full-accel-lower (27 states)"));
    const nlohmann::json j = nlohmann::json::parse(read_text_file(dir.file("obs.json")));
    std::vector<std::string> installation;
    for (const nlohmann::json& state : j["states"]) {
      const std::string s = state.get<std::string>();
      if (s.find("installation") != std::string::npos) installation.push_back(s);
    }
    CHECK(j["states"].size() == 27);
    CHECK(installation == std::vector<std::string>{"gyro.installation[0][1]", "gyro.installation[0][2]",
                                                   "gyro.installation[1][0]", "gyro.installation[1][2]",
                                                   "gyro.installation[2][0]", "gyro.installation[2][1]",
                                                   "accelerometer.installation[1][0]",
                                                   "accelerometer.installation[2][0]",
                                                   "accelerometer.installation[2][1]"});
  }
  CHECK(run_command({kExe, "observability", kShort, "--model", "PSINS"}).exit_status == 2);
}
