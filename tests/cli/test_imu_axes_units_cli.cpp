// The IMU's own axes and units end to end: sinscal simulate writes the layouts, sinscal calibrate
// reads them and reports the parameters in the IMU's own axes.
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>
#include <nlohmann/json.hpp>

#include "run_command.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/params_json.hpp"

using namespace sinscal;
using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
const std::string kShort = kSource + "/data/sequences/short.json";
const std::string kSpec = kSource + "/data/imus/navigation_grade.json";
const std::string kConfig = kSource + "/data/configs/navigation_grade.json";
// The two runs hold the same b-axis increments up to the round-off of the unit conversion
// (a few ulp a sample); the filter's estimates move by the same relative order times the
// conditioning of the fit. 1e-9 of the value (the requirement), or of the 1-sigma where a
// value is smaller than its uncertainty.
constexpr double kSameCalibration = 1e-9;
// A written row: one division by the unit and the interval of the same doubles (a few ulp).
constexpr double kRowRoundOff = 1e-15;
constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kStandardGravity = 9.80665;  // [m/s^2], the unit g of docs/formats.md section 4
// The added NIS against w^2 / 12: the residues of a slowly varying input (a static IMU's sawtooth)
// are neither exactly uniform nor independent; measured within 3 %, allowed 25 %.
constexpr double kQuantisationNisTolerance = 0.25;
// Compensated rows of the same data read from two layouts: the unit conversion's round-off (a few ulp
// of the raw value) through the exact inverse model.
constexpr double kCompensatedRoundOff = 1e-14;
// chi-square with 24 degrees of freedom, P = 0.999.
constexpr double kChiSquare24 = 51.18;

Matrix3 forward_right_down() {
  Matrix3 T;
  T << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return T;
}

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(read_text_file(path)); }

void simulate(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {kExe, "simulate", kShort, "--seed", "3", "--quiet"};
  argv.insert(argv.end(), args.begin(), args.end());
  const auto r = run_command(argv);
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
}

nlohmann::json calibrate(const std::string& run, const std::string& out, const std::string& config = kConfig) {
  const auto r = run_command({kExe, "calibrate", run, "--out", out, "--config", config, "--quiet"});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  return read_json(out);
}

// The spec of the same physical IMU in forward-right-down axes: its fixed errors mapped into them.
std::string spec_in_imu_axes(const Matrix3& C_b_imu) {
  nlohmann::json spec = read_json(kSpec);
  const ImuSpec parsed = io::load_imu_spec(kSpec);
  const ImuParameters imu = imu_parameters_in_imu_axes({parsed.gyro.fixed, parsed.accelerometer.fixed}, C_b_imu);
  const nlohmann::json values = io::imu_parameters_to_json(imu);
  for (const char* triad : {"gyro", "accelerometer"}) {
    for (const char* term : {"bias", "scale_factor_error", "installation"}) spec[triad][term] = values[triad][term];
  }
  return spec.dump(2);
}

double value_at(const nlohmann::json& triad, const std::string& term, int i, int j) {
  return term == "installation" ? triad[term][i][j].get<double>() : triad[term][i].get<double>();
}
}  // namespace

