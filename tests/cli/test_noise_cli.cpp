// sinscal noise, run as a process on simulated recordings: the docs/formats.md section 6 JSON (SI), the Allan
// CSV, the engineering-unit table, determinism, and bad input.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/mechanization/units.hpp"

using sinscal::test::CommandResult;
using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;
using nlohmann::json;

namespace {
const std::string kExe = SINSCAL_EXE;
using sinscal::units::kPi;
constexpr double kArw = 0.003 * kPi / 180.0 / 60.0;  // 0.003 deg/sqrt(h) [rad/sqrt(s)]
constexpr double kVrw = 15.0 * 9.80665e-6;           // 15 ug/sqrt(Hz) [m/s^1.5]
// A correct estimate lies within 3 of its stated 1-sigma with probability 99.7 % (fixed seed).
constexpr double kSigmas = 3.0;

/// A static recording of `seconds` at `rate_hz` (simulated) in `dir`; returns run.json.
std::string simulate_static(const TemporaryDirectory& dir, double seconds, double rate_hz) {
  write_text_file(dir.path() / "static.json",
                  json{{"site", {{"latitude_deg", 45.75}, {"longitude_deg", 126.63}, {"height_m", 150.0}}},
                       {"rate_hz", rate_hz},
                       {"initial_attitude", {{"q_n_b", {1, 0, 0, 0}}}},
                       {"steps", {{{"dwell_s", seconds}}}}}
                      .dump());
  write_text_file(dir.path() / "imu_spec.json",
                  R"json({"gyro": {"bias": ["0.01 deg/h", "0.02 deg/h", "-0.01 deg/h"], "angle_random_walk": "0.003 deg/sqrt(h)"},
                      "accelerometer": {"bias": ["50 ug", "-30 ug", "20 ug"], "velocity_random_walk": "15 ug/sqrt(Hz)"}})json");
  const CommandResult sim = run_command({kExe, "simulate", dir.file("static.json"), "--imu", dir.file("imu_spec.json"),
                                         "--out", dir.file("run"), "--seed", "4", "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  return dir.file("run/run.json");
}
}  // namespace

TEST_CASE("noise: a static recording gives the SPEC JSON, the Allan CSV and the table", "[cli][noise]") {
  const TemporaryDirectory dir;
  const std::string run = simulate_static(dir, 1800.0, 20.0);
  const CommandResult r = run_command({kExe, "noise", run, "--json", dir.file("noise.json"), "--csv", dir.file("allan.csv")});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  // Engineering units in the table; a bound is shown as "< x".
  CHECK_THAT(r.out, Catch::Contains("angle random walk [deg/sqrt(h)]") && Catch::Contains("ug/sqrt(Hz)") &&
                        Catch::Contains("bias instability [deg/h]") && Catch::Contains("< "));

  const json doc = json::parse(read_text_file(dir.file("noise.json")));
  for (const char* key : {"angle_random_walk", "bias_instability", "rate_random_walk"}) {
    REQUIRE(doc["gyro"][key].size() == 3);
  }
  for (const char* key : {"velocity_random_walk", "bias_instability", "acceleration_random_walk"}) {
    REQUIRE(doc["accelerometer"][key].size() == 3);
  }
  std::vector<std::string> missing = doc["not_identified"].get<std::vector<std::string>>();
  const auto listed = [&](const std::string& name) {
    return std::find(missing.begin(), missing.end(), name) != missing.end();
  };
  for (int axis = 0; axis < 3; ++axis) {
    const std::string i = "[" + std::to_string(axis) + "]";
    INFO("axis " << axis);
    // White noise only: the random walks identified, nothing else.
    CHECK_FALSE(listed("gyro.angle_random_walk" + i));
    CHECK_FALSE(listed("accelerometer.velocity_random_walk" + i));
    CHECK(listed("gyro.bias_instability" + i));
    CHECK(listed("gyro.rate_random_walk" + i));
    CHECK(listed("accelerometer.bias_instability" + i));
    CHECK(listed("accelerometer.acceleration_random_walk" + i));
    const double arw = doc["gyro"]["angle_random_walk"][axis];
    const double vrw = doc["accelerometer"]["velocity_random_walk"][axis];
    CHECK(std::abs(arw - kArw) < kSigmas * doc["gyro"]["sigma"]["angle_random_walk"][axis].get<double>());
    CHECK(std::abs(vrw - kVrw) < kSigmas * doc["accelerometer"]["sigma"]["velocity_random_walk"][axis].get<double>());
    CHECK(doc["gyro"]["sigma"]["bias_instability"][axis].is_null());  // a bound has no sigma
  }
  REQUIRE(doc["dwells"].size() == 1);
  CHECK(doc["dwells"][0]["samples"] == 36000);

  // The CSV: header, one row per cluster time, AD of white noise = N / sqrt(tau) within 4 sigma.
  std::istringstream csv(read_text_file(dir.file("allan.csv")));
  std::string line;
  std::getline(csv, line);
  CHECK(line == "tau_s,independent_clusters,relative_sigma,gyro_x,gyro_y,gyro_z,accelerometer_x,accelerometer_y,accelerometer_z");
  int rows = 0;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::stringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) v.push_back(std::stod(f));
    REQUIRE(v.size() == 9);
    CHECK(std::abs(v[3] / (kArw / std::sqrt(v[0])) - 1.0) < 4.0 * v[2]);
    CHECK(std::abs(v[6] / (kVrw / std::sqrt(v[0])) - 1.0) < 4.0 * v[2]);
    ++rows;
  }
  CHECK(rows > 20);

  // Deterministic: the same input gives the same bytes; the CSV input gives the same numbers.
  const CommandResult again = run_command({kExe, "noise", dir.file("run/imu.csv"), "--json", dir.file("noise2.json")});
  REQUIRE(again.exit_status == 0);
  json second = json::parse(read_text_file(dir.file("noise2.json")));
  json first = doc;
  first["source"].erase("imu");
  second["source"].erase("imu");
  CHECK(first == second);
}

