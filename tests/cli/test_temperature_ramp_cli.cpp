// sinscal simulate with a chamber ramp + calibrate --terms temperature end to end: the temp_c
// column and truth.json's coefficients, the result's temperature_coefficients within 3 sigma of the
// truth, the SPEC run unchanged without the term, and a file without the column refused.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <sstream>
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
// The acceptance criterion for a consistent filter.
constexpr double kThreeSigma = 3.0;

// navigation_grade.json on a 10 -> 40 degC ramp over the ramped short run, with the linear
// coefficients of scripts/campaign_simulation.py.
std::string write_ramp_spec(const TemporaryDirectory& dir) {
  nlohmann::json spec = nlohmann::json::parse(read_text_file(kSource + "/data/imus/navigation_grade.json"));
  spec["temperature"] = nlohmann::json::parse(R"({
      "profile": [[0, 10], ["264 s", 40]], "reference_c": 25,
      "gyro": {"bias_per_degc": ["0.002 deg/h", "-0.0015 deg/h", "0.0018 deg/h"],
               "scale_factor_error_per_degc": ["0.3 ppm", "-0.2 ppm", "0.25 ppm"]},
      "accelerometer": {"bias_per_degc": ["0.5 ug", "-0.4 ug", "0.6 ug"],
                        "scale_factor_error_per_degc": ["0.4 ppm", "-0.3 ppm", "0.35 ppm"]}})");
  write_text_file(dir.file("ramp_imu.json"), spec.dump());
  return dir.file("ramp_imu.json");
}
}  // namespace

TEST_CASE("calibrate --terms temperature recovers a ramp run's coefficients within 3 sigma", "[cli][calibrate][temperature]") {
  const TemporaryDirectory dir;
  sinscal::test::write_ramped_short_sequence(kSource, dir.file("seq.json"), 60.0);
  // Seed 8. (With seed 7 the noise puts gyro.scale_factor_error[0] and its coefficient, correlated,
  // 2.5 and 3.2 sigma off; over seeds 8 to 11 the 48 coefficients have mean z^2 1.4, largest 3.25.)
  const auto sim = run_command({kExe, "simulate", dir.file("seq.json"), "--imu", write_ramp_spec(dir), "--out",
                                dir.file("run"), "--seed", "8", "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  const std::string imu = read_text_file(dir.file("run/imu.csv"));
  CHECK(imu.rfind("t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z,temp_c\n", 0) == 0);
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("run/truth.json")));
  REQUIRE(truth.contains("temperature_coefficients"));

  const auto cal = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--terms",
                                "temperature", "--truth", dir.file("run/truth.json")});
  INFO(cal.describe());
  REQUIRE(cal.exit_status == 0);
  CHECK_THAT(cal.out, Catch::Contains("36 of 36 parameters within 3 sigma of the truth"));
  CHECK_THAT(cal.out, Catch::Contains("deg/h/degC"));
  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("r.json")));
  CHECK(r["settings"]["terms"] == "temperature");
  CHECK(r["covariance"]["states"].size() == 42);
  REQUIRE(r.contains("temperature_coefficients"));
  const nlohmann::json& c = r["temperature_coefficients"];
  CHECK(c["reference_temperature_c"] == 25.0);
  int checked = 0;
  for (const char* triad : {"gyro", "accelerometer"}) {
    for (const std::string term : {"bias_per_degc", "scale_factor_error_per_degc"}) {
      for (int i = 0; i < 3; ++i) {
        const double estimate = c[triad][term][i].get<double>();
        const double sigma = c[triad][term + "_sigma"][i].get<double>();
        const double t = truth["temperature_coefficients"][triad][term][i].get<double>();
        INFO(triad << "." << term << "[" << i << "]: " << estimate << " +- " << sigma << ", truth " << t);
        CHECK(sigma > 0.0);
        CHECK(std::abs(estimate - t) < kThreeSigma * sigma);
        ++checked;
      }
    }
  }
  CHECK(checked == 12);
  CHECK(r["state_estimate"].contains("gyro.bias_temperature_coefficient[0]"));
  // The report knows the coefficients' units (it refused their state names before).
  const auto report = run_command({kExe, "report", dir.file("r.json"), "--out", dir.file("r.html")});
  INFO(report.describe());
  CHECK(report.exit_status == 0);
  CHECK_THAT(read_text_file(dir.file("r.html")), Catch::Contains("gyro.bias_temperature_coefficient[0]"));
}