TEST_CASE("a run in forward-right-down axes, deg/s and g calibrates to the same parameters in its axes",
          "[cli][imu_axes]") {
  const TemporaryDirectory dir;
  const Matrix3 T = forward_right_down();
  write_text_file(dir.file("frd_spec.json"), spec_in_imu_axes(T));
  simulate({"--imu", kSpec, "--out", dir.file("rfu")});
  simulate({"--imu", dir.file("frd_spec.json"), "--out", dir.file("frd"), "--imu-axes", "y,x,-z", "--imu-units",
            "gyro=deg/s,accelerometer=g"});
  const nlohmann::json manifest = read_json(dir.file("frd/run.json"));
  CHECK(manifest["imu_axes"] == nlohmann::json({"y", "x", "-z"}));
  CHECK(manifest["imu_units"]["gyro"] == "deg/s");
  CHECK(manifest["imu_units"]["accelerometer"] == "g");
  // imu.csv in the IMU's axes and units: a row is T^T (the b-axis row) / (unit dt).
  const auto first_row = [](const std::string& path) {
    const std::string text = read_text_file(path);
    const std::size_t begin = text.find('\n') + 1;
    std::vector<double> fields;
    std::size_t start = begin;
    const std::size_t end = text.find('\n', begin);
    while (start < end) {
      const std::size_t comma = std::min(text.find(',', start), end);
      fields.push_back(std::stod(text.substr(start, comma - start)));
      start = comma + 1;
    }
    return fields;
  };
  const std::vector<double> b_row = first_row(dir.file("rfu/imu.csv"));
  const std::vector<double> imu_row = first_row(dir.file("frd/imu.csv"));
  REQUIRE(b_row.size() == 7);
  REQUIRE(imu_row.size() == 7);
  const double dt = b_row[0];
  const Vector3 dtheta_imu = T.transpose() * Vector3(b_row[1], b_row[2], b_row[3]) / (kDeg * dt);
  const Vector3 dv_imu = T.transpose() * Vector3(b_row[4], b_row[5], b_row[6]) / (kStandardGravity * dt);
  CHECK((Vector3(imu_row[1], imu_row[2], imu_row[3]) - dtheta_imu).norm() < kRowRoundOff * dtheta_imu.norm());
  CHECK((Vector3(imu_row[4], imu_row[5], imu_row[6]) - dv_imu).norm() < kRowRoundOff * dv_imu.norm());

  const ImuParameters truth_rfu = io::load_imu_parameters(dir.file("rfu/truth.json"));
  const ImuParameters truth_frd = io::load_imu_parameters(dir.file("frd/truth.json"));
  const ImuParameters truth_mapped = imu_parameters_in_imu_axes(truth_rfu, T);
  CHECK(truth_frd.gyro.bias == truth_mapped.gyro.bias);
  CHECK(truth_frd.accelerometer.installation == truth_mapped.accelerometer.installation);

  const nlohmann::json rfu = calibrate(dir.file("rfu/run.json"), dir.file("rfu.json"));
  const nlohmann::json frd = calibrate(dir.file("frd/run.json"), dir.file("frd.json"));
  const ImuParameters estimate_mapped = imu_parameters_in_imu_axes(io::load_imu_parameters(dir.file("rfu.json")), T);
  const nlohmann::json expected = io::imu_parameters_to_json(estimate_mapped);
  double worst = 0.0;
  for (const char* triad : {"gyro", "accelerometer"}) {
    for (const char* term : {"bias", "scale_factor_error", "installation"}) {
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < (std::string(term) == "installation" ? 3 : 1); ++j) {
          const double want = value_at(expected[triad], term, i, j);
          const double got = value_at(frd[triad], term, i, j);
          const double sigma = value_at(frd["sigma"][triad], term, i, j);
          const double scale = std::max(std::abs(want), sigma);
          if (scale == 0.0) continue;  // the diagonal of dC
          worst = std::max(worst, std::abs(got - want) / scale);
        }
      }
    }
  }
  INFO("largest relative difference " << worst);
  CHECK(worst <= kSameCalibration);
  // The same number of passes and the same innovations.
  CHECK(frd["pass_count"] == rfu["pass_count"]);
  CHECK(frd["innovation_consistency"]["velocity_nis_per_dof"].get<double>() ==
        Approx(rfu["innovation_consistency"]["velocity_nis_per_dof"].get<double>()).epsilon(kSameCalibration));
  CHECK(frd["run"]["parameter_axes"] == "imu");
  CHECK(frd["covariance"]["states"] == rfu["covariance"]["states"]);
}

