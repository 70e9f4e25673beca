// The export files against the layouts the target tools write and read (tests/interop/golden/, sources in
// its README): the same keys with the same nesting and matrix shapes, the YAML dialect of each reader,
// the numbers-only files imu_tk reads with operator>>, PSINS's clbtfile variables. And the real-data
// terms where a format has a place for them: Kalibr's A and OpenVINS's Tg reproduce the sinscal
// g-sensitivity model exactly; Kalibr's rx_i, ry_i, rz_i the lever arms.
#include <catch2/catch.hpp>
#include <algorithm>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sinscal/interop/export_formats.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using namespace sinscal::io;
using namespace sinscal::interop;

namespace {

using sinscal::units::kPi;
using sinscal::units::kArcsec;
using sinscal::units::kDegPerHour;
using sinscal::units::kMicroG;
// Exact algebra through shortest round-trip numbers: round-off of a few products of O(1) matrices.
constexpr double kRoundOff = 1e-12;

const std::string kGolden = std::string(SINSCAL_SOURCE_DIR) + "/tests/interop/golden/";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in.good());
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

/// The structure of a block-style YAML file: path ("imu0.gyroscopes.M") -> "map", "scalar" or
/// "matrix RxC" (a block sequence of flow rows). Comments and the %YAML directive are skipped.
std::map<std::string, std::string> yaml_structure(const std::string& text) {
  std::map<std::string, std::string> kinds;
  std::vector<std::pair<std::size_t, std::string>> stack;  // (indentation, path)
  std::string last;
  int rows = 0, columns = 0;
  const auto close_matrix = [&]() {
    if (rows > 0) kinds[last] = "matrix " + std::to_string(rows) + "x" + std::to_string(columns);
    rows = 0;
  };
  for (const std::string& line : lines_of(text)) {
    const std::size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos || line[indent] == '#' || line[indent] == '%') continue;
    if (line.compare(indent, 2, "- ") == 0) {
      ++rows;
      columns = 1 + static_cast<int>(std::count(line.begin(), line.end(), ','));
      continue;
    }
    close_matrix();
    const std::size_t colon = line.find(':', indent);
    REQUIRE(colon != std::string::npos);
    while (!stack.empty() && stack.back().first >= indent) stack.pop_back();
    const std::string key = line.substr(indent, colon - indent);
    const std::string path = stack.empty() ? key : stack.back().second + "." + key;
    std::string value = line.substr(colon + 1);
    value = value.substr(0, value.find('#'));
    value.erase(0, value.find_first_not_of(' '));
    kinds[path] = value.empty() ? "map" : "scalar";
    if (!stack.empty()) kinds[stack.back().second] = "map";
    stack.emplace_back(indent, path);
    last = path;
  }
  close_matrix();
  return kinds;
}

/// Every path of the golden layout is in the export with the same kind.
void check_same_layout(const std::string& golden, const std::string& exported) {
  const auto expected = yaml_structure(golden);
  const auto actual = yaml_structure(exported);
  REQUIRE(expected.size() > 3);
  for (const auto& [path, kind] : expected) {
    INFO("key " << path);
    REQUIRE(actual.count(path) == 1);
    CHECK(actual.at(path) == kind);
  }
}

/// Per line, the number of whitespace-separated tokens that parse as numbers (-1: a token that does not).
std::vector<int> number_counts(const std::string& text) {
  std::vector<int> counts;
  for (const std::string& line : lines_of(text)) {
    std::istringstream tokens(line);
    int n = 0;
    for (std::string token; tokens >> token;) {
      std::size_t used = 0;
      try {
        (void)std::stod(token, &used);
      } catch (...) {
        used = 0;
      }
      n = (used == token.size() && n >= 0) ? n + 1 : -1;
    }
    counts.push_back(n);
  }
  return counts;
}

/// PSINS clbtfile variables: name -> "RxC".
std::map<std::string, std::string> clbt_structure(const std::string& text) {
  std::map<std::string, std::string> shapes;
  const std::vector<std::string> lines = lines_of(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::size_t open = lines[i].find(" = [");
    if (open == std::string::npos || lines[i][0] == '%') continue;
    int rows = 0, columns = 0;
    for (std::size_t j = i + 1; j < lines.size() && lines[j].find(']') == std::string::npos; ++j) {
      std::istringstream numbers(lines[j]);
      int n = 0;
      for (double x = 0.0; numbers >> x;) ++n;
      columns = n;
      ++rows;
    }
    shapes[lines[i].substr(0, open)] = std::to_string(rows) + "x" + std::to_string(columns);
  }
  return shapes;
}

