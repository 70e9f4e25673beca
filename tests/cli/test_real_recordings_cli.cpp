// The real recordings of ../shared/data/real through the commands a user would run (skipped with a
// message when ../shared is absent): imported with `sinscal import` and a manifest, analysed with
// `sinscal noise`. The data are decompressed into the test's temporary folder, never the repository.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "real_data.hpp"
#include "run_command.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;

bool listed(const nlohmann::json& list, const std::string& name) {
  for (const auto& entry : list) {
    if (entry == name) return true;
  }
  return false;
}
}  // namespace

TEST_CASE("real recordings: PSINS's laser-gyro file on a swaying vehicle gets a noise analysis", "[cli][real][noise]") {
  const TemporaryDirectory dir;
  const auto laser = test::real_recording(dir, "psins_lasergyro", "lasergyro.imu");
  if (!laser) {
    WARN("../shared/data/real/psins_lasergyro is absent: skipped");
    return;
  }
  const CommandResult imported = run_command({kExe, "import", "psins-imu", *laser, "--out", dir.file("imu.csv"),
                                              "--manifest", dir.file("run.json"), "--quiet"});
  INFO(imported.describe());
  REQUIRE(imported.exit_status == 0);
  const CommandResult noise = run_command({kExe, "noise", dir.file("run.json"), "--json", dir.file("noise.json")});
  INFO(noise.describe());
  REQUIRE(noise.exit_status == 0);
  const nlohmann::json j = nlohmann::json::parse(read_text_file(dir.file("noise.json")));
  // No 10 s window is still (the sway): the quiet stretches of 2 s and more, pooled.
  CHECK(j["dwell_detection"]["min_dwell_s"] == 2.0);
  CHECK(j["dwells"].size() > 10);
  // Each gyro's angle random walk is either identified, with its region inside the dwells' cluster
  // times, or listed as not identified (its number then a bound from the curve).
  for (int axis = 0; axis < 3; ++axis) {
    const std::string name = "gyro.angle_random_walk[" + std::to_string(axis) + "]";
    const bool identified = !j["gyro"]["sigma"]["angle_random_walk"][axis].is_null();
    INFO(name << ": " << j["gyro"]["angle_random_walk"][axis] << (identified ? " identified" : " not identified"));
    CHECK(identified != listed(j["not_identified"], name));
    CHECK(j["gyro"]["angle_random_walk"][axis].get<double>() > 0.0);
  }
}

TEST_CASE("real recordings: imu_tk's xsens pair and imucal's session import; noise on the MEMS rests", "[cli][real][import]") {
  const TemporaryDirectory dir;
  const auto acc = test::real_recording(dir, "imutk_xsens", "xsens_acc.mat");
  const auto gyro = test::real_recording(dir, "imutk_xsens", "xsens_gyro.mat");
  const auto imucal = test::real_recording(dir, "imucal_ferraris", "example_ferraris_session.csv");
  if (!acc || !gyro || !imucal) {
    WARN("../shared/data/real (imutk_xsens, imucal_ferraris) is absent: skipped");
    return;
  }
  // imu_tk's demo start: 1/6258 rad/s per count (31 % off), the accelerometer near 9.81 / 3660 m/s^2 per count.
  const CommandResult imported =
      run_command({kExe, "import", "imu_tk", *acc, *gyro, "--out", dir.file("xsens_imu.csv"), "--rate-hz", "100",
                   "--keep-counts", "--count-weight", "gyro=1.598e-4 rad/s,accelerometer=2.68e-3 m/s^2", "--count-zero",
                   "32768", "--manifest", dir.file("xsens_run.json"), "--site", "45.4,11.9,20", "--gravity", "9.81744"});
  INFO(imported.describe());
  REQUIRE(imported.exit_status == 0);
  const nlohmann::json manifest = nlohmann::json::parse(read_text_file(dir.file("xsens_run.json")));
  CHECK(manifest["imu_units"]["gyro"]["count_zero"] == 32768.0);
  CHECK(manifest["reference_kind"] == "none");
  // sinscal noise: a MEMS gyro bias of degrees per second, still blocks found with it removed.
  const CommandResult noise = run_command({kExe, "noise", dir.file("xsens_run.json"), "--json", dir.file("xsens_noise.json")});
  INFO(noise.describe());
  REQUIRE(noise.exit_status == 0);
  const nlohmann::json j = nlohmann::json::parse(read_text_file(dir.file("xsens_noise.json")));
  CHECK(j["dwell_detection"]["bias_removed"] == true);
  CHECK(j["dwell_detection"]["rows_rescaled_to_nominal_interval"].get<int>() > 100);
  CHECK(j["dwells"].size() >= 1);

  const CommandResult ferraris = run_command({kExe, "import", "imucal", *imucal, "--rate-hz", "102.4", "--out",
                                              dir.file("imucal_imu.csv"), "--manifest", dir.file("imucal_run.json"),
                                              "--site", "49.6,11.0,280"});
  INFO(ferraris.describe());
  CHECK(ferraris.exit_status == 0);
}
