// Glitches in a recording, end to end (docs/formats.md "Glitches"): simulated runs corrupted at
// known rows, calibrated by sinscal calibrate, the result compared with the simulator's truth and
// the reported glitches with the corrupted lines.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <vector>

#include "run_command.hpp"

using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
constexpr double kPi = 3.14159265358979323846;
// Every parameter within this many sigma of the truth, chi2 / n at most kMaxChi2PerParameter (the
// mean of z^2 over the 24 SPEC parameters: 1 for a consistent filter, 2.5 leaves room for 24 samples).
constexpr double kMaxZ = 4.0;
constexpr double kMaxChi2PerParameter = 2.5;

void simulate(const std::string& sequence, const std::string& imu, const std::string& out, int seed) {
  const auto sim = run_command({kExe, "simulate", kSource + "/data/sequences/" + sequence, "--imu",
                                kSource + "/data/imus/" + imu, "--out", out, "--seed", std::to_string(seed), "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
}

// A CSV file as lines of numbers (line i of the list is line i + 1 of the file; the header kept).
struct CsvRows {
  std::string header;
  std::vector<std::vector<double>> rows;
};

CsvRows read_rows(const std::string& path) {
  std::istringstream in(read_text_file(path));
  CsvRows csv;
  std::getline(in, csv.header);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> values;
    std::istringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) values.push_back(std::stod(field));
    csv.rows.push_back(values);
  }
  return csv;
}

void write_rows(const std::string& path, const CsvRows& csv) {
  std::string text = csv.header + "\n";
  char buffer[32];
  for (const auto& row : csv.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) {
      std::snprintf(buffer, sizeof buffer, "%.17g", row[c]);
      text += (c ? "," : "") + std::string(buffer);
    }
    text += "\n";
  }
  write_text_file(path, text);
}

// The file line of data row r (0-based): the header is line 1.
std::size_t line_of(std::size_t row) { return row + 2; }

// Rotates reference row r (qw, qx, qy, qz in columns 1-4) by `angle` about the unit `axis` in b.
void rotate_row(std::vector<double>& row, const double axis[3], double angle) {
  const double s = std::sin(0.5 * angle);
  const double d[4] = {std::cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s};
  const double w = row[1], x = row[2], y = row[3], z = row[4];
  row[1] = w * d[0] - x * d[1] - y * d[2] - z * d[3];
  row[2] = w * d[1] + x * d[0] + y * d[3] - z * d[2];
  row[3] = w * d[2] - x * d[3] + y * d[0] + z * d[1];
  row[4] = w * d[3] + x * d[2] - y * d[1] + z * d[0];
}

std::vector<double> parameters(const nlohmann::json& p) {
  std::vector<double> v;
  for (const char* triad : {"gyro", "accelerometer"}) {
    for (int i = 0; i < 3; ++i) v.push_back(p[triad]["bias"][i]);
    for (int i = 0; i < 3; ++i) v.push_back(p[triad]["scale_factor_error"][i]);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (i != j) v.push_back(p[triad]["installation"][i][j]);
      }
    }
  }
  return v;
}

// Largest |error| / sigma and chi2 / n of a result against the truth.
std::pair<double, double> truth_errors(const nlohmann::json& result, const nlohmann::json& truth) {
  const std::vector<double> e = parameters(result);
  const std::vector<double> s = parameters(result["sigma"]);
  const std::vector<double> t = parameters(truth);
  double max_z = 0.0;
  double chi2 = 0.0;
  for (std::size_t k = 0; k < e.size(); ++k) {
    const double z = (e[k] - t[k]) / s[k];
    max_z = std::max(max_z, std::abs(z));
    chi2 += z * z;
  }
  return {max_z, chi2 / static_cast<double>(e.size())};
}

