// The export files (io/export_formats.hpp): read back the way the target tool reads them (numbers
// of the YAML rows, imu_tk's 21 numbers in order, PSINS's MATLAB rows with its units) and converted
// back to the SPEC model, they reproduce the compensation map within 1e-12; YAML numbers are floats
// to PyYAML; the metadata comes from a calibration result or a truth file.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "sinscal/io/errors.hpp"
#include "sinscal/interop/export_formats.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using namespace sinscal::io;
using namespace sinscal::interop;
using nlohmann::json;

namespace {

using sinscal::units::kPi;
using sinscal::units::kArcsec;
using sinscal::units::kDegPerHour;
using sinscal::units::kMicroG;
// Converting back reproduces the SPEC compensation map within 1e-12.
constexpr double kRoundTrip = 1e-12;

ImuParameters example_parameters() {
  std::mt19937_64 rng(42);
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

double map_difference(const TriadErrors& a, const TriadErrors& b) {
  const CompensationMap ma = compensation_map(a);
  const CompensationMap mb = compensation_map(b);
  return std::max((ma.N - mb.N).cwiseAbs().maxCoeff(), (ma.bias - mb.bias).norm() / ma.bias.norm());
}

double imu_map_difference(const ImuParameters& a, const ImuParameters& b) {
  return std::max(map_difference(a.gyro, b.gyro), map_difference(a.accelerometer, b.accelerometer));
}

/// The parameters in PSINS's frame (to_psins_frame): both compensation maps turned by C_p_b.
ImuParameters in_psins_frame(const ImuParameters& p) {
  const Matrix3 C_p_b = to_psins_frame(p, {}).C_p_b;
  const auto turned = [&](const TriadErrors& e) {
    CompensationMap map = compensation_map(e);
    map.N = C_p_b * map.N;
    return triad_errors_from_map(map);
  };
  return {turned(p.gyro), turned(p.accelerometer)};
}

std::string single_file(const ImuParameters& p, ExportFormat format, const ExportMetadata& metadata = {}) {
  const std::vector<ExportFile> files = export_calibration(p, metadata, format);
  REQUIRE(files.size() == 1);
  return files.front().content;
}

// PyYAML's (YAML 1.1) float pattern: a point is required, the exponent carries a sign.
const std::regex kPyYamlFloat(R"([-+]?([0-9][0-9_]*)?\.[0-9_]*([eE][-+][0-9]+)?)");

std::vector<double> parse_flow_row(const std::string& row) {
  const std::size_t open = row.find('[');
  const std::size_t close = row.find(']');
  REQUIRE(open != std::string::npos);
  REQUIRE(close != std::string::npos);
  std::vector<double> values;
  std::stringstream items(row.substr(open + 1, close - open - 1));
  std::string item;
  while (std::getline(items, item, ',')) {
    item.erase(0, item.find_first_not_of(' '));
    INFO("YAML number " << item);
    CHECK(std::regex_match(item, kPyYamlFloat));
    values.push_back(std::stod(item));
  }
  return values;
}

/// The matrix of block-sequence rows after the anchors (found one after the other in the text).
Eigen::MatrixXd yaml_matrix(const std::string& text, const std::vector<std::string>& anchors) {
  std::size_t position = 0;
  for (const std::string& anchor : anchors) {
    position = text.find(anchor, position);
    INFO("anchor " << anchor);
    REQUIRE(position != std::string::npos);
    position += anchor.size();
  }
  std::istringstream lines(text.substr(text.find('\n', position) + 1));
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos || line.compare(first, 3, "- [") != 0) break;
    rows.push_back(parse_flow_row(line));
  }
  REQUIRE(!rows.empty());
  Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.front().size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    REQUIRE(rows[i].size() == rows.front().size());
    for (std::size_t j = 0; j < rows[i].size(); ++j) {
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
    }
  }
  return M;
}

Vector3 yaml_vector(const std::string& text, const std::string& key) {
  const std::size_t position = text.find(key + ": [");
  REQUIRE(position != std::string::npos);
  const std::vector<double> v = parse_flow_row(text.substr(position, text.find('\n', position) - position));
  REQUIRE(v.size() == 3);
  return Vector3(v[0], v[1], v[2]);
}

/// The rows of a PSINS clbtfile variable "NAME = [ ... ];" (MATLAB numbers separated by blanks).
Eigen::MatrixXd psins_variable(const std::string& text, const std::string& name) {
  const std::size_t position = text.find("\n" + name + " = [\n");
  REQUIRE(position != std::string::npos);
  std::istringstream lines(text.substr(position + name.size() + 6));
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(lines, line) && line.find(']') == std::string::npos) {
    std::istringstream numbers(line);
    std::vector<double> row;
    double x = 0.0;
    while (numbers >> x) row.push_back(x);
    rows.push_back(row);
  }
  Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.front().size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < rows[i].size(); ++j) {
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
    }
  }
  return M;
}

