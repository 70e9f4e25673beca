// The help texts: `sinscal --help` lists every command in one short line, each command's --help holds
// the detail, and the man page (docs/man/sinscal.1.in) documents every command the executable has.
#include <catch2/catch.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"

using sinscal::test::run_command;

namespace {
const std::string kExe = SINSCAL_EXE;
// A command's line in `sinscal --help`: two-column layout of CLI11 (30 columns of name) plus the summary.
constexpr std::size_t kMaxSummaryLineLength = 110;

// The commands listed under "Subcommands:" of `sinscal --help`, with their lines.
std::vector<std::pair<std::string, std::string>> listed_commands(const std::string& help) {
  std::vector<std::pair<std::string, std::string>> commands;
  std::istringstream lines(help);
  bool in_list = false;
  for (std::string line; std::getline(lines, line);) {
    if (line == "Subcommands:") {
      in_list = true;
      continue;
    }
    if (!in_list) continue;
    if (line.empty()) break;
    std::istringstream words(line);
    std::string name;
    words >> name;
    commands.emplace_back(name, line);
  }
  return commands;
}
}  // namespace

TEST_CASE("sinscal --help: one short line a command, the detail in each command's --help", "[help]") {
  const auto help = run_command({kExe, "--help"});
  INFO(help.describe());
  REQUIRE(help.exit_status == 0);
  const auto commands = listed_commands(help.out);
  REQUIRE(commands.size() >= 8);
  const std::string man = sinscal::test::read_text_file(std::string(SINSCAL_SOURCE_DIR) + "/docs/man/sinscal.1.in");
  for (const auto& [name, line] : commands) {
    INFO(line);
    CHECK(line.size() <= kMaxSummaryLineLength);
    CHECK(line.find("SPEC") == std::string::npos);
    const auto own = run_command({kExe, name, "--help"});
    CHECK(own.exit_status == 0);
    // The command's own help starts with its summary and ends with the longer description.
    const std::string summary = line.substr(line.find_first_not_of(' ', line.find(name) + name.size()));
    CHECK(own.out.rfind(summary, 0) == 0);
    CHECK(own.out.find("Usage: sinscal " + name + " [OPTIONS]") != std::string::npos);
    CHECK(man.find(".BI \"" + name + " ") != std::string::npos);
  }
}

TEST_CASE("sinscal --version prints the project version", "[help]") {
  // The version of the top-level CMakeLists.txt's project() line.
  const std::string cmake = sinscal::test::read_text_file(std::string(SINSCAL_SOURCE_DIR) + "/CMakeLists.txt");
  const std::string key = "project(sinscal VERSION ";
  const std::size_t at = cmake.find(key);
  REQUIRE(at != std::string::npos);
  const std::string project_version = cmake.substr(at + key.size(), cmake.find_first_of(" )", at + key.size()) - at - key.size());
  const auto version = run_command({kExe, "--version"});
  CHECK(version.exit_status == 0);
  CHECK(version.out == "sinscal " + project_version + "\n");
}
