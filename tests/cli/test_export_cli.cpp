// sinscal export, run as a process: every format to stdout and to a file (the same bytes), kalibr and
// imu_tk into a folder, the noise values from sinscal noise on a simulated run, warnings for the
// terms a format cannot hold, usage and input errors.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/interop/export_formats.hpp"
#include "sinscal/io/params_json.hpp"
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
const std::string kExample = kRoot + "/data/params/navigation_grade_example.json";
const std::vector<std::string> kSingleFileFormats = {"openvins-kalibr", "openvins-rpng", "openvins", "psins", "json",
                                                     "text"};

/// "key: value" of a flat YAML file (top-level keys only, comments skipped).
std::map<std::string, std::string> flat_yaml(const std::string& text) {
  std::map<std::string, std::string> keys;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#' || line[0] == ' ' || line[0] == '%') continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(' '));
    keys[line.substr(0, colon)] = value;
  }
  return keys;
}

/// The same for the keys directly under `parent:` (two-space indentation).
std::map<std::string, std::string> nested_yaml(const std::string& text, const std::string& parent) {
  const std::size_t start = text.find("\n" + parent + ":\n");
  REQUIRE(start != std::string::npos);
  std::map<std::string, std::string> keys;
  std::istringstream lines(text.substr(start + parent.size() + 3));
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  ", 0) != 0) break;
    if (line.rfind("   ", 0) == 0 || line.find('#') == 2) continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(' '));
    keys[line.substr(2, colon - 2)] = value;
  }
  return keys;
}
}  // namespace

TEST_CASE("export: every single-file format, stdout and --out agree", "[cli][export]") {
  const TemporaryDirectory dir;
  for (const std::string& format : kSingleFileFormats) {
    INFO(format);
    const CommandResult to_stdout = run_command({kExe, "export", kExample, "--format", format});
    INFO(to_stdout.describe());
    REQUIRE(to_stdout.exit_status == 0);
    CHECK_FALSE(to_stdout.out.empty());
    const std::string file = dir.file("out_" + format);
    const CommandResult to_file = run_command({kExe, "export", kExample, "--format", format, "--out", file});
    REQUIRE(to_file.exit_status == 0);
    CHECK(to_file.out.empty());
    CHECK(read_text_file(file) == to_stdout.out);
    // The library writes the same thing (the CLI adds nothing of its own).
    const nlohmann::json document = io::load_json_file(kExample);
    const io::JsonView root(document, kExample);
    const auto files = interop::export_calibration(io::read_imu_parameters(root), interop::read_export_metadata(root),
                                              *interop::export_format_from_name(format));
    CHECK(files.front().content == to_stdout.out);
  }
}

TEST_CASE("export --format kalibr writes Kalibr's input imu.yaml and the result layout into a folder",
          "[cli][export]") {
  const TemporaryDirectory dir;
  const std::string out = dir.file("kalibr");
  const CommandResult r = run_command({kExe, "export", kExample, "--format", "kalibr", "--out", out});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(out)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"imu.yaml", "results-imu.yaml"});
  // The example has no noise values: each missing key is a warning on stderr.
  CHECK_THAT(r.err, Catch::Contains("sinscal export: warning: kalibr: accelerometer_random_walk has no value"));
  const CommandResult shown = run_command({kExe, "export", kExample, "--format", "kalibr"});
  CHECK(shown.exit_status == 0);
  CHECK_THAT(shown.out, Catch::Contains("# ==> imu.yaml <==\n" + read_text_file(out + "/imu.yaml")));
}

