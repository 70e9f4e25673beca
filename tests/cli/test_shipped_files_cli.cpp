// Short names of the shipped files (cli/shipped_files.hpp), run from the build tree: the build's
// executable finds the source tree's data/. The installed layout is tested by tests/install/.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "run_command.hpp"

using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kData = std::string(SINSCAL_SOURCE_DIR) + "/data";
}  // namespace

TEST_CASE("short names: the same bytes as the full paths, for every command that takes a shipped file",
          "[shipped]") {
  const TemporaryDirectory dir;
  const auto by_name = run_command(
      {kExe, "simulate", "short", "--imu", "navigation_grade", "--out", "a", "--seed", "3", "--quiet"}, {dir.path().string(), ""});
  INFO(by_name.describe());
  REQUIRE(by_name.exit_status == 0);
  const auto by_path = run_command({kExe, "simulate", kData + "/sequences/short.json", "--imu",
                                    kData + "/imus/navigation_grade.json", "--out", "b", "--seed", "3", "--quiet"},
                                   {dir.path().string(), ""});
  REQUIRE(by_path.exit_status == 0);
  for (const char* file : {"imu.csv", "reference.csv"}) {
    CHECK(sinscal::test::read_text_file(dir.file(std::string("a/") + file)) ==
          sinscal::test::read_text_file(dir.file(std::string("b/") + file)));
  }

  const auto calibrate = run_command(
      {kExe, "calibrate", "a/run.json", "--config", "navigation_grade", "--out", "r.json", "--quiet"}, {dir.path().string(), ""});
  INFO(calibrate.describe());
  CHECK(calibrate.exit_status == 0);
  const auto observability = run_command({kExe, "observability", "short", "--config", "navigation_grade"}, {dir.path().string(), ""});
  CHECK(observability.exit_status == 0);
  const auto decompose = run_command({kExe, "decompose", "navigation_grade_example"}, {dir.path().string(), ""});
  CHECK(decompose.exit_status == 0);
  const auto decompose_path = run_command({kExe, "decompose", kData + "/params/navigation_grade_example.json"}, {dir.path().string(), ""});
  // The table's first line names the file read; the rest is the same.
  CHECK(decompose.out.substr(decompose.out.find('\n')) == decompose_path.out.substr(decompose_path.out.find('\n')));
  const auto navigate = run_command({kExe, "navigate", "navigation_grade_example", "--hours", "0.01"}, {dir.path().string(), ""});
  CHECK(navigate.exit_status == 0);
}

TEST_CASE("short names: an existing file wins, an unknown name is reported as given", "[shipped]") {
  const TemporaryDirectory dir;
  // A local file called "short" (not JSON) shadows the shipped sequence of that name.
  sinscal::test::write_text_file(dir.file("short"), "not a sequence\n");
  const auto shadowed = run_command({kExe, "observability", "short"}, {dir.path().string(), ""});
  INFO(shadowed.describe());
  CHECK(shadowed.exit_status == 1);
  CHECK_THAT(shadowed.err, Catch::StartsWith("sinscal: error: short:"));

  const auto unknown = run_command({kExe, "simulate", "no_such_sequence", "--imu", "navigation_grade", "--out", "o"},
                                   {dir.path().string(), ""});
  INFO(unknown.describe());
  CHECK(unknown.exit_status == 1);
  CHECK_THAT(unknown.err, Catch::Contains("no_such_sequence"));
}

TEST_CASE("short names: a folder of the same name does not shadow the shipped file", "[shipped]") {
  const TemporaryDirectory dir;
  // The worked example's habit: a run simulated into a folder named like the sequence.
  const auto simulated =
      run_command({kExe, "simulate", "short", "--imu", "navigation_grade", "--out", "short", "--quiet"}, {dir.path().string(), ""});
  INFO(simulated.describe());
  REQUIRE(simulated.exit_status == 0);
  const auto observability = run_command({kExe, "observability", "short"}, {dir.path().string(), ""});
  INFO(observability.describe());
  CHECK(observability.exit_status == 0);
}

TEST_CASE("short names: the mems_grade config and IMU spec (each with a description) load by name", "[shipped][mems]") {
  const TemporaryDirectory dir;
  const auto simulate = run_command({kExe, "simulate", "short", "--imu", "mems_grade", "--out", "m", "--seed", "1", "--quiet"},
                                    {dir.path().string(), ""});
  INFO(simulate.describe());
  CHECK(simulate.exit_status == 0);
  const auto observability = run_command({kExe, "observability", "short", "--config", "mems_grade"}, {dir.path().string(), ""});
  INFO(observability.describe());
  CHECK(observability.exit_status == 0);
}
