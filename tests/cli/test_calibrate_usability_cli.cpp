// sinscal calibrate as a new user meets it: a MEMS run with an Earth-rate config names the gyro
// rate that hid the rests and the config that fits; an unknown --config name lists the shipped ones.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;
using test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kRoot = SINSCAL_SOURCE_DIR;
const std::string kHandSession = R"({"site": {"latitude_deg": 45.4, "longitude_deg": 11.9, "height_m": 20},
    "rate_hz": 100, "hand_session": {"first_rest_s": 10, "positions": 6, "seed": 3}})";

// The number after `prefix` in `text` (NaN when absent).
double number_after(const std::string& text, const std::string& prefix) {
  const std::size_t at = text.find(prefix);
  if (at == std::string::npos) return std::nan("");
  return std::stod(text.substr(at + prefix.size()));
}
}  // namespace

TEST_CASE("calibrate: a MEMS gyro bias that hides Earth rate is named with the stillest rate and the fitting config",
          "[cli][calibrate][usability]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("hand.json"), kHandSession);
  const CommandResult simulated = run_command({kExe, "simulate", dir.file("hand.json"), "--imu", "mems_grade", "--out",
                                               dir.file("hand"), "--seed", "2", "--no-reference", "--quiet"});
  INFO(simulated.describe());
  REQUIRE(simulated.exit_status == 0);
  const CommandResult refused = run_command(
      {kExe, "calibrate", dir.file("hand/run.json"), "--config", "tactical_grade", "--out", dir.file("r.json")});
  INFO(refused.describe());
  CHECK(refused.exit_status == 1);
  CHECK_THAT(refused.err, Catch::Contains("no rest interval of at least 2 s found") &&
                              Catch::Contains("--config mems_grade") &&
                              Catch::Contains(R"("rest_detection": {"gyro_level": "still_data"})"));
  const double level = number_after(refused.err, "| |omega| - Omega_ie | <= ");
  const double stillest = number_after(refused.err, "the stillest gyro rate in the data, | |omega| - Omega_ie | = ");
  REQUIRE(std::isfinite(stillest));
  CHECK(stillest > level);
  // Against the truth: a still triad reads |b + omega_ie_b|, between |b| - Omega_ie and |b| + Omega_ie,
  // so the level | |omega| - Omega_ie | lies within [|b| - 2 Omega_ie, |b|], less the noise of a 0.21 s
  // window mean at the spec's ARW (the stillest of some thousand windows: within 6 sigma).
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("hand/truth.json")));
  const std::vector<double> b = truth["gyro"]["bias"].get<std::vector<double>>();
  const double bias = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  constexpr double kArw = 1.5 * units::kDegPerSqrtHour;  // data/imus/mems_grade.json [rad/sqrt(s)]
  constexpr double kWindow = 0.21;                       // 21 samples at 100 Hz [s]
  const double noise = 6.0 * std::sqrt(3.0) * kArw / std::sqrt(kWindow);
  CHECK(stillest >= bias - 2.0 * wgs84::kEarthRate - noise);
  CHECK(stillest <= bias + noise);
}

TEST_CASE("calibrate --config: an unknown name lists the shipped configs, and --help names them", "[cli][calibrate][usability]") {
  // The shipped configs, as data/configs holds them.
  std::set<std::string> shipped;
  for (const auto& entry : std::filesystem::directory_iterator(kRoot + "/data/configs")) {
    if (entry.path().extension() == ".json") shipped.insert(entry.path().stem().string());
  }
  REQUIRE(shipped.size() >= 3);
  const TemporaryDirectory dir;
  const CommandResult unknown =
      run_command({kExe, "calibrate", dir.file("run.json"), "--config", "mems", "--out", dir.file("r.json")});
  INFO(unknown.describe());
  CHECK(unknown.exit_status == 2);
  CHECK_THAT(unknown.err, Catch::Contains("--config") && Catch::Contains("no shipped config of that name"));
  const CommandResult help = run_command({kExe, "calibrate", "--help"});
  REQUIRE(help.exit_status == 0);
  for (const std::string& name : shipped) {
    CHECK_THAT(unknown.err, Catch::Contains(name));
    CHECK_THAT(help.out, Catch::Contains(name));
  }
  // A missing CAL.json stays a file error.
  const CommandResult missing =
      run_command({kExe, "calibrate", dir.file("run.json"), "--config", "missing.json", "--out", dir.file("r.json")});
  CHECK(missing.exit_status == 1);
}