/// imu_tk CalibratedTriad_::load: 9 numbers of T, 9 of K, 3 of B, read with operator>>.
ImuTkTriad imu_tk_load(const std::string& text) {
  std::istringstream in(text);
  double values[21];
  for (double& v : values) REQUIRE(static_cast<bool>(in >> v));
  ImuTkTriad triad;
  triad.T = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(values);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> K(values + 9);
  CHECK(Matrix3(K).isDiagonal(0.0));
  triad.scale = K.diagonal();
  triad.bias = Vector3(values[18], values[19], values[20]);
  return triad;
}

}  // namespace

TEST_CASE("yaml_number always has a point and a signed exponent", "[export]") {
  CHECK(yaml_number(3.0) == "3.0");
  CHECK(yaml_number(0.0) == "0.0");
  CHECK(yaml_number(-0.5) == "-0.5");
  CHECK(yaml_number(1e-05) == "1.0e-05");
  CHECK(yaml_number(1.5e-07) == "1.5e-07");
  CHECK(yaml_number(1e+23) == "1.0e+23");
  CHECK(std::stod(yaml_number(0.1 + 0.2)) == 0.1 + 0.2);
  CHECK_THROWS_AS(yaml_number(std::nan("")), std::invalid_argument);
}

TEST_CASE("format names", "[export]") {
  for (const ExportFormat f : {ExportFormat::kalibr, ExportFormat::openvins_kalibr, ExportFormat::openvins_rpng,
                               ExportFormat::imu_tk, ExportFormat::psins, ExportFormat::json, ExportFormat::text}) {
    CHECK(export_format_from_name(export_format_name(f)) == f);
  }
  CHECK(export_format_from_name("openvins") == ExportFormat::openvins_kalibr);
  CHECK(export_format_from_name("imu-tk") == ExportFormat::imu_tk);
  CHECK_FALSE(export_format_from_name("Kalibr"));
  CHECK_FALSE(export_format_from_name(""));
}

TEST_CASE("Kalibr results-imu.yaml read back reproduces the calibration", "[export]") {
  const ImuParameters p = example_parameters();
  ExportMetadata metadata;
  metadata.rate_hz = 100.0;
  metadata.gyro_noise_density = NoiseSetting{2.9e-7, "a test value"};
  std::vector<std::string> warnings;
  const std::vector<ExportFile> files = export_calibration(p, metadata, ExportFormat::kalibr, &warnings);
  REQUIRE(files.size() == 2);
  CHECK(files[0].name == "imu.yaml");
  CHECK(files[1].name == "results-imu.yaml");
  const std::string& yaml = files[1].content;
  INFO(yaml);
  CHECK(yaml.find("  model: scale-misalignment\n") != std::string::npos);
  CHECK(yaml.find("  update_rate: 100.0\n") != std::string::npos);
  CHECK(yaml.find("  # gyroscope_noise_density [rad/s/sqrt(Hz)]: a test value\n  gyroscope_noise_density: 2.9e-07\n") !=
        std::string::npos);
  // Unknown values: a comment in the files and a warning each (three keys, once for imu.yaml).
  CHECK(yaml.find("# accelerometer_noise_density [m/s^2/sqrt(Hz)]: no value") != std::string::npos);
  CHECK(files[0].content.find("# accelerometer_noise_density [m/s^2/sqrt(Hz)]: no value") != std::string::npos);
  REQUIRE(warnings.size() == 3);
  CHECK_THAT(warnings[0], Catch::StartsWith("kalibr: accelerometer_noise_density has no value"));

  KalibrScaleMisalignment k;
  const Eigen::MatrixXd T_i_b = yaml_matrix(yaml, {"imu0:", "T_i_b:"});
  REQUIRE(T_i_b.rows() == 4);
  CHECK(T_i_b.col(3).head<3>().isZero(0.0));
  k.C_i_b = T_i_b.topLeftCorner<3, 3>();
  k.M_accel = yaml_matrix(yaml, {"accelerometers:", "M:"});
  k.M_gyro = yaml_matrix(yaml, {"gyroscopes:", "    M:"});
  k.C_gyro_i = yaml_matrix(yaml, {"gyroscopes:", "C_gyro_i:"});
  CHECK(yaml_matrix(yaml, {"gyroscopes:", "A:"}).isZero(0.0));
  k.accel_bias = yaml_vector(yaml, "sinscal_accelerometer_bias");
  k.gyro_bias = yaml_vector(yaml, "sinscal_gyroscope_bias");
  CHECK(k.M_accel(0, 1) == 0.0);  // the lower-triangular form survives the text
  CHECK(imu_map_difference(p, from_kalibr(k)) < kRoundTrip);
}

