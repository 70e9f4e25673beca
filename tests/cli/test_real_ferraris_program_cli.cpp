// imucal's Ferraris session with the program reference (issue 30), skipped with a message when
// ../shared is absent: its six faces as repositions (hand moves that observe nothing) and its three
// full hand turns about the vertical as 360 deg navigation-axis turns, with mems_grade and the rest
// thresholds that find the short rests around the turns. Shown: exit 0, converged, every gyro scale
// factor with a sigma below its prior, and each full turn, integrated with the estimated gyro
// errors, closing: its tilt (horizontal) part within 3 sigma of its spread from the gyro
// parameters' covariance, its part about the vertical within 3 sigma of that spread, the gyro's
// white noise over the turn (ARW^2 T, which the parameters' covariance does not hold) and the
// program's sigma together (a hand returns the heading to about the program_sigma_deg given).
// Why not within the spread alone (issue 30; docs/reference_formats.md, MEMS hand sessions): at
// 2 deg the turns carry almost no information (gyro scale factor sigma 803 / 2097 / 569 ppm,
// 808 / 2182 / 571 ppm with the turns given 1000 deg); the scale factors come from the six faces'
// hand moves, and with them the turns close to -1.12 / +1.94 / -1.20 deg against a spread of
// 0.33 / 0.82 / 0.26 deg: a hand's 360 deg off by about 1-2 deg (or a scale factor at 450-900
// deg/s that differs from the moves' by 3000-5000 ppm, which one turn per axis cannot tell apart).
// Not the gyro bias over the turn (the rest before the turn's mean rate as the bias: <= 0.07 deg),
// nor the misalignment (the tilt closes to 0.03 deg), nor the integration of the fast hand moves
// at 102.4 Hz (the rates interpolated to 409.6 Hz: the scale factors move by 0.6 sigma).
// The simulated equivalent, which always runs: tests/filter/test_commanded_program_hand.cpp.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "real_data.hpp"
#include "run_command.hpp"
#include "sinscal/mechanization/so3.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;
constexpr double kThreeSigma = 3.0;
constexpr double kProgramSigmaDeg = 2.0;  // a hand's full turn: the heading it returns to
// Central differences of the closure in a gyro parameter (smooth; truncation far below its sigma).
constexpr double kStep = 1e-7;
// The rests (0-based) after which the program turns: a first short rest, six faces, then the
// rest before each turn and after it, a reposition between the turns.
const std::vector<std::size_t> kTurnAfterRest = {7, 9, 11};

std::string ferraris_program() {
  std::string steps = R"({"dwell": {}})";
  for (int face = 0; face < 7; ++face) steps += R"(, {"reposition": {}}, {"dwell": {}})";
  const std::string turn = R"(, {"rotate": {"axis": "z", "frame": "navigation", "angle_deg": -360}}, {"dwell": {}})";
  steps += turn + R"(, {"reposition": {}}, {"dwell": {}})" + turn + R"(, {"reposition": {}}, {"dwell": {}})" + turn;
  return R"({"site": {"latitude_deg": 49.6, "longitude_deg": 11.0, "height_m": 280.0, "gravity_mps2": 9.81},
             "steps": [)" + steps + "]}";
}

struct Row {
  double t;
  Vector3 dtheta;
  Vector3 dv;
};

std::vector<Row> read_imu(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream s(line);
    Row r;
    s >> r.t >> r.dtheta.x() >> r.dtheta.y() >> r.dtheta.z() >> r.dv.x() >> r.dv.y() >> r.dv.z();
    rows.push_back(r);
  }
  return rows;
}

// The rotation the gyros, compensated with `gyro`, measure between t0 and t1; with Earth rate
// (15 deg/h over the 4 s of a turn: 0.02 deg, below the sigmas compared here).
Vector3 closure(const std::vector<Row>& imu, const TriadErrors& gyro, double t0, double t1) {
  Matrix3 C_b0_b = Matrix3::Identity();
  for (std::size_t k = 1; k < imu.size(); ++k) {
    if (imu[k].t <= t0 || imu[k].t > t1) continue;
    C_b0_b = C_b0_b * exp_so3(compensate_increment(gyro, imu[k].dtheta, imu[k].t - imu[k - 1].t));
  }
  return log_so3(C_b0_b);
}