ImuParameters example_parameters() {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const auto triad = [&](double bias) {
    TriadErrors t;
    t.bias = Vector3(n(rng), n(rng), n(rng)) * bias;
    t.scale_factor_error = Vector3(n(rng), n(rng), n(rng)) * 50e-6;
    for (const auto& [i, j] : kInstallationEntries) t.installation(i, j) = n(rng) * 30 * kArcsec;
    return t;
  };
  ImuParameters p;
  p.gyro = triad(0.01 * kDegPerHour);
  p.accelerometer = triad(50 * kMicroG);
  return p;
}

ExportMetadata full_metadata() {
  ExportMetadata m;
  m.rate_hz = 100.0;
  m.gyro_noise_density = NoiseSetting{1e-6, "test"};
  m.accel_noise_density = NoiseSetting{1e-4, "test"};
  m.gyro_random_walk = NoiseSetting{1e-8, "test"};
  m.accel_random_walk = NoiseSetting{1e-6, "test"};
  return m;
}

ImuExtraErrors example_extra() {
  ImuExtraErrors e;
  e.accel_lever_arm.col(1) = Vector3(0.012, -0.008, 0.010);
  e.accel_lever_arm.col(2) = Vector3(-0.009, 0.011, 0.007);
  e.accel_quadratic_scale_factor = Vector3(3e-6, -2e-6, 2.5e-6);
  e.gyro_g_sensitivity << 0.02, -0.015, 0.01, 0.012, 0.025, -0.01, -0.008, 0.015, 0.02;
  e.gyro_g_sensitivity *= kDegPerHour / 9.80665;
  e.time_offset = 0.002;
  return e;
}

const ExportFile& file_named(const std::vector<ExportFile>& files, const std::string& name) {
  for (const ExportFile& f : files) {
    if (f.name == name) return f;
  }
  FAIL("no file " << name);
  throw std::logic_error("unreachable");
}

/// The matrix under `key:` (block rows), searched from `anchor`.
Eigen::MatrixXd matrix_after(const std::string& text, const std::string& anchor, const std::string& key) {
  std::size_t position = text.find(anchor);
  REQUIRE(position != std::string::npos);
  position = text.find(key + ":\n", position);
  REQUIRE(position != std::string::npos);
  std::vector<std::vector<double>> rows;
  std::istringstream lines(text.substr(text.find('\n', position) + 1));
  for (std::string line; std::getline(lines, line);) {
    const std::size_t dash = line.find("- [");
    if (dash == std::string::npos || line.find_first_not_of(' ') != dash) break;
    std::string inside = line.substr(dash + 3, line.find(']') - dash - 3);
    std::replace(inside.begin(), inside.end(), ',', ' ');
    std::istringstream numbers(inside);
    std::vector<double> row;
    for (double x = 0.0; numbers >> x;) row.push_back(x);
    rows.push_back(row);
  }
  REQUIRE(!rows.empty());
  Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows[0].size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < rows[i].size(); ++j) M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
  }
  return M;
}

Vector3 vector_after(const std::string& text, const std::string& key) {
  const std::size_t position = text.find(key + ": [");
  REQUIRE(position != std::string::npos);
  std::string inside = text.substr(position + key.size() + 3, text.find(']', position) - position - key.size() - 3);
  std::replace(inside.begin(), inside.end(), ',', ' ');
  std::istringstream numbers(inside);
  Vector3 v;
  REQUIRE(static_cast<bool>(numbers >> v.x() >> v.y() >> v.z()));
  return v;
}

}  // namespace

TEST_CASE("Kalibr: imu.yaml is the flat input layout, results-imu.yaml the result layout", "[export][golden]") {
  const std::vector<ExportFile> files = export_calibration(example_parameters(), full_metadata(), ExportFormat::kalibr);
  const std::string& input = file_named(files, "imu.yaml").content;
  const std::string& result = file_named(files, "results-imu.yaml").content;
  INFO(input);
  check_same_layout(read_file(kGolden + "kalibr_imu.yaml"), input);
  check_same_layout(read_file(kGolden + "kalibr_results_imu.yaml"), result);
  // PyYAML (Kalibr) reads YAML 1.1: no OpenCV "%YAML:1.0" directive, no nesting in the input file
  // (ConfigReader.py ImuParameters reads data["update_rate"] etc. at the top level).
  CHECK(input.find("%YAML") == std::string::npos);
  CHECK(result.find("%YAML") == std::string::npos);
  CHECK(input.find("imu0:") == std::string::npos);
}