TEST_CASE("OpenVINS kalibr_imu_chain.yaml read back reproduces the calibration (both models)", "[export]") {
  const ImuParameters p = example_parameters();
  for (const auto& [format, model, name] :
       {std::tuple{ExportFormat::openvins_kalibr, OpenVinsModel::kalibr, "kalibr"},
        std::tuple{ExportFormat::openvins_rpng, OpenVinsModel::rpng, "rpng"}}) {
    const std::string yaml = single_file(p, format);
    INFO(yaml);
    CHECK(yaml.rfind("%YAML:1.0\n", 0) == 0);  // OpenCV FileStorage needs the directive first
    CHECK(yaml.find(std::string("  model: \"") + name + "\"\n") != std::string::npos);
    OpenVinsIntrinsics o;
    o.model = model;
    o.Tw = yaml_matrix(yaml, {"  Tw:"});
    o.Ta = yaml_matrix(yaml, {"  Ta:"});
    o.R_IMUtoGYRO = yaml_matrix(yaml, {"  R_IMUtoGYRO:"});
    o.R_IMUtoACC = yaml_matrix(yaml, {"  R_IMUtoACC:"});
    o.Tg = yaml_matrix(yaml, {"  Tg:"});
    o.C_I_b = yaml_matrix(yaml, {"sinscal_R_BODYtoIMU:"});
    o.accel_bias = yaml_vector(yaml, "sinscal_accelerometer_bias");
    o.gyro_bias = yaml_vector(yaml, "sinscal_gyroscope_bias");
    CHECK(imu_map_difference(p, from_openvins(o)) < kRoundTrip);
  }
}

