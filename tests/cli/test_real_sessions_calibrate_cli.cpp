// The real hand sessions of ../shared/data/real calibrated as a user would (issue 27), skipped with a
// message when ../shared is absent: imu_tk's xsens session as recorded (counts, imu_tk's 31 %-off
// nominal of 1/6258 rad/s per count, its own host-clock stamps), its first 278 s, and imucal's Ferraris
// session, each with `--config mems_grade`: exit 0, converged, no clock step or hand motion taken for a
// glitch; and scored as issue 27 asks, by scripts/hand_session_reference.py (docs/reference_formats.md,
// MEMS hand sessions): (a) RMS over the rests of |a| - g and (b) RMS over the motions of the gravity
// direction's angle from the integrated gyros' prediction, each at most the published method's fitted
// on the same data (imu_tk's, Tedaldi et al. 2014, on the first 278 s, scored on the rest; the
// Ferraris method, as imucal implements it, on the whole session). The script needs numpy and scipy
// (scripts/quickstart.sh): without them the test fails, it does not skip.
#include <catch2/catch.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "real_data.hpp"
#include "run_command.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;
// issue 27: calibrate on the first 278 s of imu_tk's session, score on the rest
constexpr double kImuTkCalibrationEnd = 278.0;  // [s]
// A hand session holds dozens of rests (imu_tk's: 38 in all, 21-23 before 278 s; imucal's: 6 faces and
// the rests about the three turns); fewer found means the detection missed them.
constexpr std::size_t kMinImuTkRests = 15;
constexpr std::size_t kMinFerrarisRests = 8;

/// The rows of an imu_tk ASCII file (t x y z) with t below t_end.
void truncate_imu_tk(const std::string& in, const std::string& out, double t_end) {
  std::ifstream source(in);
  std::ofstream target(out);
  std::string line;
  while (std::getline(source, line)) {
    if (std::stod(line) >= t_end) break;
    target << line << '\n';
  }
}

/// scripts/hand_session_reference.py with `args`, its --json numbers.
nlohmann::json reference_script(const TemporaryDirectory& dir, std::vector<std::string> args, const std::string& out) {
  args.insert(args.begin(), {SINSCAL_TEST_PYTHON, std::string(SINSCAL_SOURCE_DIR) + "/scripts/hand_session_reference.py"});
  args.insert(args.end(), {"--json", dir.file(out)});
  const CommandResult ran = run_command(args);
  INFO(ran.describe());
  REQUIRE(ran.exit_status == 0);
  return nlohmann::json::parse(read_text_file(dir.file(out)));
}

/// (a) and (b) of sinscal's calibration at most those of the reference method.
void check_scores(const nlohmann::json& sinscal, const nlohmann::json& reference) {
  INFO("sinscal " << sinscal.dump() << "\nreference method " << reference.dump());
  REQUIRE(sinscal["rests"] == reference["rests"]);  // scored on the same rests
  CHECK(sinscal["a_rms_norm_error_mg"].get<double>() <= reference["a_rms_norm_error_mg"].get<double>());
  CHECK(sinscal["b_rms_gravity_angle_deg"].get<double>() <= reference["b_rms_gravity_angle_deg"].get<double>());
}

nlohmann::json calibrate_converged(const TemporaryDirectory& dir, const std::string& run, const std::string& result) {
  const CommandResult calibrated =
      run_command({kExe, "calibrate", dir.file(run), "--out", dir.file(result), "--config", "mems_grade"});
  INFO(calibrated.describe());
  REQUIRE(calibrated.exit_status == 0);
  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file(result)));
  CHECK(r["converged"] == true);
  // no clock step, no hand motion reported as a glitch
  CHECK(r["glitches"].empty());
  return r;
}
}  // namespace

