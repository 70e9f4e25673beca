// report/budget_json through `sinscal navigate RESULT.json --budget`: the navigation budget of the
// quick start's result against a Monte Carlo of 1000 parameter draws from its covariance
// (docs/navigate.md "The budget of a calibration"), and the JSON of docs/formats.md section 5.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "../cli/run_command.hpp"

using namespace sinscal::test;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
// The acceptance: within 10 % of 1000 draws (relative standard error of a root-mean-square
// of 1000 draws ~2.2 %, so 10 % is ~4.5 standard errors).
constexpr double kMonteCarloTolerance = 0.10;
constexpr int kDraws = 1000;

double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(a), std::abs(b)); }
}  // namespace

TEST_CASE("the quick start's navigation budget within 10 % of a 1000-draw Monte Carlo at 1 h and 48 h",
          "[cli][navigate][budget]") {
  const TemporaryDirectory dir;
  const auto sim = run_command({kExe, "simulate", kSource + "/data/sequences/imupos19.json", "--imu",
                                kSource + "/data/imus/navigation_grade.json", "--out", dir.file("run"), "--seed", "1",
                                "--quiet"});
  REQUIRE(sim.exit_status == 0);
  const auto cal = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("result.json"), "--quiet"});
  INFO(cal.describe());
  REQUIRE(cal.exit_status == 0);
  const auto nav = run_command({kExe, "navigate", dir.file("result.json"), "--budget", "--monte-carlo",
                                std::to_string(kDraws), "--json", dir.file("budget.json")});
  INFO(nav.describe());
  REQUIRE(nav.exit_status == 0);
  const nlohmann::json j = nlohmann::json::parse(read_text_file(dir.file("budget.json")));
  const nlohmann::json& b = j["budget"];
  const nlohmann::json& mc = j["monte_carlo"]["budget"];
  REQUIRE(b["t_s"].size() == 48 * 60 + 1);  // one row a minute over the default 48 h
  CHECK(b["t_s"][0] == 0.0);
  for (const std::size_t minute : {std::size_t{60}, std::size_t{48 * 60}}) {
    CHECK(b["t_s"][minute].get<double>() == static_cast<double>(minute) * 60.0);
    for (const char* key : {"position_sigma_m", "velocity_sigma_mps", "heading_sigma_rad"}) {
      const double propagated = b[key][minute].get<double>();
      const double drawn = mc[key][minute].get<double>();
      INFO(key << " at " << minute / 60 << " h: propagated " << propagated << ", Monte Carlo " << drawn);
      CHECK(propagated > 0.0);
      CHECK(relative(propagated, drawn) < kMonteCarloTolerance);
    }
  }
  CHECK_THAT(nav.out, Catch::Contains("Monte Carlo of 1000 draws"));
}

TEST_CASE("navigate --budget: a parameter file without a covariance, and --series, are refused", "[cli][navigate][budget]") {
  const TemporaryDirectory dir;
  const auto params = run_command({kExe, "navigate", kSource + "/data/params/navigation_grade_example.json", "--budget"});
  CHECK(params.exit_status == 1);
  CHECK_THAT(params.err, Catch::Contains("navigation_grade_example.json") && Catch::Contains("covariance"));
  const auto series = run_command({kExe, "navigate", kSource + "/data/params/navigation_grade_example.json", "--budget",
                                   "--series", dir.file("s")});
  CHECK(series.exit_status == 2);
  const auto mc = run_command({kExe, "navigate", kSource + "/data/params/navigation_grade_example.json", "--monte-carlo", "10"});
  CHECK(mc.exit_status == 2);
}
