// The gravity-magnitude observation at rest (config self_alignment.gravity_magnitude_at_rest, on in
// the shipped mems_grade config; docs/reference_formats.md, MEMS hand sessions): a simulated hand
// session with the mems_grade IMU (truth known, fixed seeds) calibrated with --config mems_grade and
// with the config as it was before the observation (off, accelerometer VRW 3000 ug/sqrt(Hz), 5 passes). Scored as on the real sessions, frame-free: the RMS
// of |compensate(estimate, f_meas)| - g over gravity directions, f_meas the truth's measurement of g
// along each direction.
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "run_command.hpp"
#include "sinscal/io/params_json.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;
using test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
constexpr double kGravity = 9.80665;  // [m/s^2]
constexpr double kMilliG = 9.80665e-3;
// Measured 0.11 and 0.39 mg on seeds 1 and 2 (the config before the observation: 0.34 and 0.58 mg;
// the reference methods on the real sessions: 0.17-0.37 mg): 0.5 mg holds the new config below the
// old one's worst with room for the platform's round-off in the simulation.
constexpr double kMaxNormErrorMg = 0.5;
constexpr int kDirections = 200;

/// RMS over random gravity directions of |compensate(estimate, measure(truth, g d))| - g [m/s^2].
double rms_norm_error(const TriadErrors& estimate, const TriadErrors& truth) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  double sum = 0.0;
  for (int k = 0; k < kDirections; ++k) {
    const Vector3 d = Vector3(normal(rng), normal(rng), normal(rng)).normalized();
    const double e = compensate(estimate, measure(truth, kGravity * d)).norm() - kGravity;
    sum += e * e;
  }
  return std::sqrt(sum / kDirections);
}

struct Scored {
  bool converged = false;
  double norm_error_mg = 0.0;
};

Scored calibrate_and_score(const TemporaryDirectory& dir, const std::string& config, const std::string& out) {
  const CommandResult calibrated =
      run_command({kExe, "calibrate", dir.file("hand/run.json"), "--out", dir.file(out), "--config", config, "--quiet"});
  INFO(calibrated.describe());
  REQUIRE(calibrated.exit_status == 0);
  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file(out)));
  CHECK(r["glitches"].empty());
  const ImuParameters estimate = io::load_imu_parameters(dir.file(out));
  const ImuParameters truth = io::load_imu_parameters(dir.file("hand/truth.json"));
  return {r["converged"].get<bool>(), rms_norm_error(estimate.accelerometer, truth.accelerometer) / kMilliG};
}
}  // namespace

TEST_CASE("calibrate --config mems_grade: |f| = g at the rests of a simulated hand session", "[cli][calibrate][hand]") {
  for (const char* seed : {"1", "2"}) {
    INFO("seed " << seed);
    const TemporaryDirectory dir;
    write_text_file(dir.file("hand.json"), R"({"site": {"latitude_deg": 45.4, "longitude_deg": 11.9, "height_m": 20},
        "rate_hz": 100, "hand_session": {"first_rest_s": 20, "positions": 12, "seed": )" +
                                               std::string(seed) + "}}");
    const CommandResult simulated =
        run_command({kExe, "simulate", dir.file("hand.json"), "--imu", "mems_grade", "--out", dir.file("hand"), "--seed",
                     seed, "--no-reference", "--quiet"});
    INFO(simulated.describe());
    REQUIRE(simulated.exit_status == 0);
    nlohmann::json off = nlohmann::json::parse(read_text_file(kSource + "/data/configs/mems_grade.json"));
    off["self_alignment"]["gravity_magnitude_at_rest"] = false;  // mems_grade before the observation
    off["noise"]["accel_vrw"] = "3000 ug/sqrt(Hz)";
    off["passes"]["max"] = 5;
    write_text_file(dir.file("off.json"), off.dump());

    const Scored with = calibrate_and_score(dir, "mems_grade", "on.json");
    const Scored without = calibrate_and_score(dir, dir.file("off.json"), "off_result.json");
    INFO("|f| - g RMS: with the observation " << with.norm_error_mg << " mg, the config before it " << without.norm_error_mg
                                              << " mg");
    CHECK(with.converged);
    CHECK(with.norm_error_mg < kMaxNormErrorMg);
    CHECK(with.norm_error_mg < without.norm_error_mg);
  }
}
