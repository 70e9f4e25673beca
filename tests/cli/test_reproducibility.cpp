// Reproducibility: the same inputs and seed give byte-identical outputs, for every
// command that writes files. Each command runs twice into two folders; every output file and
// stdout are compared byte for byte. A different seed must change the simulated data (the
// comparison is able to fail).
#include <catch2/catch.hpp>
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "run_command.hpp"

using sinscal::test::CommandResult;
using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;
namespace fs = std::filesystem;

namespace {

const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
const std::string kShort = kSource + "/data/sequences/short.json";
const std::string kNavigationImu = kSource + "/data/imus/navigation_grade.json";
const std::string kExampleParams = kSource + "/data/params/navigation_grade_example.json";

/// Runs `argv` (after the executable) with "{out}" replaced by `out`; requires success.
CommandResult run_into(std::vector<std::string> argv, const std::string& out) {
  for (std::string& argument : argv) {
    const std::size_t at = argument.find("{out}");
    if (at != std::string::npos) argument.replace(at, 5, out);
  }
  argv.insert(argv.begin(), kExe);
  const CommandResult r = run_command(argv);
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  return r;
}

/// Every regular file under `folder`, by relative path.
std::vector<std::string> files_under(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    if (entry.is_regular_file()) names.push_back(fs::relative(entry.path(), folder).string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

/// Runs the command twice, into {out} = a/ and b/, and compares every file and stdout.
void check_reproducible(const std::vector<std::string>& argv, std::size_t expected_files) {
  const TemporaryDirectory dir;
  fs::create_directories(dir.path() / "a");
  fs::create_directories(dir.path() / "b");
  const CommandResult first = run_into(argv, dir.file("a"));
  const CommandResult second = run_into(argv, dir.file("b"));
  const std::vector<std::string> files = files_under(dir.path() / "a");
  CHECK(files.size() == expected_files);
  CHECK(files_under(dir.path() / "b") == files);
  for (const std::string& name : files) {
    INFO(argv.front() << ": " << name);
    const std::string a = read_text_file(dir.path() / "a" / name);
    CHECK_FALSE(a.empty());
    CHECK(a == read_text_file(dir.path() / "b" / name));
  }
  // The printed report names the output folder; with it replaced, the text is the same too.
  std::string out_a = first.out;
  std::string out_b = second.out;
  for (std::size_t at; (at = out_a.find(dir.file("a"))) != std::string::npos;) out_a.replace(at, dir.file("a").size(), "{out}");
  for (std::size_t at; (at = out_b.find(dir.file("b"))) != std::string::npos;) out_b.replace(at, dir.file("b").size(), "{out}");
  CHECK(out_a == out_b);
}

}  // namespace

TEST_CASE("reproducible: simulate with the same seed writes the same four files, another seed does not",
          "[cli][trust][reproducibility]") {
  check_reproducible({"simulate", kShort, "--imu", kNavigationImu, "--out", "{out}/run", "--seed", "11"}, 4);
  const TemporaryDirectory dir;
  run_into({"simulate", kShort, "--imu", kNavigationImu, "--out", "{out}/s11", "--seed", "11", "--quiet"}, dir.path().string());
  run_into({"simulate", kShort, "--imu", kNavigationImu, "--out", "{out}/s12", "--seed", "12", "--quiet"}, dir.path().string());
  CHECK(read_text_file(dir.file("s11/imu.csv")) != read_text_file(dir.file("s12/imu.csv")));
  CHECK(read_text_file(dir.file("s11/truth.json")) != read_text_file(dir.file("s12/truth.json")));
}

TEST_CASE("reproducible: calibrate, compensate and export of the same run", "[cli][trust][reproducibility]") {
  const TemporaryDirectory dir;
  run_into({"simulate", kShort, "--imu", kNavigationImu, "--out", "{out}/run", "--seed", "5", "--quiet"},
           dir.path().string());
  const std::string run = dir.file("run/run.json");
  SECTION("calibrate: result and history") {
    check_reproducible({"calibrate", run, "--out", "{out}/result.json", "--history", "{out}/history.csv", "--truth",
                        dir.file("run/truth.json")},
                       2);
  }
  SECTION("calibrate with the velocity observation and the lower-triangular model") {
    check_reproducible({"calibrate", run, "--out", "{out}/result.json", "--observe", "velocity", "--model",
                        "lower-triangular"},
                       1);
  }
  SECTION("compensate") {
    check_reproducible({"compensate", run, "--params", dir.file("run/truth.json"), "--out", "{out}/compensated"}, 2);
  }
  SECTION("export") {
    check_reproducible({"export", dir.file("run/truth.json"), "--format", "json", "--out", "{out}/export.json"}, 1);
  }
}

TEST_CASE("reproducible: navigate JSON and series", "[cli][trust][reproducibility]") {
  check_reproducible({"navigate", kExampleParams, "--hours", "0.5", "--json", "{out}/navigate.json", "--series",
                      "{out}/series"},
                     4);
}

TEST_CASE("reproducible: observability JSON", "[cli][trust][reproducibility]") {
  check_reproducible({"observability", kShort, "--json", "{out}/observability.json"}, 1);
}

TEST_CASE("reproducible: decompose JSON", "[cli][trust][reproducibility]") {
  check_reproducible({"decompose", kExampleParams, "--json", "{out}/decomposition.json"}, 1);
}
