// The OpenVINS export read by OpenVINS's own parser: cv::FileStorage, used the way ov_core's
// YamlParser (ov_core/src/utils/opencv_yaml_parse.h) reads kalibr_imu_chain.yaml — the sensor
// node "imu0", each key looked up among its children, scalars with operator>>, 3x3 and 4x4
// matrices element by element as file_node[key][r][c]. The numbers it reads are then put into
// OpenVINS's own compensation (ov_msckf Propagator):
//   a_I = R_ACCtoIMU Da (a_m - b_a),  w_I = R_GYROtoIMU Dw (w_m - b_g - Tg a_I),  Dw = Tw^-1, Da = Ta^-1,
// applied to raw measurements made with the SPEC sensor model from known truth; the result must be
// the true rate and specific force in OpenVINS's IMU frame, x_I = C_I_b x_b (C_I_b from T_i_b).
// Built when OpenCV's core library is installed (Debian libopencv-core-dev; scripts/quickstart.sh
// installs it).
#include <Eigen/LU>
#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "../io/random_triad.hpp"
#include "sinscal/interop/export_formats.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using sinscal::test::random_triad;
using namespace sinscal::io;
using namespace sinscal::interop;

namespace {

using sinscal::units::kArcsec;
using sinscal::units::kDeg;
using sinscal::units::kDegPerHour;
using sinscal::units::kMicroG;

// The file holds shortest round-trip decimals; OpenCV's own number parser may differ from strtod
// by an ulp. The compensation is a few products of O(1) matrices with O(10) inputs: a few ulps
// of 10, far below 1e-12 relative.
constexpr double kCompensationRoundOff = 1e-12;

/// ov_core YamlParser::node_found: the key among the node's children.
bool node_found(const cv::FileNode& node, const std::string& name) {
  for (const cv::FileNode& item : node) {
    if (item.name() == name) return true;
  }
  return false;
}

/// ov_core YamlParser::parse for Eigen::Matrix3d / Matrix4d: element by element, identity where absent.
template <int N>
Eigen::Matrix<double, N, N> read_matrix(const cv::FileNode& sensor, const std::string& key) {
  INFO(key);
  REQUIRE(node_found(sensor, key));
  const cv::FileNode rows = sensor[key];
  REQUIRE(rows.isSeq());
  REQUIRE(static_cast<int>(rows.size()) == N);
  Eigen::Matrix<double, N, N> m = Eigen::Matrix<double, N, N>::Identity();
  for (int r = 0; r < N; ++r) {
    REQUIRE(static_cast<int>(rows[r].size()) == N);
    for (int c = 0; c < N; ++c) m(r, c) = static_cast<double>(rows[r][c]);
  }
  return m;
}

/// ov_core YamlParser::parse for a scalar: `file_node[key] >> value`.
double read_scalar(const cv::FileNode& sensor, const std::string& key) {
  INFO(key);
  REQUIRE(node_found(sensor, key));
  REQUIRE(sensor[key].isReal());
  double value = 0.0;
  sensor[key] >> value;
  return value;
}

Vector3 read_vector(const cv::FileNode& sensor, const std::string& key) {
  INFO(key);
  REQUIRE(node_found(sensor, key));
  const cv::FileNode v = sensor[key];
  REQUIRE(v.isSeq());
  REQUIRE(v.size() == 3);
  return Vector3(static_cast<double>(v[0]), static_cast<double>(v[1]), static_cast<double>(v[2]));
}

NoiseSetting noise(double value) { return NoiseSetting{value, "test value"}; }

}  // namespace