TEST_CASE("real sessions: imu_tk's xsens session, first 278 s, as recorded, with --config mems_grade",
          "[cli][real][calibrate]") {
  const TemporaryDirectory dir;
  const auto acc = test::real_recording(dir, "imutk_xsens", "xsens_acc.mat");
  const auto gyro = test::real_recording(dir, "imutk_xsens", "xsens_gyro.mat");
  if (!acc || !gyro) {
    WARN("../shared/data/real/imutk_xsens is absent: skipped");
    return;
  }
  truncate_imu_tk(*acc, dir.file("acc278.mat"), kImuTkCalibrationEnd);
  truncate_imu_tk(*gyro, dir.file("gyro278.mat"), kImuTkCalibrationEnd);
  // imu_tk's demo start for the gyro (1/6258 rad/s per count); the accelerometer 16 g over 16 bits
  const CommandResult imported = run_command(
      {kExe, "import", "imu_tk", dir.file("acc278.mat"), dir.file("gyro278.mat"), "--out", dir.file("imu.csv"),
       "--rate-hz", "100", "--keep-counts", "--count-weight", "gyro=1.598e-4 rad/s,accelerometer=2.394e-3 m/s^2",
       "--count-zero", "32768", "--manifest", dir.file("run.json"), "--site", "45.41,11.88,12", "--gravity",
       "9.81744", "--quiet"});
  INFO(imported.describe());
  REQUIRE(imported.exit_status == 0);
  const nlohmann::json r = calibrate_converged(dir, "run.json", "result.json");
  CHECK(r["reference"]["rest_intervals"].size() >= kMinImuTkRests);
  // the gyro scale factors: imu_tk's nominal is 31 % off (its own fit: 1.31 x 1/6258 rad/s per count)
  for (int i = 0; i < 3; ++i) CHECK(r["gyro"]["scale_factor_error"][i].get<double>() < -0.2);

  // Scored on t >= 278 s: the whole session in SI at the same nominal (the script applies the result's
  // model to it), against imu_tk's method fitted on t < 278 s. Measured: 0.140 mg, 0.598 deg against
  // 0.174 mg, 0.641 deg.
  const CommandResult whole = run_command(
      {kExe, "import", "imu_tk", *acc, *gyro, "--out", dir.file("whole.csv"), "--rate-hz", "100", "--count-weight",
       "gyro=1.598e-4 rad/s,accelerometer=2.394e-3 m/s^2", "--count-zero", "32768", "--quiet"});
  INFO(whole.describe());
  REQUIRE(whole.exit_status == 0);
  const std::string split = std::to_string(kImuTkCalibrationEnd);
  const nlohmann::json method = reference_script(dir, {"imutk", "--acc", *acc, "--gyro", *gyro, "--split", split}, "imutk.json");
  const nlohmann::json scored = reference_script(
      dir, {"score-imutk", "--acc", *acc, "--gyro", *gyro, "--imu", dir.file("whole.csv"), "--result",
            dir.file("result.json"), "--split", split},
      "score.json");
  check_scores(scored["sinscal, scored t >= 278.0 s"], method["imu_tk method, scored t >= 278.0 s"]);
}

TEST_CASE("real sessions: imucal's Ferraris session with --config mems_grade", "[cli][real][calibrate]") {
  const TemporaryDirectory dir;
  const std::optional<CommandResult> imported = test::import_ferraris_session(dir);
  if (!imported) {
    WARN("../shared/data/real/imucal_ferraris is absent: skipped");
    return;
  }
  INFO(imported->describe());
  REQUIRE(imported->exit_status == 0);
  const nlohmann::json r = calibrate_converged(dir, "run.json", "result.json");
  CHECK(r["reference"]["rest_intervals"].size() >= kMinFerrarisRests);

  // Scored on the session itself against the Ferraris method. Measured: 0.293 mg, 0.336 deg against
  // 0.368 mg, 0.671 deg.
  const std::string csv = dir.file("example_ferraris_session.csv");
  const std::string sections =
      (test::real_data_folder() / "imucal_ferraris" / "example_ferraris_session_list.json").string();
  const nlohmann::json method = reference_script(dir, {"ferraris", "--csv", csv, "--sections", sections}, "ferraris.json");
  const nlohmann::json scored = reference_script(
      dir, {"score-ferraris", "--csv", csv, "--sections", sections, "--imu", dir.file("imu.csv"), "--result",
            dir.file("result.json")},
      "score.json");
  check_scores(scored["sinscal"], method["Ferraris method (imucal's)"]);
}