TEST_CASE("OpenVINS: kalibr_imu_chain.yaml has the layout of OpenVINS's own config files", "[export][golden]") {
  for (const ExportFormat format : {ExportFormat::openvins_kalibr, ExportFormat::openvins_rpng}) {
    const std::vector<ExportFile> files = export_calibration(example_parameters(), full_metadata(), format);
    REQUIRE(files.size() == 1);
    INFO(files[0].content);
    check_same_layout(read_file(kGolden + "openvins_kalibr_imu_chain.yaml"), files[0].content);
    CHECK(files[0].content.rfind("%YAML:1.0\n", 0) == 0);  // cv::FileStorage requires it on the first line
  }
}

TEST_CASE("imu_tk: the calib files hold only the 21 numbers in CalibratedTriad_::save's layout", "[export][golden]") {
  ExportMetadata metadata = full_metadata();
  metadata.extra = example_extra();
  std::vector<std::string> warnings;
  const std::vector<ExportFile> files = export_calibration(example_parameters(), metadata, ExportFormat::imu_tk, &warnings);
  const std::vector<int> layout = number_counts(read_file(kGolden + "imu_tk_acc.calib"));
  CHECK(number_counts(file_named(files, "acc.calib").content) == layout);
  CHECK(number_counts(file_named(files, "gyro.calib").content) == layout);
  // imu_tk has no place for any real-data term: all four named in the frame file and warned about.
  CHECK(warnings.size() == 4);
  const std::string& frame = file_named(files, "body_to_imu_tk.txt").content;
  CHECK_THAT(frame, Catch::Contains("accelerometer.lever_arm") && Catch::Contains("gyro.g_sensitivity") &&
                        Catch::Contains("accelerometer.quadratic_scale_factor") && Catch::Contains("time_offset"));
}

TEST_CASE("PSINS: clbt.m has every variable of clbtfile's layout, the real-data terms in them", "[export][golden]") {
  ExportMetadata metadata = full_metadata();
  metadata.extra = example_extra();
  std::vector<std::string> warnings;
  const ImuParameters p = example_parameters();
  const std::vector<ExportFile> files = export_calibration(p, metadata, ExportFormat::psins, &warnings);
  CHECK(warnings.empty());  // PSINS has a place for every term
  const std::string& text = files.at(0).content;
  INFO(text);
  // clbtfile.m, the '.m' branch of its reader: run(fname); clbt.Kg = Kg; clbt.eb = eb'; clbt.Ka = Ka;
  // clbt.db = db'; clbt.Ka2 = Ka2'; clbt.Kap = Kap'; clbt.rx = rx'; ...; clbt.tGA = tGA (gSens: written
  // by clbtfile when present).
  const auto expected = clbt_structure(read_file(kGolden + "psins_clbt.m"));
  const auto actual = clbt_structure(text);
  REQUIRE(expected.size() == 11);
  for (const auto& [name, shape] : expected) {
    INFO("variable " << name);
    REQUIRE(actual.count(name) == 1);
    CHECK(actual.at(name) == shape);
  }
  // The values, in clbtfile's units (cm, ms, ug/g^2 and deg/h/g of PSINS's g0 = 9.7803267715).
  constexpr double kPsinsG0 = 9.7803267715;
  std::istringstream rz_line(text.substr(text.find("\nrz = [\n") + 9));
  Vector3 rz;
  rz_line >> rz.x() >> rz.y() >> rz.z();
  // The lever arms in PSINS's frame (to_psins_frame).
  const Matrix3 C_p_b = to_psins_frame(p, metadata.extra).C_p_b;
  CHECK((rz / 100.0 - C_p_b * metadata.extra.accel_lever_arm.col(2)).norm() < kRoundOff);
  std::istringstream tga_line(text.substr(text.find("\ntGA = [\n") + 10));
  double tga = 0.0;
  tga_line >> tga;
  CHECK(tga == Approx(2.0).epsilon(kRoundOff));
  std::istringstream ka2_line(text.substr(text.find("\nKa2 = [\n") + 10));
  Vector3 ka2;
  ka2_line >> ka2.x() >> ka2.y() >> ka2.z();
  const double ugpg2 = 1e-6 / kPsinsG0;
  for (int i = 0; i < 3; ++i) {
    const double one_plus_k = 1.0 + p.accelerometer.scale_factor_error(i);
    CHECK(ka2(i) * ugpg2 == Approx(metadata.extra.accel_quadratic_scale_factor(i) / (one_plus_k * one_plus_k)).epsilon(kRoundOff));
  }
}

