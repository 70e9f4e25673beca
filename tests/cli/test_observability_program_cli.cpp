// sinscal observability --program-sigma-deg (issue 30): the sequence as the program reference.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "run_command.hpp"

using sinscal::test::CommandResult;
using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;
}  // namespace

TEST_CASE("observability --program-sigma-deg: imupos19 with the program is of full rank", "[cli][observability][program]") {
  const TemporaryDirectory dir;
  const CommandResult r = run_command({kExe, "observability", "imupos19", "--observe", "velocity", "--program-sigma-deg",
                                       "0.000555556", "--json", dir.file("obs.json")});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  CHECK_THAT(r.out, Catch::Contains("reference: the program"));
  CHECK_THAT(r.out, Catch::Contains("rank 30 of 30"));
  const nlohmann::json j = nlohmann::json::parse(read_text_file(dir.file("obs.json")));
  CHECK(j["rank"] == 30);
  CHECK(j["settings"]["program_sigma_deg"].get<double>() == 0.000555556);
}

TEST_CASE("observability --program-sigma-deg: with --observe velocity+attitude is an error", "[cli][observability][program]") {
  const CommandResult r = run_command({kExe, "observability", "imupos19", "--program-sigma-deg", "0.001"});
  INFO(r.describe());
  CHECK(r.exit_status == 2);  // options that do not go together: usage (docs/formats.md section 7)
  CHECK_THAT(r.err, Catch::Contains("expected --observe velocity"));
}