TEST_CASE("noise: bad input and usage", "[cli][noise]") {
  const TemporaryDirectory dir;
  CHECK(run_command({kExe, "noise"}).exit_status == 2);
  CHECK(run_command({kExe, "noise", "a.csv", "--json"}).exit_status == 2);

  const CommandResult missing = run_command({kExe, "noise", dir.file("nope.csv")});
  CHECK(missing.exit_status == 1);
  CHECK_THAT(missing.err, Catch::Contains("nope.csv"));

  write_text_file(dir.path() / "header.csv", "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n0.01,0,0,0,0,0,0.098\n");
  const CommandResult one_row = run_command({kExe, "noise", dir.file("header.csv")});
  CHECK(one_row.exit_status == 1);
  CHECK_THAT(one_row.err, Catch::Contains("header.csv") && Catch::Contains("at least two samples"));

  write_text_file(dir.path() / "short.csv",
                  "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n0.01,0,0,0,0,0,0.098\n0.02,0,0,0,0,0,0.098\n0.03,0,0,0,0,0,0.098\n");
  const CommandResult too_short = run_command({kExe, "noise", dir.file("short.csv"), "--json", dir.file("out.json")});
  CHECK(too_short.exit_status == 1);
  CHECK_THAT(too_short.err, Catch::Contains("short.csv"));
  CHECK_FALSE(std::filesystem::exists(dir.file("out.json")));

  write_text_file(dir.path() / "bad.csv", "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n0.01,0,0,zero,0,0,0.098\n");
  const CommandResult bad = run_command({kExe, "noise", dir.file("bad.csv")});
  CHECK(bad.exit_status == 1);
  CHECK_THAT(bad.err, Catch::Contains("bad.csv: line 2"));
}

TEST_CASE("noise: an unwritable --csv leaves no --json behind (both outputs or neither)", "[cli][noise]") {
  const TemporaryDirectory dir;
  const std::string run = simulate_static(dir, 60.0, 100.0);
  const std::string unwritable = "/proc/sinscal_noise_test_unwritable/allan.csv";  // /proc takes no new files
  const CommandResult r = run_command({kExe, "noise", run, "--json", dir.file("noise.json"), "--csv", unwritable});
  CHECK(r.exit_status == 1);
  CHECK_THAT(r.err, Catch::Contains(unwritable + ": cannot open output for writing"));
  CHECK_FALSE(std::filesystem::exists(dir.file("noise.json")));
}

TEST_CASE("calibrate --noise: the filter's white noise from sinscal noise or from the run's dwells", "[cli][noise]") {
  const TemporaryDirectory dir;
  write_text_file(dir.path() / "imu_spec.json",
                  R"json({"gyro": {"angle_random_walk": "0.003 deg/sqrt(h)"},
                      "accelerometer": {"velocity_random_walk": "15 ug/sqrt(Hz)"}})json");
  const std::string sequence = std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/short.json";
  const CommandResult sim = run_command({kExe, "simulate", sequence, "--imu", dir.file("imu_spec.json"), "--out",
                                         dir.file("run"), "--seed", "2", "--quiet"});
  REQUIRE(sim.exit_status == 0);
  const CommandResult noise = run_command({kExe, "noise", dir.file("run/run.json"), "--json", dir.file("noise.json")});
  REQUIRE(noise.exit_status == 0);
  const json measured = json::parse(read_text_file(dir.file("noise.json")));

  for (const std::string& source : {dir.file("noise.json"), std::string("run")}) {
    INFO(source);
    const CommandResult cal = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("result.json"),
                                           "--noise", source});
    INFO(cal.describe());
    REQUIRE(cal.exit_status == 0);
    CHECK_THAT(cal.out, Catch::Contains("filter white noise") && Catch::Contains("deg/sqrt(h)"));
    const json result = json::parse(read_text_file(dir.file("result.json")));
    // The result records what the filter used: the values sinscal noise measures on the same run.
    CHECK(result["settings"]["noise"]["gyro_arw_rad_per_sqrt_s"] == measured["gyro"]["angle_random_walk"]);
    CHECK(result["settings"]["noise"]["accel_vrw_mps_per_sqrt_s"] == measured["accelerometer"]["velocity_random_walk"]);
  }
  for (int axis = 0; axis < 3; ++axis) {
    CHECK(std::abs(measured["gyro"]["angle_random_walk"][axis].get<double>() / kArw - 1.0) < 0.1);
    CHECK(std::abs(measured["accelerometer"]["velocity_random_walk"][axis].get<double>() / kVrw - 1.0) < 0.1);
  }
  const CommandResult bad = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r2.json"),
                                         "--noise", dir.file("missing.json")});
  CHECK(bad.exit_status == 1);
  CHECK_THAT(bad.err, Catch::Contains("missing.json"));
  CHECK_FALSE(std::filesystem::exists(dir.file("r2.json")));
}