TEST_CASE("Kalibr A and OpenVINS Tg reproduce the g-sensitivity model, Kalibr's rx_i, ry_i, rz_i the lever arms",
          "[export]") {
  const ImuParameters p = example_parameters();
  ExportMetadata metadata = full_metadata();
  metadata.extra = example_extra();
  const Matrix3& G = metadata.extra.gyro_g_sensitivity;
  std::vector<std::string> warnings;
  const std::string kalibr =
      file_named(export_calibration(p, metadata, ExportFormat::kalibr, &warnings), "results-imu.yaml").content;
  INFO(kalibr);
  // Kalibr holds A and the lever arms; the quadratic scale factor and the time offset are left out.
  CHECK(warnings.size() == 2);
  CHECK_THAT(kalibr, Catch::Contains("model: scale-misalignment-size-effect") &&
                         Catch::Contains("#   time_offset = 0.002 s"));

  // A measurement of the sinscal model: w_m = (I + K)(I + dC)^-1 (w_b + G f_b) + b (gyros), the
  // accelerometers without extra terms here (f_b at the reference point).
  const Vector3 w_b(0.1, -0.2, 0.05);
  const Vector3 f_b(0.3, -0.4, 9.7);
  const Vector3 w_m = measure(p.gyro, w_b + G * f_b);
  const Vector3 a_m = measure(p.accelerometer, f_b);

  // Kalibr: w_m = M C_gyro_i C_i_b w_b + A C_gyro_i C_i_b a_b + b_g (IccSensors.py addGyroscopeErrorTerms).
  const Matrix3 C_i_b = matrix_after(kalibr, "imu0:", "  T_i_b").topLeftCorner<3, 3>();
  const Matrix3 M = matrix_after(kalibr, "gyroscopes:", "    M");
  const Matrix3 C_gyro_i = matrix_after(kalibr, "gyroscopes:", "    C_gyro_i");
  const Matrix3 A = matrix_after(kalibr, "gyroscopes:", "    A");
  const Vector3 b_g = vector_after(kalibr, "sinscal_gyroscope_bias");
  const Vector3 kalibr_w_m = M * C_gyro_i * C_i_b * w_b + A * C_gyro_i * C_i_b * f_b + b_g;
  CHECK((kalibr_w_m - w_m).norm() < kRoundOff * w_m.norm());
  // Kalibr's size-effect model: accelerometer j at C_i_b^T r_j_i (IccScaledMisalignedSizeEffectImu).
  CHECK((C_i_b.transpose() * vector_after(kalibr, "    ry_i") - metadata.extra.accel_lever_arm.col(1)).norm() < kRoundOff);
  CHECK((C_i_b.transpose() * vector_after(kalibr, "    rz_i") - metadata.extra.accel_lever_arm.col(2)).norm() < kRoundOff);

  for (const ExportFormat format : {ExportFormat::openvins_kalibr, ExportFormat::openvins_rpng}) {
    const std::string ov = export_calibration(p, metadata, format).at(0).content;
    // OpenVINS: a_I = R_ACCtoIMU Da (a_m - b_a), w_I = R_GYROtoIMU Dw (w_m - b_g - Tg a_I).
    const Matrix3 Tw = matrix_after(ov, "imu0:", "  Tw");
    const Matrix3 Ta = matrix_after(ov, "imu0:", "  Ta");
    const Matrix3 R_IMUtoGYRO = matrix_after(ov, "imu0:", "  R_IMUtoGYRO");
    const Matrix3 R_IMUtoACC = matrix_after(ov, "imu0:", "  R_IMUtoACC");
    const Matrix3 Tg = matrix_after(ov, "imu0:", "  Tg");
    const Matrix3 C_I_b = matrix_after(ov, "imu0:", "  T_i_b").topLeftCorner<3, 3>();
    const Vector3 b_a = vector_after(ov, "sinscal_accelerometer_bias");
    const Vector3 b_w = vector_after(ov, "sinscal_gyroscope_bias");
    const Vector3 a_I = R_IMUtoACC.transpose() * Ta.lu().solve(a_m - b_a);
    const Vector3 w_I = R_IMUtoGYRO.transpose() * Tw.lu().solve(w_m - b_w - Tg * a_I);
    CHECK((a_I - C_I_b * f_b).norm() < kRoundOff * f_b.norm());
    CHECK((w_I - C_I_b * w_b).norm() < kRoundOff * w_b.norm());
    CHECK((matrix_after(ov, "imu0:", "sinscal_R_BODYtoIMU") - C_I_b).norm() < kRoundOff);
  }
}