TEST_CASE("export: Kalibr and OpenVINS files of a simulated run hold every key their parsers require, "
          "with the noise measured by sinscal noise",
          "[cli][export][noise]") {
  // A run simulated with ARW 0.003 deg/sqrt(h) and VRW 15 ug/sqrt(Hz) (not the filter's defaults).
  const TemporaryDirectory dir;
  write_text_file(dir.path() / "imu_spec.json",
                  R"json({"gyro": {"bias": ["0.01 deg/h", "-0.02 deg/h", "0.01 deg/h"], "scale_factor_error": ["20 ppm", "-10 ppm", "5 ppm"],
                               "angle_random_walk": "0.003 deg/sqrt(h)"},
                      "accelerometer": {"bias": ["50 ug", "-40 ug", "30 ug"], "velocity_random_walk": "15 ug/sqrt(Hz)"}})json");
  write_text_file(dir.path() / "sequence.json", R"json({"site": {"latitude_deg": 45.75, "longitude_deg": 126.63, "height_m": 150},
      "rate_hz": 50, "initial_attitude": {"q_n_b": [1, 0, 0, 0]},
      "steps": [{"dwell_s": 300}, {"rotate": {"axis": "x", "frame": "body", "angle_deg": 90, "rate_dps": 10}},
                {"dwell_s": 300}, {"rotate": {"axis": "y", "frame": "body", "angle_deg": 180, "rate_dps": 10}},
                {"dwell_s": 300}, {"rotate": {"axis": "z", "frame": "navigation", "angle_deg": 90, "rate_dps": 10}},
                {"dwell_s": 300}]})json");
  const CommandResult sim = run_command({kExe, "simulate", dir.file("sequence.json"), "--imu", dir.file("imu_spec.json"),
                                         "--out", dir.file("run"), "--seed", "9", "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  const CommandResult noise = run_command({kExe, "noise", dir.file("run/run.json"), "--json", dir.file("noise.json")});
  INFO(noise.describe());
  REQUIRE(noise.exit_status == 0);

  using sinscal::units::kPi;
  const double arw = 0.003 * kPi / 180.0 / 60.0;  // [rad/s/sqrt(Hz)]
  const double vrw = 15.0 * 9.80665e-6;           // [m/s^2/sqrt(Hz)]
  constexpr double kNoiseTolerance = 0.10;        // required: within 10 % of the simulated densities

  const CommandResult kalibr = run_command({kExe, "export", dir.file("run/truth.json"), "--format", "kalibr", "--noise",
                                            dir.file("noise.json"), "--out", dir.file("kalibr")});
  INFO(kalibr.describe());
  REQUIRE(kalibr.exit_status == 0);
  CHECK(kalibr.err.empty());  // every required value is there
  // Kalibr, kalibr_common/ConfigReader.py, class ImuParameters: getRosTopic() reads "rostopic",
  // getUpdateRate() "update_rate" (checkUpdateRate: > 0), getAccelerometerStatistics() and
  // getGyroStatistics() the noise densities and random walks (check*Statistics: each > 0); the file
  // is flat (yaml.safe_load of the --imu file, keys at the top level).
  const std::map<std::string, std::string> imu = flat_yaml(read_text_file(dir.file("kalibr/imu.yaml")));
  CHECK(imu.at("rostopic") == "/imu0");
  for (const char* key : {"update_rate", "accelerometer_noise_density", "accelerometer_random_walk",
                          "gyroscope_noise_density", "gyroscope_random_walk"}) {
    INFO(key);
    REQUIRE(imu.count(key) == 1);
    CHECK(std::stod(imu.at(key)) > 0.0);
  }
  CHECK(std::stod(imu.at("update_rate")) == 50.0);
  CHECK(std::abs(std::stod(imu.at("gyroscope_noise_density")) / arw - 1.0) < kNoiseTolerance);
  CHECK(std::abs(std::stod(imu.at("accelerometer_noise_density")) / vrw - 1.0) < kNoiseTolerance);
  // The random walks are not in the data: upper bounds, and the file says so.
  CHECK_THAT(read_text_file(dir.file("kalibr/imu.yaml")),
             Catch::Contains("# gyroscope_random_walk [rad/s^2/sqrt(Hz)]: upper bound from the Allan curve"));

  for (const char* format : {"openvins-kalibr", "openvins-rpng"}) {
    INFO(format);
    const CommandResult ov = run_command({kExe, "export", dir.file("run/truth.json"), "--format", format, "--noise",
                                          dir.file("noise.json"), "--out", dir.file("ov.yaml")});
    REQUIRE(ov.exit_status == 0);
    CHECK(ov.err.empty());
    const std::string text = read_text_file(dir.file("ov.yaml"));
    CHECK(text.rfind("%YAML:1.0\n", 0) == 0);  // cv::FileStorage (ov_core YamlParser) needs the directive
    // OpenVINS parse_external("relative_config_imu", "imu0", KEY), required by default:
    // ov_msckf/src/core/VioManagerOptions.h print_and_load_noise() (the four noise terms),
    // print_and_load_state() (Tw, Ta, R_IMUtoACC, R_IMUtoGYRO, Tg: 3x3 as rows), ov_msckf/src/state/
    // StateOptions.h print() ("model"), ov_msckf/src/ros/ROS1Visualizer.cpp setup_subscribers() ("rostopic").
    const std::map<std::string, std::string> imu0 = nested_yaml(text, "imu0");
    for (const char* key : {"gyroscope_noise_density", "gyroscope_random_walk", "accelerometer_noise_density",
                            "accelerometer_random_walk"}) {
      INFO(key);
      REQUIRE(imu0.count(key) == 1);
      CHECK(std::stod(imu0.at(key)) > 0.0);
    }
    for (const char* key : {"Tw", "Ta", "R_IMUtoACC", "R_IMUtoGYRO", "Tg", "model", "rostopic"}) {
      INFO(key);
      CHECK(imu0.count(key) == 1);
    }
    CHECK(std::abs(std::stod(imu0.at("gyroscope_noise_density")) / arw - 1.0) < kNoiseTolerance);
    CHECK(std::abs(std::stod(imu0.at("accelerometer_noise_density")) / vrw - 1.0) < kNoiseTolerance);
  }
}

TEST_CASE("export: real-data terms a format has no place for are named on stderr and in the file", "[cli][export]") {
  const TemporaryDirectory dir;
  nlohmann::json truth = nlohmann::json::parse(read_text_file(kExample));
  truth["real_data_terms"] = {{"accelerometer.quadratic_scale_factor", {3e-6, -2e-6, 2.5e-6}},
                              {"time_offset", 0.002}};
  write_text_file(dir.path() / "params.json", truth.dump());
  const CommandResult ov = run_command({kExe, "export", dir.file("params.json"), "--format", "openvins", "--out",
                                        dir.file("ov.yaml"), "--gyro-noise-density", "1e-6", "--accel-noise-density",
                                        "1e-4", "--gyro-random-walk", "1e-8", "--accel-random-walk", "1e-6"});
  INFO(ov.describe());
  REQUIRE(ov.exit_status == 0);
  CHECK_THAT(ov.err, Catch::Contains("warning: openvins-kalibr: accelerometer.quadratic_scale_factor") &&
                         Catch::Contains("time_offset = 0.002 s"));
  const std::string text = read_text_file(dir.file("ov.yaml"));
  CHECK_THAT(text, Catch::Contains("# Left out, no place in this format") &&
                       Catch::Contains("#   accelerometer.quadratic_scale_factor") &&
                       Catch::Contains("# gyroscope_noise_density [rad/s/sqrt(Hz)]: given by the user (--gyro-noise-density)"));
  const CommandResult psins = run_command({kExe, "export", dir.file("params.json"), "--format", "psins"});
  REQUIRE(psins.exit_status == 0);
  CHECK(psins.err.empty());  // PSINS has a place for every term
}

TEST_CASE("export --format imu_tk writes acc.calib, gyro.calib and the frame into a folder", "[cli][export]") {
  const TemporaryDirectory dir;
  const std::string out = dir.file("imu_tk");
  const CommandResult r = run_command({kExe, "export", kExample, "--format", "imu_tk", "--out", out});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(out)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"acc.calib", "body_to_imu_tk.txt", "gyro.calib"});
  const CommandResult shown = run_command({kExe, "export", kExample, "--format", "imu_tk"});
  CHECK(shown.exit_status == 0);
  CHECK_THAT(shown.out, Catch::Contains("# ==> acc.calib <==\n" + read_text_file(out + "/acc.calib")));
  CHECK_THAT(shown.out, Catch::Contains("# ==> gyro.calib <==\n" + read_text_file(out + "/gyro.calib")));
}