namespace {
// The summary's "N IMU samples, D s after the alignment over [t0, t1] s": D, t0 and t1.
struct SummarySpan {
  double filtered_s = std::nan("");
  double t0 = std::nan("");
  double t1 = std::nan("");
};
SummarySpan summary_span(const std::string& out) {
  SummarySpan s;
  const std::size_t samples = out.find(" IMU samples, ");
  if (samples == std::string::npos) return s;
  s.filtered_s = std::stod(out.substr(samples + 14));
  s.t0 = number_after(out.substr(samples), " s after the alignment over [");
  const std::size_t comma = out.find(", ", out.find("after the alignment over [", samples));
  if (comma != std::string::npos) s.t1 = std::stod(out.substr(comma + 2));
  return s;
}

// First and last time stamps of an imu.csv.
std::pair<double, double> time_span(const std::string& imu_csv) {
  const std::string text = read_text_file(imu_csv);
  const std::size_t first = text.find('\n') + 1;
  const std::size_t last = text.rfind('\n', text.size() - 2) + 1;
  return {std::stod(text.substr(first)), std::stod(text.substr(last))};
}
}  // namespace

TEST_CASE("calibrate's summary without a reference: the alignment interval and the active rest level's formula",
          "[cli][calibrate][usability]") {
  // Each boundary (the alignment's end, the filter's start) is one sample step of 0.01 s; the summary
  // prints the durations to 0.1 s and the interval to 0.01 s.
  constexpr double kSpanTolerance = 0.1;  // [s]
  const TemporaryDirectory dir;
  // Earth-rate level: a navigation-grade run of the shipped short sequence without a reference.
  const CommandResult nav = run_command({kExe, "simulate", kRoot + "/data/sequences/short.json", "--imu",
                                         "navigation_grade", "--out", dir.file("nav"), "--seed", "1", "--no-reference",
                                         "--quiet"});
  REQUIRE(nav.exit_status == 0);
  const CommandResult nav_cal = run_command({kExe, "calibrate", dir.file("nav/run.json"), "--out", dir.file("nav.json")});
  INFO(nav_cal.describe());
  REQUIRE(nav_cal.exit_status == 0);
  CHECK_THAT(nav_cal.out, Catch::Contains("rest detection (thresholds from the data): | |omega| - Omega_ie | <= "));
  CHECK_THAT(nav_cal.out, !Catch::Contains("omega_still"));
  // Still-data level: a MEMS hand session with mems_grade.
  write_text_file(dir.file("hand.json"), R"({"site": {"latitude_deg": 45.4, "longitude_deg": 11.9, "height_m": 20},
      "rate_hz": 100, "hand_session": {"first_rest_s": 20, "positions": 12, "seed": 3}})");
  const CommandResult hand = run_command({kExe, "simulate", dir.file("hand.json"), "--imu", "mems_grade", "--out",
                                          dir.file("hand"), "--seed", "2", "--no-reference", "--quiet"});
  REQUIRE(hand.exit_status == 0);
  const CommandResult hand_cal =
      run_command({kExe, "calibrate", dir.file("hand/run.json"), "--config", "mems_grade", "--out", dir.file("hand.json")});
  INFO(hand_cal.describe());
  REQUIRE(hand_cal.exit_status == 0);
  CHECK_THAT(hand_cal.out, Catch::Contains("rest detection (thresholds from the data): |omega - omega_still| <= "));
  CHECK_THAT(hand_cal.out, !Catch::Contains("Omega_ie"));
  // omega_still is the gyro bias plus Earth rate in b (a few deg/h a position) and the bias
  // instability (30 deg/h): within 0.05 deg/s of the truth's bias.
  constexpr double kStillRateTolerance = 0.05;  // [deg/s]
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("hand/truth.json")));
  const std::size_t at = hand_cal.out.find("omega_still, the data's still rate: ");
  REQUIRE(at != std::string::npos);
  std::string rest = hand_cal.out.substr(at + 36);
  for (int axis = 0; axis < 3; ++axis) {
    const double printed = std::stod(rest);
    CHECK(std::abs(printed - truth["gyro"]["bias"][axis].get<double>() / units::kDeg) < kStillRateTolerance);
    rest = rest.substr(std::min(rest.size(), rest.find(" / ") + 3));
  }
  // The samples filtered and the alignment interval together span the file.
  for (const auto& [out, imu] : {std::pair<std::string, std::string>{nav_cal.out, dir.file("nav/imu.csv")},
                                 {hand_cal.out, dir.file("hand/imu.csv")}}) {
    const SummarySpan s = summary_span(out);
    const auto [t_first, t_last] = time_span(imu);
    REQUIRE(std::isfinite(s.t1));
    CHECK(std::abs(s.t0 - t_first) < kSpanTolerance);
    CHECK(std::abs(s.filtered_s + (s.t1 - s.t0) - (t_last - t_first)) < kSpanTolerance);
  }
}