nlohmann::json calibrate_ok(const TemporaryDirectory& dir, const std::string& run, const std::string& config = "") {
  std::vector<std::string> argv = {kExe, "calibrate", dir.file(run + "/run.json"), "--out", dir.file(run + "/r.json"), "--quiet"};
  if (!config.empty()) argv.insert(argv.end(), {"--config", config});
  const auto calibrated = run_command(argv);
  INFO(calibrated.describe());
  REQUIRE(calibrated.exit_status == 0);
  return nlohmann::json::parse(read_text_file(dir.file(run + "/r.json")));
}
}  // namespace

TEST_CASE("a gyro spike, a velocity spike, a bad reference row and a gyro burst are named and survived",
          "[cli][calibrate][glitch]") {
  const TemporaryDirectory dir;
  simulate("short.json", "navigation_grade.json", dir.file("run"), 3);
  CsvRows imu = read_rows(dir.file("run/imu.csv"));
  CsvRows ref = read_rows(dir.file("run/reference.csv"));
  imu.rows[10000][2] += 0.01;  // dtheta_y: 0.01 rad in one sample
  imu.rows[15000][4] += 1.0;   // dv_x: 1 m/s in one sample
  const double axis[3] = {0.6, 0.0, 0.8};
  rotate_row(ref.rows[12000], axis, 1.0 * kPi / 180.0);
  // Five samples of 0.002 rad each: a 0.01 rad attitude jump no single-sample test sees.
  for (std::size_t r = 20000; r < 20005; ++r) imu.rows[r][1] += 0.002;
  write_rows(dir.file("run/imu.csv"), imu);
  write_rows(dir.file("run/reference.csv"), ref);

  const auto calibrated = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--quiet"});
  INFO(calibrated.describe());
  REQUIRE(calibrated.exit_status == 0);
  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("r.json")));
  const nlohmann::json& glitches = r["glitches"];
  REQUIRE(glitches.size() == 4);
  // Sizes: the corruption to the neighbours' noise (1e-6 rad, 1e-4 m/s, 1e-4 rad of the row's).
  CHECK(glitches[0] == nlohmann::json{{"file", "imu.csv"}, {"line", line_of(10000)}, {"t", imu.rows[10000][0]},
                                      {"channel", "dtheta_y"}, {"size", glitches[0]["size"]}, {"action", "replaced"}});
  CHECK(glitches[0]["size"].get<double>() == Approx(0.01).margin(1e-6));
  CHECK(glitches[1]["line"] == line_of(15000));
  CHECK(glitches[1]["channel"] == "dv_x");
  CHECK(glitches[1]["size"].get<double>() == Approx(1.0).margin(1e-4));
  CHECK(glitches[2]["file"] == "reference.csv");
  CHECK(glitches[2]["line"] == line_of(12000));
  CHECK(glitches[2]["action"] == "excluded");
  CHECK(glitches[2]["size"].get<double>() == Approx(kPi / 180.0).margin(1e-4));
  // The burst, 1 s into the turn of 199-202 s (a 30 s dwell, then 3 s turns and 10 s dwells): the
  // streak of gated observations is held while the table turns and reinitialises the navigation
  // states at the first still epoch after it, at most the lock-out (10 epochs at 10 Hz) later.
  constexpr double kTurnEnd = 202.0;  // [s]
  constexpr double kLockout = 1.1;    // [s]
  CHECK(glitches[3]["action"] == "reinitialised");
  CHECK(glitches[3]["t"].get<double>() > kTurnEnd);
  CHECK(glitches[3]["t"].get<double>() <= kTurnEnd + kLockout);
  // Each on stderr.
  std::size_t lines = 0;
  for (std::size_t p = calibrated.err.find("sinscal: glitch: "); p != std::string::npos;
       p = calibrated.err.find("sinscal: glitch: ", p + 1)) {
    ++lines;
  }
  CHECK(lines == 4);
  CHECK_THAT(calibrated.err, Catch::Contains("imu.csv line 10002 (t = 100.01 s): dtheta_y spike"));

  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("run/truth.json")));
  const auto [max_z, chi2_n] = truth_errors(r, truth);
  CHECK(max_z <= kMaxZ);
  CHECK(chi2_n <= kMaxChi2PerParameter);
}