TEST_CASE("export: usage and input errors", "[cli][export]") {
  const TemporaryDirectory dir;
  const CommandResult unknown = run_command({kExe, "export", kExample, "--format", "matlab"});
  CHECK(unknown.exit_status == 2);
  CHECK_THAT(unknown.err, Catch::Contains("matlab") && Catch::Contains("kalibr"));
  CHECK(run_command({kExe, "export", kExample}).exit_status == 2);
  CHECK(run_command({kExe, "export", "--format", "json"}).exit_status == 2);

  const CommandResult missing = run_command({kExe, "export", dir.file("nope.json"), "--format", "json"});
  CHECK(missing.exit_status == 1);
  CHECK_THAT(missing.err, Catch::Contains("nope.json"));

  write_text_file(dir.path() / "bad.json",
                  R"json({"gyro": {"bias": [0, 0, 0], "scale_factor_error": [0, 0, -1], "installation": [[0,0,0],[0,0,0],[0,0,0]]},
                      "accelerometer": {"bias": [0, 0, 0], "scale_factor_error": [0, 0, 0], "installation": [[0,0,0],[0,0,0],[0,0,0]]}})json");
  const CommandResult bad = run_command({kExe, "export", dir.file("bad.json"), "--format", "psins", "--out",
                                         dir.file("out.yaml")});
  CHECK(bad.exit_status == 1);
  CHECK_THAT(bad.err, Catch::Contains("bad.json: gyro.scale_factor_error"));
  CHECK_FALSE(std::filesystem::exists(dir.file("out.yaml")));

  CHECK(run_command({kExe, "export", kExample, "--format", "kalibr", "--gyro-noise-density", "-1"}).exit_status == 2);
  const CommandResult no_noise = run_command({kExe, "export", kExample, "--format", "kalibr", "--noise", dir.file("none.json")});
  CHECK(no_noise.exit_status == 1);
  CHECK_THAT(no_noise.err, Catch::Contains("none.json"));
  write_text_file(dir.path() / "noise.json", R"json({"gyro": {"angle_random_walk": [1, 2]}})json");
  const CommandResult bad_noise = run_command({kExe, "export", kExample, "--format", "kalibr", "--noise", dir.file("noise.json")});
  CHECK(bad_noise.exit_status == 1);
  CHECK_THAT(bad_noise.err, Catch::Contains("noise.json") && Catch::Contains("gyro.angle_random_walk"));
}
