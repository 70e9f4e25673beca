// report/budget_json through `sinscal navigate RESULT.json --budget`: the navigation budget of the
// quick start's result against a Monte Carlo of 1000 parameter draws from its covariance
// (docs/navigate.md "The budget of a calibration"), and the JSON of docs/formats.md section 5.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../cli/run_command.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/report/budget_json.hpp"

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

TEST_CASE("the quick start's navigation budget, at rest and along imupos19, within 10 % of a 1000-draw Monte Carlo at 1 h and 48 h",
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
  // Within the small-angle range over the whole 48 h: no warning, no linear_model_ends_s.
  CHECK_FALSE(j.contains("linear_model_ends_s"));
  CHECK_THAT(nav.err, !Catch::Contains("small-angle"));

  // The same result with its covariance 1e8 times (sigmas 1e4 times, a MEMS-class calibration): the
  // attitude sigma passes 1 deg, and the budget says from when its figures are an order of magnitude only.
  nlohmann::json coarse = nlohmann::json::parse(read_text_file(dir.file("result.json")));
  for (nlohmann::json& row : coarse["covariance"]["matrix"]) {
    for (nlohmann::json& entry : row) entry = entry.get<double>() * 1e8;
  }
  {
    std::ofstream out(dir.file("coarse.json"));
    out << coarse.dump();
  }
  const auto rough = run_command({kExe, "navigate", dir.file("coarse.json"), "--budget", "--json", dir.file("coarse_budget.json")});
  INFO(rough.describe());
  REQUIRE(rough.exit_status == 0);
  CHECK_THAT(rough.err, Catch::Contains("the small-angle error model no longer holds"));
  const nlohmann::json jc = nlohmann::json::parse(read_text_file(dir.file("coarse_budget.json")));
  REQUIRE(jc.contains("linear_model_ends_s"));
  const double ends = jc["linear_model_ends_s"].get<double>();
  // The first row past 1 deg: the one before it is within.
  const nlohmann::json& cb = jc["budget"];
  for (std::size_t k = 0; k < cb["t_s"].size() && cb["t_s"][k].get<double>() < ends; ++k) {
    CHECK(cb["heading_sigma_rad"][k].get<double>() <= 1.0 * sinscal::units::kDeg);
  }

  // Along the quick start's own sequence (--trajectory, docs/navigate.md), at its site, then at rest.
  const auto along = run_command({kExe, "navigate", dir.file("result.json"), "--budget", "--trajectory", "imupos19",
                                  "--monte-carlo", std::to_string(kDraws), "--json", dir.file("along.json")});
  INFO(along.describe());
  REQUIRE(along.exit_status == 0);
  CHECK_THAT(along.out, Catch::Contains("along ") && Catch::Contains("imupos19.json"));
  const nlohmann::json a = nlohmann::json::parse(read_text_file(dir.file("along.json")));
  REQUIRE(a["budget"]["t_s"].size() == 48 * 60 + 1);
  CHECK_THAT(a["settings"]["trajectory_file"].get<std::string>(), Catch::Contains("imupos19.json"));
  for (const std::size_t minute : {std::size_t{60}, std::size_t{48 * 60}}) {
    for (const char* key : {"position_sigma_m", "velocity_sigma_mps", "heading_sigma_rad"}) {
      const double propagated = a["budget"][key][minute].get<double>();
      const double drawn = a["monte_carlo"]["budget"][key][minute].get<double>();
      INFO(key << " along imupos19 at " << minute / 60 << " h: propagated " << propagated << ", Monte Carlo " << drawn
                << " (at rest " << b[key][minute].get<double>() << ")");
      CHECK(propagated > 0.0);
      CHECK(relative(propagated, drawn) < kMonteCarloTolerance);
    }
  }
  // A sequence without steps: the error names the file and what was expected.
  write_text_file(dir.file("bad.json"), "{\"site\": {\"latitude_deg\": 45}, \"rate_hz\": 100}");
  const auto bad = run_command({kExe, "navigate", dir.file("result.json"), "--budget", "--trajectory", dir.file("bad.json")});
  CHECK(bad.exit_status == 1);
  CHECK_THAT(bad.err, Catch::Contains("bad.json"));
}

TEST_CASE("navigate --trajectory: only with --budget, and not with --latitude", "[cli][navigate][budget]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("result.json"), "{}");
  const auto latitude = run_command({kExe, "navigate", dir.file("result.json"), "--budget", "--trajectory", "short",
                                     "--latitude", "10"});
  CHECK(latitude.exit_status == 2);
  const auto alone = run_command({kExe, "navigate", kSource + "/data/params/navigation_grade_example.json",
                                  "--trajectory", "short"});
  CHECK(alone.exit_status == 2);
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

TEST_CASE("read_budget_inputs: misalignment-model states map onto both installation entries of their angle",
          "[report][budget]") {
  // gyro.misalignment[0] = eta_x moves dC(2,1) by +1 and dC(1,2) by -1 (docs/formats.md section 3);
  // accelerometer.bias[2] maps onto itself; time_offset is outside the sensor model.
  const double s2 = 4e-10;  // variance of eta_x [rad^2]
  const double b2 = 1e-8;   // variance of the accelerometer bias [(m/s^2)^2]
  const nlohmann::json zero_triad = {{"bias", {0, 0, 0}}, {"scale_factor_error", {0, 0, 0}},
                                     {"installation", {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}}};
  const nlohmann::json result = {
      {"gyro", zero_triad},
      {"accelerometer", zero_triad},
      {"covariance",
       {{"states", {"attitude_error[0]", "gyro.misalignment[0]", "accelerometer.bias[2]", "time_offset"}},
        {"matrix", {{1, 0, 0, 0}, {0, s2, 1e-10, 0}, {0, 1e-10, b2, 0}, {0, 0, 0, 1}}}}},
      {"settings", {{"site", {{"latitude_rad", 0.8}, {"longitude_rad", 2.2}, {"height_m", 150}}}, {"gravity_mps2", nullptr}}}};
  const sinscal::report::BudgetInputs inputs =
      sinscal::report::read_budget_inputs(sinscal::io::JsonView(result, "result.json"));
  const int g21 = sinscal::ImuParamIdx::gyro + sinscal::TriadParam::installation + 5;  // (2,1): kInstallationEntries[5]
  const int g12 = sinscal::ImuParamIdx::gyro + sinscal::TriadParam::installation + 3;  // (1,2): kInstallationEntries[3]
  const int ab2 = sinscal::ImuParamIdx::accelerometer + sinscal::TriadParam::bias + 2;
  CHECK(inputs.covariance(g21, g21) == s2);
  CHECK(inputs.covariance(g12, g12) == s2);
  CHECK(inputs.covariance(g21, g12) == -s2);
  CHECK(inputs.covariance(ab2, ab2) == b2);
  CHECK(inputs.covariance(g21, ab2) == 1e-10);
  CHECK(inputs.covariance(g12, ab2) == -1e-10);
  CHECK(inputs.covariance.trace() == 2 * s2 + b2);  // nothing else
  REQUIRE(inputs.left_out.size() == 1);
  CHECK(inputs.left_out[0] == "time_offset");
  CHECK(inputs.site.position.latitude == 0.8);
  CHECK_FALSE(inputs.site.gravity.surveyed_gravity);
}