TEST_CASE("a sample beyond the sensor's range is bad input naming file, line, column, value and range",
          "[cli][calibrate][glitch]") {
  const TemporaryDirectory dir;
  simulate("short.json", "navigation_grade.json", dir.file("run"), 3);
  CsvRows imu = read_rows(dir.file("run/imu.csv"));
  const CsvRows clean = imu;
  imu.rows[10000][1] = 1e308;
  write_rows(dir.file("run/imu.csv"), imu);
  const auto huge = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json")});
  INFO(huge.describe());
  CHECK(huge.exit_status == 1);
  CHECK_THAT(huge.err, Catch::Contains("imu.csv: line 10002: column 2 (dtheta_x): expected an angular rate within "
                                       "+-1000 deg/s"));
  CHECK_THAT(huge.err, Catch::Contains("got an increment of 1e+308 rad over 0.01 s"));
  CHECK_FALSE(std::filesystem::exists(dir.file("r.json")));

  // The range from the config: the short run turns at 10 deg/s, beyond a 5 deg/s gyro.
  write_rows(dir.file("run/imu.csv"), clean);
  write_text_file(dir.file("cal.json"), R"({"imu_range": {"gyro": "5 deg/s", "accelerometer": "2 g"}})");
  const auto narrow = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--config",
                                   dir.file("cal.json")});
  INFO(narrow.describe());
  CHECK(narrow.exit_status == 1);
  CHECK_THAT(narrow.err, Catch::Contains("expected an angular rate within +-5 deg/s"));
}

TEST_CASE("more glitches than the allowed fraction: exit 1 with a message that lists them", "[cli][calibrate][glitch]") {
  const TemporaryDirectory dir;
  simulate("short.json", "navigation_grade.json", dir.file("run"), 3);
  CsvRows imu = read_rows(dir.file("run/imu.csv"));
  // 40 spikes in 26400 samples: more than 1e-3 of them.
  for (std::size_t k = 0; k < 40; ++k) imu.rows[1000 + 500 * k][3] += 0.01;
  write_rows(dir.file("run/imu.csv"), imu);
  const auto many = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json")});
  INFO(many.describe());
  CHECK(many.exit_status == 1);
  CHECK_THAT(many.err, Catch::Contains("40 glitches in 26400 samples, more than 26"));
  CHECK_THAT(many.err, Catch::Contains("imu.csv line 1002 (t = 10.01 s): dtheta_z spike"));
  CHECK_THAT(many.err, Catch::Contains("... and 20 more"));
  // With the motion-dynamics judgement off (the default) the message names the key that turns it on
  // (hand or table motion read as spikes); with it on, isolated spikes are still too many, no such hint.
  CHECK_THAT(many.err, Catch::Contains(R"("glitch_detection": {"motion_dynamics_factor": 10})"));
  write_text_file(dir.file("cal.json"), R"({"glitch_detection": {"motion_dynamics_factor": 10}})");
  const auto judged = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--config",
                                   dir.file("cal.json")});
  INFO(judged.describe());
  CHECK(judged.exit_status == 1);
  CHECK_THAT(judged.err, Catch::Contains("40 glitches in 26400 samples"));
  CHECK_THAT(judged.err, !Catch::Contains("motion_dynamics_factor"));
}