TEST_CASE("a run of 1 arcsec and 1e-4 m/s pulses calibrates within 3 sigma with a consistent NEES",
          "[cli][imu_units]") {
  const TemporaryDirectory dir;
  nlohmann::json spec = read_json(kSpec);
  spec["quantisation"] = {{"gyro", "1 arcsec"}, {"accelerometer", "1e-4 m/s"}};
  write_text_file(dir.file("pulses.json"), spec.dump(2));
  simulate({"--imu", dir.file("pulses.json"), "--out", dir.file("run")});
  const nlohmann::json manifest = read_json(dir.file("run/run.json"));
  CHECK(manifest["imu_units"]["gyro"]["pulse_weight"].get<double>() == Approx(4.84813681109536e-06).epsilon(1e-15));
  CHECK(manifest["imu_units"]["accelerometer"]["pulse_weight"] == 1e-4);
  // Whole counts in imu.csv.
  const std::string imu = read_text_file(dir.file("run/imu.csv"));
  const std::size_t second = imu.find('\n') + 1;
  const std::string row = imu.substr(second, imu.find('\n', second) - second);
  std::size_t start = row.find(',') + 1;
  for (int c = 0; c < 6; ++c) {
    const std::size_t end = row.find(',', start);
    const double count = std::stod(row.substr(start, end == std::string::npos ? std::string::npos : end - start));
    CHECK(count == std::round(count));
    start = end + 1;
  }

  const nlohmann::json r = calibrate(dir.file("run/run.json"), dir.file("result.json"));
  const ImuParameters truth = io::load_imu_parameters(dir.file("run/truth.json"));
  const nlohmann::json t = io::imu_parameters_to_json(truth);
  // NEES over the 24 parameter states with the result's own covariance.
  const std::vector<std::string> states = r["covariance"]["states"];
  std::vector<int> index;
  Eigen::VectorXd error(24);
  int k = 0;
  int outside = 0;
  for (std::size_t s = 6; s < states.size(); ++s) {
    const std::string& name = states[s];
    const std::string triad = name.substr(0, name.find('.'));
    const std::string term = name.substr(name.find('.') + 1, name.find('[') - name.find('.') - 1);
    const int i = name[name.find('[') + 1] - '0';
    const int j = term == "installation" ? name[name.find('[') + 4] - '0' : 0;
    error(k) = value_at(r[triad], term, i, j) - value_at(t[triad], term, i, j);
    const double sigma = value_at(r["sigma"][triad], term, i, j);
    if (std::abs(error(k)) > 3.0 * sigma) ++outside;
    index.push_back(static_cast<int>(s));
    ++k;
  }
  REQUIRE(k == 24);
  Eigen::MatrixXd P(24, 24);
  for (int a = 0; a < 24; ++a) {
    for (int b = 0; b < 24; ++b) P(a, b) = r["covariance"]["matrix"][index[a]][index[b]].get<double>();
  }
  const double nees = error.dot(P.ldlt().solve(error));
  const double nis_v = r["innovation_consistency"]["velocity_nis_per_dof"].get<double>();
  const double nis_a = r["innovation_consistency"]["attitude_nis_per_dof"].get<double>();
  INFO("NEES " << nees << " (24 dof), NIS per dof velocity " << nis_v << ", attitude " << nis_a);
  CHECK(outside == 0);
  CHECK(nees < kChiSquare24);
  CHECK(r["converged"] == true);

  // What the quantisation adds: the residue is an error of variance w^2 / 12 on the integrated
  // angle and velocity, which the observations see on top of their own noise (2 arcsec attitude,
  // 1e-4 m/s velocity in the config): the mean NIS per dof grows by (w^2 / 12) / sigma^2 against the
  // same run without pulses.
  simulate({"--imu", kSpec, "--out", dir.file("increments")});
  const nlohmann::json plain = calibrate(dir.file("increments/run.json"), dir.file("plain.json"));
  const double added_v = nis_v - plain["innovation_consistency"]["velocity_nis_per_dof"].get<double>();
  const double added_a = nis_a - plain["innovation_consistency"]["attitude_nis_per_dof"].get<double>();
  const double predicted_v = 1e-8 / 12.0 / (1e-4 * 1e-4);
  const double predicted_a = 1.0 / 12.0 / (2.0 * 2.0);  // (1 arcsec)^2 / 12 / (2 arcsec)^2
  INFO("NIS per dof added: velocity " << added_v << " (predicted " << predicted_v << "), attitude " << added_a
                                      << " (predicted " << predicted_a << ")");
  CHECK(std::abs(added_v / predicted_v - 1.0) < kQuantisationNisTolerance);
  CHECK(std::abs(added_a / predicted_a - 1.0) < kQuantisationNisTolerance);
}

