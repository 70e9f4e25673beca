// sinscal simulate with a "hand_session" sequence and --clock-jitter: a hand-held MEMS session with a
// host clock's stamps, the truth recording how; the jitter needs rates; the reader's own-interval
// integration of a static jittered run gives the same total increments as the exact stamps.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/run_manifest.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;
using test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSite = R"("site": {"latitude_deg": 45.4, "longitude_deg": 11.9, "height_m": 20})";

// The rows of a run as the calibrator reads them: b-axis increments over each row's own interval.
class CsvSource : public ImuSource {
 public:
  explicit CsvSource(const std::string& path) : path_(path), reader_(std::make_unique<io::ImuCsvReader>(path)) {}
  bool next(ImuSample& s) override { return reader_->next(s); }
  void rewind() override { reader_ = std::make_unique<io::ImuCsvReader>(path_); }

 private:
  std::string path_;
  std::unique_ptr<io::ImuCsvReader> reader_;
};

Vector3 total_dv(const std::string& run_json) {
  const io::RunManifest m = io::load_run_manifest(run_json);
  CsvSource raw(m.imu_path);
  io::BodyAxesImuSource body(raw, m.imu_layout, 1.0 / *m.rate_hz, m.imu_path);
  Vector3 sum = Vector3::Zero();
  ImuSample s;
  while (body.next(s)) sum += s.dv;
  return sum;
}
}  // namespace

TEST_CASE("simulate: a hand session with a host clock's jitter", "[cli][simulate][hand]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("hand.json"), "{" + kSite + R"(, "rate_hz": 100,
      "hand_session": {"first_rest_s": 10, "positions": 6, "seed": 3}})");
  const CommandResult simulated =
      run_command({kExe, "simulate", dir.file("hand.json"), "--imu", "mems_grade", "--out", dir.file("hand"), "--seed",
                   "2", "--no-reference", "--imu-units", "gyro=rad/s,accelerometer=m/s^2", "--clock-jitter", "1 ms",
                   "--quiet"});
  INFO(simulated.describe());
  REQUIRE(simulated.exit_status == 0);
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("hand/truth.json")));
  CHECK(truth["simulation"]["clock_jitter_s"] == 1e-3);
  // Stamps: k / 100 or up to 1 ms early, on about a tenth of the rows.
  io::ImuCsvReader reader(dir.file("hand/imu.csv"), io::TimeSeriesOptions{0.01});
  ImuSample s;
  std::size_t rows = 0;
  std::size_t early = 0;
  double largest = 0.0;
  while (reader.next(s)) {
    ++rows;
    const double offset = static_cast<double>(rows) / 100.0 - s.t;
    if (offset > 1e-9) ++early;
    largest = std::max(largest, std::abs(offset));
  }
  CHECK(largest <= 1e-3 + 1e-12);
  // Binomial(rows, 0.1): within 5 of its standard deviations.
  const double expected = 0.1 * static_cast<double>(rows);
  CHECK(std::abs(static_cast<double>(early) - expected) < 5.0 * std::sqrt(0.09 * static_cast<double>(rows)));

  // The jitter needs rates.
  const CommandResult increments = run_command({kExe, "simulate", dir.file("hand.json"), "--imu", "mems_grade", "--out",
                                                dir.file("bad"), "--clock-jitter", "1 ms", "--quiet"});
  CHECK(increments.exit_status == 2);  // options that do not go together: usage (docs/formats.md section 7)
  CHECK_THAT(increments.err, Catch::Contains("--clock-jitter") && Catch::Contains("rates"));
}

TEST_CASE("simulate --clock-jitter: a static run's increments over the stamped intervals sum as with exact stamps",
          "[cli][simulate][hand]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("still.json"), "{" + kSite + R"(, "rate_hz": 100, "steps": [{"dwell_s": 20}]})");
  for (const char* jitter : {"", "2 ms"}) {
    std::vector<std::string> args = {kExe, "simulate", dir.file("still.json"), "--imu", "mems_grade", "--out",
                                     dir.file(*jitter ? "jittered" : "exact"), "--no-noise", "--no-reference",
                                     "--imu-units", "gyro=rad/s,accelerometer=m/s^2", "--quiet"};
    if (*jitter) {
      args.push_back("--clock-jitter");
      args.push_back(jitter);
    }
    const CommandResult r = run_command(args);
    INFO(r.describe());
    REQUIRE(r.exit_status == 0);
  }
  // At rest the rate is constant: rate (dt + e_{k-1} - e_k) telescopes to rate * T (round-off only).
  const Vector3 exact = total_dv(dir.file("exact/run.json"));
  const Vector3 jittered = total_dv(dir.file("jittered/run.json"));
  constexpr double kRoundOff = 1e-10;  // [-] relative: 2000 products and sums of O(0.1) numbers
  CHECK((jittered - exact).norm() <= kRoundOff * exact.norm());
}