TEST_CASE("the quick start's 40-min run with 6 IMU spikes and 6 bad reference rows at random rows",
          "[cli][calibrate][glitch]") {
  const TemporaryDirectory dir;
  simulate("imupos19.json", "navigation_grade.json", dir.file("clean"), 1);
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("clean/truth.json")));
  const nlohmann::json clean = calibrate_ok(dir, "clean");
  CHECK(clean["glitches"].empty());  // no false positive on the clean run

  simulate("imupos19.json", "navigation_grade.json", dir.file("run"), 1);
  CsvRows imu = read_rows(dir.file("run/imu.csv"));
  CsvRows ref = read_rows(dir.file("run/reference.csv"));
  std::mt19937 rng(2024);
  std::set<std::size_t> imu_rows;
  std::set<std::size_t> ref_rows;
  const auto pick = [&](std::set<std::size_t>& taken, std::size_t count) {
    std::uniform_int_distribution<std::size_t> row(2, count - 3);
    for (;;) {
      const std::size_t r = row(rng);
      if (taken.lower_bound(r > 3 ? r - 3 : 0) == taken.upper_bound(r + 3)) return *taken.insert(r).first;
    }
  };
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::set<std::pair<std::string, std::size_t>> injected;
  for (int k = 0; k < 6; ++k) {
    const std::size_t r = pick(imu_rows, imu.rows.size());
    const bool gyro = k < 3;
    const double size = gyro ? 0.003 + 0.017 * unit(rng) : 0.05 + 0.45 * unit(rng);
    imu.rows[r][1 + (gyro ? 0 : 3) + k % 3] += unit(rng) < 0.5 ? -size : size;
    injected.insert({"imu.csv", line_of(r)});
  }
  for (int k = 0; k < 6; ++k) {
    const std::size_t r = pick(ref_rows, ref.rows.size());
    double axis[3] = {unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5};
    const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    for (double& a : axis) a /= n;
    rotate_row(ref.rows[r], axis, (0.3 + 1.7 * unit(rng)) * kPi / 180.0);
    injected.insert({"reference.csv", line_of(r)});
  }
  write_rows(dir.file("run/imu.csv"), imu);
  write_rows(dir.file("run/reference.csv"), ref);
  const nlohmann::json r = calibrate_ok(dir, "run");
  std::size_t named = 0;
  for (const nlohmann::json& g : r["glitches"]) named += injected.count({g["file"], g["line"]});
  // At least 10 of the 12 named (measured: 12 of 12, none else).
  CHECK(named >= 10);
  CHECK(r["glitches"].size() <= injected.size());
  const auto [max_z, chi2_n] = truth_errors(r, truth);
  CHECK(max_z <= kMaxZ);
  CHECK(chi2_n <= kMaxChi2PerParameter);
}

TEST_CASE("no glitch on the clean shipped sequences with a tactical-grade IMU", "[cli][calibrate][glitch]") {
  const TemporaryDirectory dir;
  for (const char* sequence : {"psins19.json", "three_axis.json", "imupos19_ramped.json"}) {
    INFO(sequence);
    const std::string run = std::string(sequence).substr(0, std::string(sequence).size() - 5);
    simulate(sequence, "tactical_grade.json", dir.file(run), 7);
    const nlohmann::json r = calibrate_ok(dir, run, kSource + "/data/configs/tactical_grade.json");
    CHECK(r["glitches"].empty());
  }
}

TEST_CASE("a spike in a file in the IMU's own axes and units is named by the file's column, in its sign",
          "[cli][calibrate][glitch]") {
  const TemporaryDirectory dir;
  const auto sim = run_command({kExe, "simulate", kSource + "/data/sequences/short.json", "--imu",
                                kSource + "/data/imus/navigation_grade.json", "--out", dir.file("run"), "--seed", "3",
                                "--imu-axes", "y,x,-z", "--imu-units", "gyro=deg/s,accelerometer=g", "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  CsvRows imu = read_rows(dir.file("run/imu.csv"));
  // Column 4 is the IMU's z gyro (b's -z), in deg/s: 0.01 rad over 0.01 s is 57.3 deg/s for one sample.
  constexpr double kSpikeRad = 0.01;
  imu.rows[8000][3] += kSpikeRad / 0.01 * 180.0 / kPi;
  write_rows(dir.file("run/imu.csv"), imu);
  const nlohmann::json r = calibrate_ok(dir, "run");
  REQUIRE(r["glitches"].size() == 1);
  CHECK(r["glitches"][0]["line"] == line_of(8000));
  CHECK(r["glitches"][0]["channel"] == "dtheta_z");
  // In rad along the IMU's own z axis (the file's sign), to the neighbours' noise.
  CHECK(r["glitches"][0]["size"].get<double>() == Approx(kSpikeRad).margin(1e-6));
}