TriadErrors triad_of(const nlohmann::json& g) {
  TriadErrors e;
  for (int i = 0; i < 3; ++i) {
    e.bias(i) = g["bias"][i].get<double>();
    e.scale_factor_error(i) = g["scale_factor_error"][i].get<double>();
    for (int j = 0; j < 3; ++j) e.installation(i, j) = g["installation"][i][j].get<double>();
  }
  return e;
}

// The config's gyro ARW per axis from the result's settings [rad/sqrt(s)].
Vector3 arw_of(const nlohmann::json& r) {
  const nlohmann::json& a = r["settings"]["noise"]["gyro_arw_rad_per_sqrt_s"];
  return Vector3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
}

// The covariance of the 12 gyro parameters in TriadParam order from the result's state covariance.
Eigen::Matrix<double, TriadParam::size, TriadParam::size> gyro_covariance(const nlohmann::json& r) {
  std::vector<std::string> names;
  for (int i = 0; i < 3; ++i) names.push_back("gyro.bias[" + std::to_string(i) + "]");
  for (int i = 0; i < 3; ++i) names.push_back("gyro.scale_factor_error[" + std::to_string(i) + "]");
  for (const auto& [i, j] : kInstallationEntries) {
    names.push_back("gyro.installation[" + std::to_string(i) + "][" + std::to_string(j) + "]");
  }
  const std::vector<std::string> states = r["covariance"]["states"].get<std::vector<std::string>>();
  std::vector<std::size_t> index;
  for (const std::string& n : names) {
    const auto it = std::find(states.begin(), states.end(), n);
    REQUIRE(it != states.end());
    index.push_back(static_cast<std::size_t>(it - states.begin()));
  }
  Eigen::Matrix<double, TriadParam::size, TriadParam::size> P;
  for (int a = 0; a < TriadParam::size; ++a) {
    for (int b = 0; b < TriadParam::size; ++b) P(a, b) = r["covariance"]["matrix"][index[a]][index[b]].get<double>();
  }
  return P;
}
}  // namespace

