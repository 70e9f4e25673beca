// sinscal calibrate end to end on the shipped short sequence: outputs, determinism, bad input.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "run_command.hpp"
#include "sinscal/io/format.hpp"

using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;

// Simulates the short sequence (264 s) into dir/run once per test case.
void simulate_short(const TemporaryDirectory& dir) {
  const auto sim = run_command({kExe, "simulate", kSource + "/data/sequences/short.json", "--imu",
                                kSource + "/data/imus/navigation_grade.json", "--out", dir.file("run"), "--seed",
                                "3", "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
}

std::vector<std::string> split_line(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  for (const char c : line) {
    if (c == ',') {
      fields.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(field);
  return fields;
}
}  // namespace

TEST_CASE("calibrate writes the SPEC result, a history at 1 Hz, and is byte-for-byte deterministic", "[cli][calibrate]") {
  const TemporaryDirectory dir;
  simulate_short(dir);
  const auto run1 = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r1.json"),
                                 "--history", dir.file("h1.csv"), "--truth", dir.file("run/truth.json")});
  INFO(run1.describe());
  REQUIRE(run1.exit_status == 0);
  // Every estimated parameter (full model: per triad 3 biases, 3 scale factors, 6 installation
  // angles) within 3 sigma of the simulator's truth: the printed count must be "24 of 24".
  constexpr int kFullModelParameters = 24;
  const std::size_t summary = run1.out.find(" parameters within 3 sigma of the truth");
  REQUIRE(summary != std::string::npos);
  const std::size_t line_start = run1.out.rfind('\n', summary) + 1;  // npos + 1 = 0: the first line
  int within = -1;
  int total = -1;
  REQUIRE(std::sscanf(run1.out.c_str() + line_start, "%d of %d parameters", &within, &total) == 2);
  CHECK(total == kFullModelParameters);
  CHECK(within == total);
  CHECK_THAT(run1.out, Catch::Contains("gyro bias x"));
  CHECK_THAT(run1.out, Catch::Contains("deg/h"));

  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("r1.json")));
  for (const char* sensor : {"gyro", "accelerometer"}) {
    CHECK(r[sensor]["bias"].size() == 3);
    CHECK(r[sensor]["installation"].size() == 3);
    CHECK(r["sigma"][sensor]["scale_factor_error"].size() == 3);
    CHECK(r["decomposition"][sensor]["exact"]["mu"].size() == 3);
    CHECK(r["decomposition"][sensor]["first_order"].contains("eta_l2"));
  }
  const auto& states = r["covariance"]["states"];
  REQUIRE(states.size() == 30);
  CHECK(states[0] == "attitude_error[0]");
  CHECK(states[6] == "gyro.bias[0]");
  CHECK(states[12] == "gyro.installation[0][1]");
  CHECK(states[29] == "accelerometer.installation[2][1]");
  CHECK(r["covariance"]["matrix"].size() == 30);
  CHECK(r["settings"]["observe"] == "velocity+attitude");
  CHECK(r["settings"]["model"] == "full");
  CHECK(r["format_version"] == 1);
  CHECK(r["pass_count"].get<int>() >= 1);
  CHECK(r.contains("rejected_innovations"));

  const std::string history = read_text_file(dir.file("h1.csv"));
  const std::string header = history.substr(0, history.find('\n'));
  const std::vector<std::string> columns = split_line(header);
  CHECK(columns.size() == 2 + 2 * 30);
  CHECK(columns[0] == "t");
  CHECK(columns[2] == "attitude_error[0]");
  CHECK(columns[2 + 30] == "attitude_error[0].sigma");
  // At least one row a second over the 264 s run (per pass).
  const auto rows = static_cast<std::size_t>(std::count(history.begin(), history.end(), '\n')) - 1;
  CHECK(rows >= 264);

  const auto run2 = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r2.json"),
                                 "--history", dir.file("h2.csv"), "--quiet"});
  REQUIRE(run2.exit_status == 0);
  CHECK(run2.out.empty());
  CHECK(read_text_file(dir.file("r1.json")) == read_text_file(dir.file("r2.json")));
  CHECK(read_text_file(dir.file("h1.csv")) == read_text_file(dir.file("h2.csv")));
}