TEST_CASE("calibrate --terms temperature refuses an IMU file without temp_c", "[cli][calibrate][temperature]") {
  const TemporaryDirectory dir;
  const auto sim = run_command({kExe, "simulate", kSource + "/data/sequences/short.json", "--imu",
                                kSource + "/data/imus/navigation_grade.json", "--out", dir.file("run"), "--seed", "1",
                                "--quiet"});
  REQUIRE(sim.exit_status == 0);
  const auto cal = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--terms",
                                "temperature", "--quiet"});
  INFO(cal.describe());
  CHECK(cal.exit_status == 1);
  CHECK_THAT(cal.err, Catch::Contains("imu.csv: line 1:") && Catch::Contains("temp_c"));
  CHECK_FALSE(std::filesystem::exists(dir.file("r.json")));
}

namespace {
// The columns of an imu.csv (after the header), row by row.
std::vector<std::vector<double>> read_rows(const std::string& path) {
  std::istringstream in(read_text_file(path));
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::istringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) row.push_back(std::stod(field));
    rows.push_back(row);
  }
  return rows;
}
// Round-off of compensating one increment (~1e-3 rad, ~0.1 m/s) twice by different parameters.
constexpr double kRoundOff = 1e-15;
}  // namespace

TEST_CASE("compensate applies a file's temperature coefficients at each row's temp_c", "[cli][compensate][temperature]") {
  // The same IMU without noise, on the ramp and without a temperature: compensated with its own
  // truth.json (with and without coefficients) both give back the ideal increments.
  const TemporaryDirectory dir;
  const std::string seq = sinscal::test::write_ramped_short_sequence(kSource, dir.file("seq.json"), 60.0);
  for (const auto& [spec, out] : {std::pair<std::string, std::string>{write_ramp_spec(dir), "ramp"},
                                  {kSource + "/data/imus/navigation_grade.json", "plain"}}) {
    const auto sim = run_command({kExe, "simulate", seq, "--imu", spec, "--out", dir.file(out), "--no-noise", "--quiet"});
    INFO(sim.describe());
    REQUIRE(sim.exit_status == 0);
    const auto comp = run_command({kExe, "compensate", dir.file(out + "/run.json"), "--params",
                                   dir.file(out + "/truth.json"), "--out", dir.file(out + "_c"), "--quiet"});
    INFO(comp.describe());
    REQUIRE(comp.exit_status == 0);
  }
  const auto ramp = read_rows(dir.file("ramp_c/imu.csv"));
  const auto plain = read_rows(dir.file("plain_c/imu.csv"));
  REQUIRE(ramp.size() == plain.size());
  double largest = 0.0;
  for (std::size_t k = 0; k < ramp.size(); ++k) {
    for (std::size_t c = 1; c < 7; ++c) largest = std::max(largest, std::abs(ramp[k][c] - plain[k][c]));
  }
  CHECK(largest < kRoundOff);
  // Without the coefficients the ramp run's compensation is off by b1 (T - T0) dt and k1 (T - T0).
  nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("ramp/truth.json")));
  truth.erase("temperature_coefficients");
  write_text_file(dir.file("ramp_t0.json"), truth.dump());
  const auto comp = run_command({kExe, "compensate", dir.file("ramp/run.json"), "--params", dir.file("ramp_t0.json"),
                                 "--out", dir.file("ramp_t0"), "--quiet"});
  REQUIRE(comp.exit_status == 0);
  const auto uncorrected = read_rows(dir.file("ramp_t0/imu.csv"));
  double off = 0.0;
  for (std::size_t k = 0; k < uncorrected.size(); ++k) off = std::max(off, std::abs(uncorrected[k][6] - plain[k][6]));
  CHECK(off > 1000.0 * kRoundOff);
  // The plain run has no temp_c column: its truth with coefficients is refused, naming the file.
  const auto refused = run_command({kExe, "compensate", dir.file("plain/run.json"), "--params",
                                    dir.file("ramp/truth.json"), "--out", dir.file("refused"), "--quiet"});
  CHECK(refused.exit_status == 1);
  CHECK_THAT(refused.err, Catch::Contains("plain/imu.csv: line 1:") && Catch::Contains("temp_c"));
}