TEST_CASE("real sessions: imucal's Ferraris session with the program reference, its full turns closing",
          "[cli][real][calibrate][program]") {
  const TemporaryDirectory dir;
  const std::optional<CommandResult> imported = test::import_ferraris_session(dir);
  if (!imported) {
    WARN("../shared/data/real/imucal_ferraris is absent: skipped");
    return;
  }
  INFO(imported->describe());
  REQUIRE(imported->exit_status == 0);
  nlohmann::json run = nlohmann::json::parse(read_text_file(dir.file("run.json")));
  run["reference_kind"] = "program";
  run["program"] = "program.json";
  run["program_sigma_deg"] = kProgramSigmaDeg;
  std::ofstream(dir.file("run.json")) << run.dump();
  std::ofstream(dir.file("program.json")) << ferraris_program();
  // mems_grade with fixed thresholds: its data-derived still level misses the 2-3 s rests between
  // the hand turns (10 rests found, the program holds 13).
  nlohmann::json config =
      nlohmann::json::parse(read_text_file(std::string(SINSCAL_SOURCE_DIR) + "/data/configs/mems_grade.json"));
  config.erase("description");
  config["rest_detection"] = {{"gyro_threshold", "2 deg/s"}, {"accel_threshold", 0.3}};
  std::ofstream(dir.file("config.json")) << config.dump();

  const CommandResult calibrated = run_command(
      {kExe, "calibrate", dir.file("run.json"), "--config", dir.file("config.json"), "--out", dir.file("result.json")});
  INFO(calibrated.describe());
  REQUIRE(calibrated.exit_status == 0);
  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("result.json")));
  CHECK(r["converged"] == true);
  REQUIRE(r["reference"]["rest_intervals"].size() == 13);
  const double prior_scale_factor = 0.4;  // mems_grade: 40 %
  for (int i = 0; i < 3; ++i) {
    const double sigma = r["sigma"]["gyro"]["scale_factor_error"][i].get<double>();
    INFO("gyro scale factor " << i << " sigma " << sigma);
    CHECK(sigma > 0.0);
    CHECK(sigma < prior_scale_factor);
  }
  const std::vector<Row> imu = read_imu(dir.file("imu.csv"));
  const TriadErrors gyro = triad_of(r["gyro"]);
  const TriadErrors accelerometer = triad_of(r["accelerometer"]);
  const Eigen::Matrix<double, TriadParam::size, TriadParam::size> P = gyro_covariance(r);
  for (const std::size_t k : kTurnAfterRest) {
    const double t0 = r["reference"]["rest_intervals"][k][1].get<double>();
    const double t1 = r["reference"]["rest_intervals"][k + 1][0].get<double>();
    const double r0 = r["reference"]["rest_intervals"][k][0].get<double>();
    // The vertical in b: the compensated specific force over the rest before (the raw one is off
    // by the accelerometer biases, degrees on this IMU).
    Vector3 f = Vector3::Zero();
    for (std::size_t i = 1; i < imu.size(); ++i) {
      if (imu[i].t >= r0 && imu[i].t <= t0) f += compensate_increment(accelerometer, imu[i].dv, imu[i].t - imu[i - 1].t);
    }
    const Vector3 up = f.normalized();
    const Vector3 c = closure(imu, gyro, t0, t1);
    Eigen::Matrix<double, 3, TriadParam::size> J;
    for (int i = 0; i < TriadParam::size; ++i) {
      TriadParamVector plus = pack(gyro);
      TriadParamVector minus = plus;
      plus(i) += kStep;
      minus(i) -= kStep;
      J.col(i) = (closure(imu, unpack(plus), t0, t1) - closure(imu, unpack(minus), t0, t1)) / (2.0 * kStep);
    }
    const Matrix3 S = J * P * J.transpose();
    const double vertical = up.dot(c);
    const double parameter_sigma = std::sqrt(up.dot(S * up));
    // The gyro's white noise integrated over the turn (the config's ARW about the vertical).
    const Vector3 arw = arw_of(r);
    const double noise_sigma = std::sqrt(up.cwiseAbs2().dot(arw.cwiseAbs2()) * (t1 - t0));
    const double vertical_sigma = std::hypot(parameter_sigma, noise_sigma);
    const double program_sigma = kProgramSigmaDeg * units::kDeg;
    const Vector3 tilt = c - vertical * up;
    const Matrix3 horizontal = Matrix3::Identity() - up * up.transpose();
    const Matrix3 S_tilt = horizontal * S * horizontal;
    INFO("turn from t = " << t0 << " s to " << t1 << " s: closure about the vertical " << vertical / units::kDeg
                          << " deg (sigma from the gyro parameters " << parameter_sigma / units::kDeg
                          << " deg, from the gyro noise " << noise_sigma / units::kDeg << " deg, together "
                          << vertical_sigma / units::kDeg
                          << " deg), tilt " << tilt.norm() / units::kDeg << " deg (sigma "
                          << std::sqrt(S_tilt.trace()) / units::kDeg << " deg)");
    WARN("Ferraris turn at t = " << t0 << " s: closure about the vertical " << vertical / units::kDeg
                                 << " deg, the gyro parameters and noise " << vertical_sigma / units::kDeg
                                 << " deg (" << std::abs(vertical) / vertical_sigma << " sigma); the hand's "
                                 << kProgramSigmaDeg << " deg beside them: "
                                 << std::abs(vertical) / std::hypot(vertical_sigma, program_sigma) << " sigma");
    CHECK(std::abs(vertical) < kThreeSigma * std::hypot(vertical_sigma, program_sigma));
    CHECK(tilt.norm() < kThreeSigma * std::sqrt(S_tilt.trace()));
  }
}