TEST_CASE("calibrate models and observations change the state set", "[cli][calibrate]") {
  const TemporaryDirectory dir;
  simulate_short(dir);
  const auto lt = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("lt.json"), "--model",
                               "lower-triangular", "--observe", "velocity", "--quiet"});
  INFO(lt.describe());
  REQUIRE(lt.exit_status == 0);
  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("lt.json")));
  CHECK(r["covariance"]["states"].size() == 24);
  CHECK(r["settings"]["model"] == "lower-triangular");
  CHECK(r["settings"]["observe"] == "velocity");
  // Upper entries are not estimated: zero estimate and zero sigma.
  CHECK(r["gyro"]["installation"][0][1] == 0.0);
  CHECK(r["sigma"]["gyro"]["installation"][0][1] == 0.0);
  const auto mis = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("m.json"), "--model",
                                "misalignment", "--quiet"});
  REQUIRE(mis.exit_status == 0);
  const nlohmann::json m = nlohmann::json::parse(read_text_file(dir.file("m.json")));
  CHECK(m["covariance"]["states"][12] == "gyro.misalignment[0]");
  // dC = [eta x] is antisymmetric.
  CHECK(m["gyro"]["installation"][0][1].get<double>() == -m["gyro"]["installation"][1][0].get<double>());
}

TEST_CASE("calibrate rejects bad input with a located message and leaves no output", "[cli][calibrate][badinput]") {
  const TemporaryDirectory dir;
  simulate_short(dir);
  const std::string imu = read_text_file(dir.file("run/imu.csv"));
  const auto run_on = [&](const std::string& imu_text) {
    write_text_file(dir.file("run/imu.csv"), imu_text);
    return run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("bad.json"), "--history",
                        dir.file("bad.csv"), "--quiet"});
  };
  SECTION("a row with a missing column") {
    std::string text = imu;
    const std::size_t line3 = text.find('\n', text.find('\n', text.find('\n') + 1) + 1);
    const std::size_t last_comma = text.rfind(',', line3);
    text.erase(last_comma, line3 - last_comma);
    const auto r = run_on(text);
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("imu.csv: line 3"));
  }
  SECTION("non-increasing time") {
    std::string text = imu;
    // Duplicate the 10th data row.
    std::size_t begin = 0;
    for (int i = 0; i < 10; ++i) begin = text.find('\n', begin) + 1;
    const std::size_t end = text.find('\n', begin) + 1;
    text.insert(end, text.substr(begin, end - begin));
    const auto r = run_on(text);
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("imu.csv: line 12"));
  }
  SECTION("a gap, and the option that bridges it") {
    std::string text = imu;
    std::size_t begin = 0;
    for (int i = 0; i < 500; ++i) begin = text.find('\n', begin) + 1;
    const std::size_t end = text.find('\n', begin) + 1;
    const std::string removed = text.substr(begin, end - begin - 1);
    text.erase(begin, end - begin);
    const auto r = run_on(text);
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("imu.csv: line 501"));  // the row after the removed one
    // Bridged, a missing sample loses its increments (a velocity jump of g * 0.01 s, 1000 sigma of
    // the zero-velocity observation): the velocity observations are gated until the lock-out, then
    // the navigation states are reinitialised from the reference (docs/formats.md section 12),
    // reported with the gap's warning.
    const auto lost = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("bridged.json"),
                                   "--allow-gaps", "--quiet"});
    INFO(lost.describe());
    CHECK(lost.exit_status == 0);
    CHECK_THAT(lost.err, Catch::Contains("1 gap(s)") && Catch::Contains("velocity observations rejected in a streak") &&
                             Catch::Contains("navigation states reinitialised"));
    // An irregular step whose row holds the increments of the whole interval (a logger that merged
    // two samples) is what --allow-gaps is for: calibrated, with a warning.
    std::vector<std::string> merged = split_line(text.substr(begin, text.find('\n', begin) - begin));
    const std::vector<std::string> missing = split_line(removed);
    for (std::size_t c = 1; c < merged.size(); ++c) {
      merged[c] = sinscal::io::format_double(std::stod(merged[c]) + std::stod(missing[c]));
    }
    std::string row = merged[0];
    for (std::size_t c = 1; c < merged.size(); ++c) row += "," + merged[c];
    text.replace(begin, text.find('\n', begin) - begin, row);
    write_text_file(dir.file("run/imu.csv"), text);
    const auto bridged = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("ok.json"),
                                      "--allow-gaps", "--quiet"});
    INFO(bridged.describe());
    CHECK(bridged.exit_status == 0);
    CHECK_THAT(bridged.err, Catch::Contains("bridged 1 gap"));
  }
  SECTION("a NaN sample") {
    std::string text = imu;
    const std::size_t pos = text.find('\n', text.find('\n') + 1) + 1;  // start of the 2nd data row
    text.replace(text.find(',', pos) + 1, 1, "nan,");
    const auto r = run_on(text);
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("imu.csv: line 3"));
  }
  SECTION("a malformed config") {
    write_text_file(dir.file("cal.json"), "{\"noise\": {\"gyro_arw\": \"0.001 deg/hr\"}}");
    const auto r = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("bad.json"),
                                "--config", dir.file("cal.json")});
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("cal.json: noise.gyro_arw"));
    write_text_file(dir.file("cal.json"), "{\"filter_rate\": 10}");
    const auto typo = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("bad.json"),
                                   "--config", dir.file("cal.json")});
    CHECK(typo.exit_status == 1);
    CHECK_THAT(typo.err, Catch::Contains("cal.json: filter_rate: unknown member"));
  }
  SECTION("an unknown option or model is a usage error") {
    const auto r = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("bad.json"),
                                "--model", "upper-triangular"});
    CHECK(r.exit_status == 2);
    const auto u = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("bad.json"), "--fast"});
    CHECK(u.exit_status == 2);
  }
  // Nothing half-written is left behind.
  for (const std::string& name : dir.entries()) {
    CHECK(name.rfind("bad", 0) != 0);
    CHECK(name.find(".tmp.") == std::string::npos);
  }
}