TEST_CASE("OpenVINS: cv::FileStorage reads the export as ov_core does, and OpenVINS's compensation gives the truth",
          "[export][opencv]") {
  std::mt19937_64 rng(20261224);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const ExportFormat format : {ExportFormat::openvins_kalibr, ExportFormat::openvins_rpng}) {
    for (const double size : {1.0, 1000.0}) {  // navigation grade, and errors 1000 times larger (MEMS-like)
      INFO(std::string(export_format_name(format)) << ", error size x" << size);
      ImuParameters parameters;
      parameters.gyro = random_triad(rng, 0.01 * kDegPerHour * size, 30e-6 * size, 20 * kArcsec * size);
      parameters.accelerometer = random_triad(rng, 50 * kMicroG * size, 30e-6 * size, 20 * kArcsec * size);
      ExportMetadata metadata;
      metadata.source = "test";
      metadata.rate_hz = 200.0;
      metadata.gyro_noise_density = noise(1.7e-4);
      metadata.accel_noise_density = noise(2.0e-3);
      metadata.gyro_random_walk = noise(1.9e-5);
      metadata.accel_random_walk = noise(3.0e-3);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) metadata.extra.gyro_g_sensitivity(i, j) = n(rng) * 1e-5 * size;
      }
      std::vector<std::string> warnings;
      const std::vector<ExportFile> files = export_calibration(parameters, metadata, format, &warnings);
      CHECK(warnings.empty());
      REQUIRE(files.size() == 1);

      cv::FileStorage fs(files[0].content, cv::FileStorage::READ | cv::FileStorage::MEMORY);
      REQUIRE(fs.isOpened());
      REQUIRE(node_found(fs.root(), "imu0"));
      const cv::FileNode imu0 = fs["imu0"];
      // ov_msckf VioManagerOptions::print_and_load_noise / print_and_load_state, StateOptions::print.
      CHECK(read_scalar(imu0, "gyroscope_noise_density") == Approx(1.7e-4).epsilon(1e-15));
      CHECK(read_scalar(imu0, "accelerometer_noise_density") == Approx(2.0e-3).epsilon(1e-15));
      CHECK(read_scalar(imu0, "gyroscope_random_walk") == Approx(1.9e-5).epsilon(1e-15));
      CHECK(read_scalar(imu0, "accelerometer_random_walk") == Approx(3.0e-3).epsilon(1e-15));
      CHECK(read_scalar(imu0, "update_rate") == 200.0);
      REQUIRE(node_found(imu0, "model"));
      std::string model;
      imu0["model"] >> model;
      CHECK(model == (format == ExportFormat::openvins_kalibr ? "kalibr" : "rpng"));
      std::string rostopic;
      imu0["rostopic"] >> rostopic;
      CHECK_FALSE(rostopic.empty());

      const Matrix3 Tw = read_matrix<3>(imu0, "Tw");
      const Matrix3 Ta = read_matrix<3>(imu0, "Ta");
      const Matrix3 R_IMUtoGYRO = read_matrix<3>(imu0, "R_IMUtoGYRO");
      const Matrix3 R_IMUtoACC = read_matrix<3>(imu0, "R_IMUtoACC");
      const Matrix3 Tg = read_matrix<3>(imu0, "Tg");
      const Eigen::Matrix4d T_i_b = read_matrix<4>(imu0, "T_i_b");
      const Matrix3 C_I_b = T_i_b.topLeftCorner<3, 3>();
      const Vector3 b_a = read_vector(imu0, "sinscal_accelerometer_bias");
      const Vector3 b_g = read_vector(imu0, "sinscal_gyroscope_bias");
      // The model's triangular shape, as OpenVINS's state holds it.
      const bool lower = format == ExportFormat::openvins_kalibr;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          if ((lower && c > r) || (!lower && c < r)) {
            CHECK(Tw(r, c) == 0.0);
            CHECK(Ta(r, c) == 0.0);
          }
        }
      }
      const Matrix3 Dw = Tw.lu().solve(Matrix3::Identity());
      const Matrix3 Da = Ta.lu().solve(Matrix3::Identity());

      for (int k = 0; k < 10; ++k) {
        const Vector3 omega_ib_b = Vector3(n(rng), n(rng), n(rng)) * 100.0 * kDeg;  // [rad/s]
        const Vector3 f_ib_b = Vector3(n(rng), n(rng), n(rng)) * 10.0;             // [m/s^2]
        // SPEC sensor model, with the gyro's g-sensitivity: omega_b = N_g (w_m - b_g) - G f_b.
        const Vector3 w_m = measure(parameters.gyro, omega_ib_b + metadata.extra.gyro_g_sensitivity * f_ib_b);
        const Vector3 a_m = measure(parameters.accelerometer, f_ib_b);
        const Vector3 a_I = R_IMUtoACC.transpose() * Da * (a_m - b_a);
        const Vector3 w_I = R_IMUtoGYRO.transpose() * Dw * (w_m - b_g - Tg * a_I);
        CHECK((a_I - C_I_b * f_ib_b).norm() <= kCompensationRoundOff * f_ib_b.norm());
        CHECK((w_I - C_I_b * omega_ib_b).norm() <= kCompensationRoundOff * omega_ib_b.norm());
      }
    }
  }
}