TEST_CASE("simulate and calibrate reject bad layouts with the reason", "[cli][imu_axes][badinput]") {
  const TemporaryDirectory dir;
  const auto bad_axes = run_command({kExe, "simulate", kShort, "--imu", kSpec, "--out", dir.file("a"), "--imu-axes", "y,x,z"});
  CHECK(bad_axes.exit_status == 2);
  CHECK_THAT(bad_axes.err, Catch::Contains("determinant -1"));
  const auto bad_units = run_command({kExe, "simulate", kShort, "--imu", kSpec, "--out", dir.file("b"), "--imu-units", "gyro=furlong"});
  CHECK(bad_units.exit_status == 2);
  CHECK_THAT(bad_units.err, Catch::Contains("furlong"));
  nlohmann::json spec = read_json(kSpec);
  spec["quantisation"] = {{"gyro", "1 arcsec"}};
  write_text_file(dir.file("pulses.json"), spec.dump(2));
  const auto both = run_command({kExe, "simulate", kShort, "--imu", dir.file("pulses.json"), "--out", dir.file("c"),
                                 "--imu-units", "gyro=deg/s"});
  CHECK(both.exit_status == 1);
  CHECK_THAT(both.err, Catch::Contains("quantisation.gyro"));
  spec["quantisation"] = {{"gyro", "-1 arcsec"}};
  write_text_file(dir.file("negative.json"), spec.dump(2));
  const auto negative = run_command({kExe, "simulate", kShort, "--imu", dir.file("negative.json"), "--out", dir.file("d")});
  CHECK(negative.exit_status == 1);
  CHECK_THAT(negative.err, Catch::Contains("quantisation.gyro") && Catch::Contains("positive"));
}

TEST_CASE("lower-triangular in b with forward-right-down axes: the IMU-axis entries it estimates",
          "[cli][imu_axes]") {
  const TemporaryDirectory dir;
  simulate({"--imu", kSpec, "--out", dir.file("frd"), "--imu-axes", "y,x,-z"});
  const auto r = run_command({kExe, "calibrate", dir.file("frd/run.json"), "--out", dir.file("lt.json"), "--model",
                              "lower-triangular", "--observe", "velocity", "--quiet"});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  const nlohmann::json lt = read_json(dir.file("lt.json"));
  // b's dC(1,0), dC(2,0), dC(2,1) are the IMU's dC(0,1), dC(2,1), dC(2,0) (docs/reference_formats.md).
  for (const char* triad : {"gyro", "accelerometer"}) {
    for (const auto& [i, j] : {std::pair<int, int>{0, 1}, {2, 1}, {2, 0}}) CHECK(lt["sigma"][triad]["installation"][i][j] > 0.0);
    for (const auto& [i, j] : {std::pair<int, int>{1, 0}, {1, 2}, {0, 2}}) {
      CHECK(lt["sigma"][triad]["installation"][i][j] == 0.0);
      CHECK(lt[triad]["installation"][i][j] == 0.0);
    }
  }
  const std::vector<std::string> states = lt["covariance"]["states"];
  CHECK(std::count(states.begin(), states.end(), "gyro.installation[0][1]") == 1);
  CHECK(std::count(states.begin(), states.end(), "gyro.installation[1][0]") == 0);
  CHECK(lt["state_estimate"].contains("accelerometer.installation[2][1]"));
  CHECK_FALSE(lt["state_estimate"].contains("accelerometer.installation[1][0]"));
}

