// The report library on a short simulated run: the page's sections and figures, the limits (a check
// that can fail does), the engineering units, bad spec files, determinism. The page in a real
// browser: test_report_browser.py.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <regex>

#include "../cli/run_command.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/report/report.hpp"

using namespace sinscal;
using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {

const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
constexpr std::size_t kMaxReportBytes = 5u * 1024u * 1024u;  // the issue's limit per report
// Values in the checks are converted from the JSON's SI numbers: equal to the last bits.
constexpr double kUnitTolerance = 1e-12;

/// The short sequence (264 s) simulated and calibrated once per test case, with its history.
struct ShortRun {
  TemporaryDirectory dir{"sinscal_report"};
  std::string result = dir.file("result.json");
  std::string history = dir.file("history.csv");
  ShortRun() {
    const auto sim = run_command({kExe, "simulate", kSource + "/data/sequences/short.json", "--imu",
                                  kSource + "/data/imus/navigation_grade.json", "--out", dir.file("run"), "--seed", "3",
                                  "--quiet"});
    REQUIRE(sim.exit_status == 0);
    const auto cal = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", result, "--history", history,
                                  "--quiet"});
    INFO(cal.describe());
    REQUIRE(cal.exit_status == 0);
  }
  report::ReportRequest request(const std::string& spec = "") const {
    report::ReportRequest r;
    r.result_path = result;
    r.history_path = history;
    r.spec_path = spec;
    r.software_version = "test";
    r.budget_hours = 2.0;
    return r;
  }
};

double sigma_of(const nlohmann::json& result, const std::string& triad, const std::string& member, int i) {
  return result["sigma"][triad][member][i].get<double>();
}

}  // namespace

TEST_CASE("a report of a short run: every section, one figure per group, no file loaded, deterministic", "[report]") {
  const ShortRun run;
  const report::ReportOutcome a = report::report_run(run.request());
  const report::ReportOutcome b = report::report_run(run.request());
  CHECK(a.html == b.html);
  CHECK(a.html.size() < kMaxReportBytes);
  for (const char* id : {"identification", "parameters", "decomposition", "convergence", "consistency", "timeline", "noise",
                         "observability", "budget"}) {
    INFO(id);
    CHECK(a.html.find("<section id=\"" + std::string(id) + "\"") != std::string::npos);
  }
  CHECK(a.html.find("<section id=\"limits\"") == std::string::npos);  // no spec file
  // Convergence: 8 groups (attitude, velocity, 3 per triad); NIS; time line; 3 budget panels.
  CHECK(a.figures == 8 + 1 + 1 + 3);
  CHECK(std::count(a.html.begin(), a.html.end(), '\n') > 100);
  // Nothing that loads a file: no src or href on any element, a policy that forbids loads.
  CHECK_FALSE(std::regex_search(a.html, std::regex("<(script|link|img|iframe)[^>]+(src|href)=")));
  CHECK(a.html.find("default-src 'none'") != std::string::npos);
  // The SHA-256 of the result file is in the identification (64 hex digits).
  CHECK(std::regex_search(a.html, std::regex("<code class=\"hash\">[0-9a-f]{64}</code>")));
}

TEST_CASE("the limits of a spec file: values in engineering units, a tight limit fails", "[report]") {
  const ShortRun run;
  const nlohmann::json result = nlohmann::json::parse(read_text_file(run.result));
  const std::string spec = run.dir.file("limits.json");
  write_text_file(spec, R"({"description": "test", "limits": [
      {"name": "gyro.bias", "max_sigma": "1 deg/h", "max_expanded": "1e-9 deg/h"},
      {"name": "accelerometer.scale_factor_error[2]", "max_abs": "1000 ppm"},
      {"name": "gyro.mu_inf", "max_abs": "1 deg"},
      {"name": "navigation.heading", "at": "1 h", "max_sigma": "1 deg"}]})");
  const report::ReportOutcome outcome = report::report_run(run.request(spec));
  REQUIRE(outcome.checks.size() == 3 + 3 + 1 + 1 + 1);
  CHECK_FALSE(outcome.pass);
  for (int i = 0; i < 3; ++i) {
    const report::LimitCheck& sigma = outcome.checks[static_cast<std::size_t>(i)];
    const report::LimitCheck& expanded = outcome.checks[static_cast<std::size_t>(3 + i)];
    CHECK(sigma.name == "gyro.bias[" + std::to_string(i) + "]");
    CHECK(sigma.unit == "deg/h");
    CHECK(sigma.value == Approx(sigma_of(result, "gyro", "bias", i) / units::kDegPerHour).epsilon(kUnitTolerance));
    CHECK(sigma.pass);
    CHECK(expanded.value == Approx(2.0 * sigma.value).epsilon(kUnitTolerance));  // k = 2
    CHECK_FALSE(expanded.pass);  // 1e-9 deg/h: no calibration meets it
  }
  CHECK(outcome.checks[6].unit == "ppm");
  CHECK(outcome.checks[6].pass);
  CHECK(outcome.checks[7].unit == "arcsec");
  CHECK(outcome.checks[8].name == "navigation.heading at 1 h");
  CHECK(outcome.checks[8].unit == "arcmin");
  CHECK(outcome.checks[8].value > 0.0);
  CHECK(outcome.html.find("FAIL: 3 of 9 limits") != std::string::npos);
}

TEST_CASE("bad spec files name the file, the JSON path and what was expected", "[report]") {
  const ShortRun run;
  const std::string spec = run.dir.file("limits.json");
  const auto message = [&](const std::string& text) {
    write_text_file(spec, text);
    try {
      report::report_run(run.request(spec));
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(message(R"({"limits": [{"name": "gyro.bias", "max_sigma": "0.1 m"}]})"),
             Catch::Contains("limits.json: limits[0].max_sigma") && Catch::Contains("angular rate"));
  CHECK_THAT(message(R"({"limits": [{"name": "gyro.bogus", "max_sigma": 1}]})"),
             Catch::Contains("limits[0].name") && Catch::Contains("gyro.bogus"));
  CHECK_THAT(message(R"({"limits": [{"name": "gyro.bias", "maximum": 1}]})"), Catch::Contains("maximum"));
  CHECK_THAT(message(R"({"limits": [{"name": "gyro.bias"}]})"), Catch::Contains("max_abs, max_sigma, max_expanded"));
  CHECK_THAT(message(R"({"limits": [{"name": "navigation.position", "at": "5 h", "max_sigma": 1}]})"),
             Catch::Contains("limits[0].at") && Catch::Contains("after the end of the budget"));
  CHECK_THAT(message(R"({"limits": [)"), Catch::Contains("limits.json"));
}