TEST_CASE("imu_tk acc.calib and gyro.calib read like CalibratedTriad::load reproduce the calibration",
          "[export]") {
  const ImuParameters p = example_parameters();
  const std::vector<ExportFile> files = export_calibration(p, {}, ExportFormat::imu_tk);
  REQUIRE(files.size() == 3);
  CHECK(files[0].name == "acc.calib");
  CHECK(files[1].name == "gyro.calib");
  CHECK(files[2].name == "body_to_imu_tk.txt");
  ImuTkCalibration t;
  t.accelerometer = imu_tk_load(files[0].content);
  t.gyro = imu_tk_load(files[1].content);
  std::istringstream frame(files[2].content);
  std::string line;
  int row = 0;
  while (std::getline(frame, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream numbers(line);
    REQUIRE(row < 3);
    REQUIRE(static_cast<bool>(numbers >> t.C_t_b(row, 0) >> t.C_t_b(row, 1) >> t.C_t_b(row, 2)));
    ++row;
  }
  CHECK(row == 3);
  CHECK(t.accelerometer.T(2, 0) == 0.0);
  CHECK(imu_map_difference(p, from_imu_tk(t)) < kRoundTrip);
}

TEST_CASE("PSINS clbt.m read back with PSINS's units reproduces the calibration", "[export]") {
  const ImuParameters p = example_parameters();
  const std::string text = single_file(p, ExportFormat::psins);
  INFO(text);
  // psins base/glvf.m: glv.dph = pi/180/3600, glv.ug = 1e-6 * 9.7803267715 (not standard gravity).
  constexpr double kPsinsDph = kPi / 180.0 / 3600.0;
  constexpr double kPsinsUg = 1e-6 * 9.7803267715;
  PsinsCalibration c;
  c.Kg = psins_variable(text, "Kg");
  c.Ka = psins_variable(text, "Ka");
  c.eb = Vector3(psins_variable(text, "eb").transpose()) * kPsinsDph;
  c.db = Vector3(psins_variable(text, "db").transpose()) * kPsinsUg;
  for (const char* zero : {"Ka2", "Kap", "rx", "ry", "rz", "gSens"}) {
    CHECK(psins_variable(text, zero).isZero(0.0));  // every variable clbtfile's reader needs
  }
  CHECK(psins_variable(text, "tGA").isZero(0.0));
  // In PSINS's frame: Ka lower triangular, the calibration the body-frame one turned by C_p_b.
  CHECK(c.Ka(0, 1) == 0.0);
  CHECK(c.Ka(0, 2) == 0.0);
  CHECK(c.Ka(1, 2) == 0.0);
  CHECK(imu_map_difference(in_psins_frame(p), from_psins(c)) < kRoundTrip);
}

TEST_CASE("json export holds every convention and the compensation map", "[export]") {
  const ImuParameters p = example_parameters();
  const json j = json::parse(single_file(p, ExportFormat::json));
  for (const char* key : {"compensation", "kalibr", "openvins_kalibr", "openvins_rpng", "imu_tk", "psins"}) {
    CHECK(j.contains(key));
  }
  const JsonView root(j, "export.json");
  CompensationMap gyro;
  gyro.N = root.at("compensation").at("gyro").at("N").matrix3();
  gyro.bias = root.at("compensation").at("gyro").at("bias").vector3();
  CHECK(map_difference(p.gyro, triad_errors_from_map(gyro)) < kRoundTrip);
  PsinsCalibration c;
  c.Kg = root.at("psins").at("Kg").matrix3();
  c.eb = root.at("psins").at("eb_rad_per_s").vector3();
  c.Ka = root.at("psins").at("Ka").matrix3();
  c.db = root.at("psins").at("db_mps2").vector3();
  CHECK(imu_map_difference(in_psins_frame(p), from_psins(c)) < kRoundTrip);
}

TEST_CASE("text export is human-readable in engineering units", "[export]") {
  ImuParameters p;
  p.gyro.bias = Vector3(0.01, 0.0, 0.0) * kDegPerHour;
  p.accelerometer.scale_factor_error = Vector3(0.0, 100e-6, 0.0);
  const std::string text = single_file(p, ExportFormat::text);
  INFO(text);
  CHECK(text.find("gyro bias [deg/h]") != std::string::npos);
  CHECK(text.find("0.01000") != std::string::npos);
  CHECK(text.find("-99.990") != std::string::npos);  // N_yy - 1 = 1/(1 + 100 ppm) - 1 = -99.990 ppm
  CHECK(text.find("Kalibr C_i_b") != std::string::npos);
}

TEST_CASE("export metadata from a calibration result or a truth file", "[export]") {
  SECTION("calibration result settings") {
    const json doc = json::parse(R"({"settings": {"imu_rate_hz": 200,
        "noise": {"gyro_arw_rad_per_sqrt_s": [1e-6, 3e-6, 2e-6], "accel_vrw_mps_per_sqrt_s": [5e-5, 5e-5, 5e-5]},
        "bias_random_walk": {"gyro": 0.0, "accelerometer": 1e-7}}})");
    const ExportMetadata m = read_export_metadata(JsonView(doc, "result.json"));
    CHECK(m.source == "result.json");
    CHECK(m.rate_hz == 200.0);
    REQUIRE(m.gyro_noise_density);
    CHECK(m.gyro_noise_density->value == 3e-6);  // the largest axis
    // A filter setting, said to be one (it may be calibrate's default, not this IMU's noise).
    CHECK_THAT(m.gyro_noise_density->source, Catch::Contains("not a measurement"));
    REQUIRE(m.accel_noise_density);
    CHECK(m.accel_noise_density->value == 5e-5);
    CHECK_FALSE(m.gyro_random_walk);  // zero: unknown for the tools, which need a positive value
    REQUIRE(m.accel_random_walk);
    CHECK(m.accel_random_walk->value == 1e-7);
  }
  SECTION("simulator truth") {
    const json doc = json::parse(R"({"simulation": {"rate_hz": 100}})");
    const ExportMetadata m = read_export_metadata(JsonView(doc, "truth.json"));
    CHECK(m.rate_hz == 100.0);
    CHECK_FALSE(m.gyro_noise_density);
  }
  SECTION("a malformed member is an input error naming its JSON path") {
    const json doc = json::parse(R"({"settings": {"noise": {"gyro_arw_rad_per_sqrt_s": "a lot"}}})");
    try {
      (void)read_export_metadata(JsonView(doc, "result.json"));
      FAIL("no InputError");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains("result.json") && Catch::Contains("settings.noise.gyro_arw_rad_per_sqrt_s"));
    }
  }
}

TEST_CASE("an IMU that cannot be factored is refused", "[export]") {
  ImuParameters p;
  p.accelerometer.installation << 0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0;  // sqrt(2) x a 45 deg rotation: det 2 > 0, fine
  CHECK_NOTHROW(export_calibration(p, {}, ExportFormat::kalibr));
  p.accelerometer.installation << 0.0, 2.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0;  // det(I + dC) = -3
  CHECK_THROWS_AS(export_calibration(p, {}, ExportFormat::kalibr), std::invalid_argument);
}