TEST_CASE("calibrate reports the mean, min and max of an IMU temp_c column, the estimates are unchanged",
          "[cli][calibrate][temperature]") {
  const TemporaryDirectory dir;
  simulate_short(dir);
  // The same run with a temperature ramp T_k = 30 + 1e-4 k degC on row k = 1..N.
  const std::string imu = read_text_file(dir.file("run/imu.csv"));
  std::string with_temperature;
  std::size_t begin = 0;
  std::size_t row = 0;
  while (begin < imu.size()) {
    const std::size_t end = imu.find('\n', begin);
    const std::string line = imu.substr(begin, end - begin);
    if (row == 0) {
      with_temperature += line + ",temp_c\n";
    } else {
      with_temperature += line + "," + sinscal::io::format_double(30.0 + 1e-4 * static_cast<double>(row)) + "\n";
    }
    ++row;
    begin = end + 1;
  }
  const std::size_t rows = row - 1;
  std::filesystem::create_directories(dir.file("hot"));
  write_text_file(dir.file("hot/imu.csv"), with_temperature);
  write_text_file(dir.file("hot/reference.csv"), read_text_file(dir.file("run/reference.csv")));
  write_text_file(dir.file("hot/run.json"), read_text_file(dir.file("run/run.json")));
  const auto plain = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("plain.json"), "--quiet"});
  const auto hot = run_command({kExe, "calibrate", dir.file("hot/run.json"), "--out", dir.file("hot.json")});
  INFO(plain.describe() << hot.describe());
  REQUIRE(plain.exit_status == 0);
  REQUIRE(hot.exit_status == 0);
  const nlohmann::json a = nlohmann::json::parse(read_text_file(dir.file("plain.json")));
  const nlohmann::json b = nlohmann::json::parse(read_text_file(dir.file("hot.json")));
  CHECK_FALSE(a["run"].contains("temperature_c"));
  REQUIRE(b["run"].contains("temperature_c"));
  // Decimal temperatures written with the shortest round trip: the mean is exact to round-off.
  constexpr double kTemperatureRoundOff = 1e-9;  // [degC]
  const double n = static_cast<double>(rows);
  CHECK(b["run"]["temperature_c"]["samples"].get<std::size_t>() == rows);
  CHECK(std::abs(b["run"]["temperature_c"]["mean"].get<double>() - (30.0 + 1e-4 * (n + 1.0) / 2.0)) < kTemperatureRoundOff);
  CHECK(std::abs(b["run"]["temperature_c"]["min"].get<double>() - 30.0001) < kTemperatureRoundOff);
  CHECK(std::abs(b["run"]["temperature_c"]["max"].get<double>() - (30.0 + 1e-4 * n)) < kTemperatureRoundOff);
  CHECK_THAT(hot.out, Catch::Contains("IMU temperature "));
  // The temperature column does not touch the estimates.
  CHECK(a["gyro"] == b["gyro"]);
  CHECK(a["accelerometer"] == b["accelerometer"]);
  CHECK(a["sigma"] == b["sigma"]);
}