TEST_CASE("compensate reads a run in the IMU's axes and units and writes b-axis increments", "[cli][imu_axes]") {
  const TemporaryDirectory dir;
  const Matrix3 T = forward_right_down();
  write_text_file(dir.file("frd_spec.json"), spec_in_imu_axes(T));
  simulate({"--imu", kSpec, "--out", dir.file("rfu")});
  simulate({"--imu", dir.file("frd_spec.json"), "--out", dir.file("frd"), "--imu-axes", "y,x,-z", "--imu-units",
            "gyro=deg/h,accelerometer=mg"});
  for (const char* run : {"rfu", "frd"}) {
    const std::string folder = dir.file(run);
    const auto r = run_command({kExe, "compensate", folder + "/run.json", "--params", folder + "/truth.json", "--out",
                                dir.file(std::string(run) + "_compensated"), "--quiet"});
    INFO(r.describe());
    REQUIRE(r.exit_status == 0);
  }
  const nlohmann::json manifest = read_json(dir.file("frd_compensated/run.json"));
  CHECK_FALSE(manifest.contains("imu_axes"));
  CHECK_FALSE(manifest.contains("imu_units"));
  // The same physical data compensated with the same (mapped) truth: the same b-axis increments.
  const std::string a = read_text_file(dir.file("rfu_compensated/imu.csv"));
  const std::string b = read_text_file(dir.file("frd_compensated/imu.csv"));
  std::size_t pa = a.find('\n') + 1;
  std::size_t pb = b.find('\n') + 1;
  double worst = 0.0;
  std::size_t rows = 0;
  while (pa < a.size() && pb < b.size()) {
    const std::size_t ea = a.find('\n', pa);
    const std::size_t eb = b.find('\n', pb);
    std::stringstream la(a.substr(pa, ea - pa));
    std::stringstream lb(b.substr(pb, eb - pb));
    std::string fa;
    std::string fb;
    for (int c = 0; std::getline(la, fa, ',') && std::getline(lb, fb, ','); ++c) {
      const double x = std::stod(fa);
      const double y = std::stod(fb);
      // Relative to the value, or to a static sample's size where it is smaller ([s], [rad], [m/s]).
      const double floor = c == 0 ? 1.0 : c <= 3 ? 1e-6 : 0.1;
      worst = std::max(worst, std::abs(x - y) / std::max(std::abs(x), floor));
    }
    ++rows;
    pa = ea + 1;
    pb = eb + 1;
  }
  INFO("largest relative difference " << worst << ", " << rows << " rows");
  CHECK(rows == 26400);
  CHECK(worst < kCompensatedRoundOff);
}

TEST_CASE("noise reads a run in its own units and reports per IMU axis", "[cli][imu_axes][noise]") {
  const TemporaryDirectory dir;
  const Matrix3 T = forward_right_down();
  write_text_file(dir.file("frd_spec.json"), spec_in_imu_axes(T));
  simulate({"--imu", kSpec, "--out", dir.file("rfu")});
  simulate({"--imu", dir.file("frd_spec.json"), "--out", dir.file("frd"), "--imu-axes", "y,x,-z", "--imu-units",
            "gyro=deg/s,accelerometer=g"});
  const auto noise = [&](const std::string& name) {
    const auto r = run_command({kExe, "noise", dir.file(name + "/run.json"), "--json", dir.file(name + ".json")});
    INFO(r.describe());
    REQUIRE(r.exit_status == 0);
    return read_json(dir.file(name + ".json"));
  };
  const nlohmann::json rfu = noise("rfu");
  const nlohmann::json frd = noise("frd");
  // The same noise samples (same seed, simulated in b) seen along permuted axes: IMU axis i of the
  // forward-right-down run is b axis perm[i] of the right-forward-up one.
  const int perm[3] = {1, 0, 2};
  for (int i = 0; i < 3; ++i) {
    const double g_frd = frd["gyro"]["angle_random_walk"][i].get<double>();
    const double g_rfu = rfu["gyro"]["angle_random_walk"][perm[i]].get<double>();
    const double a_frd = frd["accelerometer"]["velocity_random_walk"][i].get<double>();
    const double a_rfu = rfu["accelerometer"]["velocity_random_walk"][perm[i]].get<double>();
    CHECK(g_frd > 0.0);
    CHECK(std::abs(g_frd - g_rfu) <= kSameCalibration * g_rfu);
    CHECK(std::abs(a_frd - a_rfu) <= kSameCalibration * a_rfu);
  }
}
