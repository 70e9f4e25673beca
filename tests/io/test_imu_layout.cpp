// The IMU's own axes and units (io/imu_layout.hpp): parsing, errors by JSON path, the conversion of
// raw rows into b-axis increments, and a result's map into the IMU's axes.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "../cli/run_command.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/run_manifest.hpp"

using namespace sinscal;
using namespace sinscal::io;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
// Unit conversions multiply and divide O(1) values by exact factors: a few ulp.
constexpr double kRoundOff = 1e-15;
const std::string kSite = R"("site": {"latitude_deg": 45.75, "longitude_deg": 126.63, "height_m": 150.0})";

Matrix3 forward_right_down() {
  Matrix3 T;
  T << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return T;
}

std::string manifest_error(const std::string& members) {
  const TemporaryDirectory dir;
  write_text_file(dir.file("imu.csv"), "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n");
  write_text_file(dir.file("reference.csv"), "t,qw,qx,qy,qz\n");
  write_text_file(dir.file("run.json"), "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv", )" + members + "}");
  try {
    (void)load_run_manifest(dir.file("run.json"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// A fixed list of samples as an ImuSource.
class VectorSource : public ImuSource {
 public:
  explicit VectorSource(std::vector<ImuSample> samples) : samples_(std::move(samples)) {}
  bool next(ImuSample& s) override {
    if (next_ >= samples_.size()) return false;
    s = samples_[next_++];
    return true;
  }
  void rewind() override { next_ = 0; }

 private:
  std::vector<ImuSample> samples_;
  std::size_t next_ = 0;
};
}  // namespace

TEST_CASE("imu layout: axis names give C_b_imu, bad sets say why", "[imu_layout]") {
  CHECK(imu_axes_matrix({"y", "x", "-z"}) == forward_right_down());
  CHECK(imu_axes_matrix({"x", "y", "z"}) == Matrix3::Identity());
  CHECK(imu_axes_matrix({"+x", "-y", "-z"}) == Vector3(1, -1, -1).asDiagonal().toDenseMatrix());
  const auto message = [](const std::array<std::string, 3>& axes) {
    try {
      (void)imu_axes_matrix(axes);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(message({"x", "x", "z"}), Catch::Contains("signed permutation"));
  CHECK_THAT(message({"y", "x", "z"}), Catch::Contains("determinant -1"));
  CHECK_THAT(message({"north", "x", "z"}), Catch::Contains("expected an axis of b"));
}

TEST_CASE("imu layout: manifest members, errors by JSON path", "[imu_layout][manifest]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("imu.csv"), "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n");
  write_text_file(dir.file("reference.csv"), "t,qw,qx,qy,qz\n");
  write_text_file(dir.file("run.json"), "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv",
      "imu_axes": ["y", "x", "-z"], "imu_units": {"gyro": {"pulse_weight": "0.5 arcsec"}, "accelerometer": "mg"}})");
  const RunManifest m = load_run_manifest(dir.file("run.json"));
  CHECK(m.imu_layout.C_b_imu == forward_right_down());
  CHECK(m.imu_layout.gyro.kind == ImuOutputKind::count);
  CHECK(m.imu_layout.gyro.si_per_unit == Approx(0.5 * kDeg / 3600.0).epsilon(1e-15));
  CHECK(m.imu_layout.accelerometer.kind == ImuOutputKind::rate);
  CHECK(m.imu_layout.accelerometer.si_per_unit == Approx(9.80665e-3).epsilon(1e-15));
  // Written back and read again: the same layout.
  nlohmann::json j = run_manifest_to_json(m);
  write_text_file(dir.file("run2.json"), j.dump());
  const RunManifest back = load_run_manifest(dir.file("run2.json"));
  CHECK(back.imu_layout.C_b_imu == m.imu_layout.C_b_imu);
  CHECK(back.imu_layout.gyro.si_per_unit == m.imu_layout.gyro.si_per_unit);
  CHECK(back.imu_layout.accelerometer.name == "mg");
  // The default layout writes nothing.
  CHECK_FALSE(run_manifest_to_json(RunManifest{}).contains("imu_axes"));
  CHECK_FALSE(run_manifest_to_json(RunManifest{}).contains("imu_units"));

  CHECK_THAT(manifest_error(R"("imu_axes": ["y", "y", "z"])"), Catch::Contains("imu_axes[1]") && Catch::Contains("signed permutation"));
  CHECK_THAT(manifest_error(R"("imu_axes": ["y", "x", "z"])"), Catch::Contains("imu_axes") && Catch::Contains("determinant -1"));
  CHECK_THAT(manifest_error(R"("imu_axes": ["x", "y"])"), Catch::Contains("imu_axes") && Catch::Contains("three axis names"));
  CHECK_THAT(manifest_error(R"("imu_axes": ["x", "y", 3])"), Catch::Contains("imu_axes[2]"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": "deg/hr"})"),
             Catch::Contains("imu_units.gyro") && Catch::Contains("deg/hr") && Catch::Contains("\"deg/s\""));
  CHECK_THAT(manifest_error(R"("imu_units": {"accelerometer": "deg/s"})"), Catch::Contains("imu_units.accelerometer"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": {"pulse_weight": "-1 arcsec"}})"),
             Catch::Contains("imu_units.gyro.pulse_weight") && Catch::Contains("positive"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": {"pulse_weight": 0}})"), Catch::Contains("positive"));
  CHECK_THAT(manifest_error(R"("imu_units": {"accelerometer": {"pulse_weight": "1e-4 arcsec"}})"),
             Catch::Contains("imu_units.accelerometer.pulse_weight") && Catch::Contains("velocity"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": "rad", "magnetometer": "T"})"), Catch::Contains("magnetometer"));
}

TEST_CASE("imu layout: rows in deg/s and g become b-axis increments, and back", "[imu_layout]") {
  ImuLayout layout;
  layout.C_b_imu = forward_right_down();
  parse_imu_units_list("gyro=deg/s,accelerometer=g", layout);
  const double dt = 0.01;
  const ImuSample raw{1.0, Vector3(1.0, 2.0, 3.0), Vector3(0.1, 0.2, -1.0)};
  const ImuSample b = body_axes_sample(layout, raw, dt);
  // By hand: b = T (value * unit * dt): b x = IMU y, b y = IMU x, b z = -IMU z.
  CHECK(b.dtheta.x() == Approx(2.0 * kDeg * dt).epsilon(kRoundOff));
  CHECK(b.dtheta.y() == Approx(1.0 * kDeg * dt).epsilon(kRoundOff));
  CHECK(b.dtheta.z() == Approx(-3.0 * kDeg * dt).epsilon(kRoundOff));
  CHECK(b.dv.z() == Approx(1.0 * 9.80665 * dt).epsilon(kRoundOff));
  const ImuSample again = layout_sample(layout, b, dt);
  CHECK((again.dtheta - raw.dtheta).norm() < 4 * kRoundOff * raw.dtheta.norm());
  CHECK((again.dv - raw.dv).norm() < 4 * kRoundOff * raw.dv.norm());
  // Counts times the pulse weight.
  layout.gyro = imu_pulse_unit(1e-6);
  CHECK(body_axes_sample(layout, ImuSample{0.0, Vector3(3, 0, 0), Vector3::Zero()}, dt).dtheta.y() == 3e-6);
  CHECK_THROWS_AS(imu_pulse_unit(0.0), std::invalid_argument);
  CHECK_THROWS_AS(parse_imu_units_list("gyro=g", layout), std::invalid_argument);
  CHECK_THROWS_AS(parse_imu_units_list("gyros=deg/s", layout), std::invalid_argument);
  CHECK_THROWS_AS(parse_imu_axes_list("y,x"), std::invalid_argument);
  CHECK_THROWS_AS(parse_imu_axes_list("y,x,z"), std::invalid_argument);
}

TEST_CASE("imu layout: raw ADC counts, (count - count_zero) * count_weight over the row's own interval", "[imu_layout][counts]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("imu.csv"), "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n");
  write_text_file(dir.file("reference.csv"), "t,qw,qx,qy,qz\n");
  write_text_file(dir.file("run.json"), "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv",
      "imu_units": {"gyro": {"count_weight": "1.598e-4 rad/s", "count_zero": 32768},
                    "accelerometer": {"count_weight": "0.5 mg", "count_zero": [32768, 32000, 33000]}}})");
  const RunManifest m = load_run_manifest(dir.file("run.json"));
  REQUIRE(m.imu_layout.gyro.count_zero);
  CHECK(m.imu_layout.gyro.kind == ImuOutputKind::rate);
  CHECK(*m.imu_layout.gyro.count_zero == Vector3::Constant(32768.0));
  CHECK(m.imu_layout.accelerometer.si_per_unit == Approx(0.5e-3 * 9.80665).epsilon(kRoundOff));
  // By hand: gyro x = (32868 - 32768) * 1.598e-4 rad/s over a 0.0099 s row; accelerometer z the third zero.
  const double dt = 0.0099;
  const ImuSample raw{1.0, Vector3(32868, 32768, 32668), Vector3(32768, 32000, 35000)};
  const ImuSample b = body_axes_sample(m.imu_layout, raw, dt);
  CHECK(b.dtheta.x() == Approx(100 * 1.598e-4 * dt).epsilon(kRoundOff));
  CHECK(b.dtheta.y() == 0.0);
  CHECK(b.dtheta.z() == Approx(-100 * 1.598e-4 * dt).epsilon(kRoundOff));
  CHECK(b.dv.x() == Approx(0.0).margin(kRoundOff));
  CHECK(b.dv.z() == Approx(2000 * 0.5e-3 * 9.80665 * dt).epsilon(kRoundOff));
  const ImuSample again = layout_sample(m.imu_layout, b, dt);
  CHECK((again.dtheta - raw.dtheta).norm() < 1e-9);  // counts of 3e4: an ulp of 32768 is 7e-12
  CHECK((again.dv - raw.dv).norm() < 1e-9);
  // Written back: the same weight, a scalar zero stays a number and three zeros an array.
  const nlohmann::json j = run_manifest_to_json(m);
  CHECK(j["imu_units"]["gyro"]["count_zero"] == 32768.0);
  CHECK(j["imu_units"]["accelerometer"]["count_zero"].size() == 3);
  write_text_file(dir.file("run2.json"), j.dump());
  const RunManifest back = load_run_manifest(dir.file("run2.json"));
  CHECK(back.imu_layout.gyro.si_per_unit == m.imu_layout.gyro.si_per_unit);
  CHECK(*back.imu_layout.accelerometer.count_zero == *m.imu_layout.accelerometer.count_zero);

  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": {"count_weight": "1e-4 rad", "count_zero": 0}})"),
             Catch::Contains("imu_units.gyro.count_weight") && Catch::Contains("angular rate"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": {"count_weight": "1e-4 m/s^2", "count_zero": 0}})"),
             Catch::Contains("imu_units.gyro.count_weight"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": {"count_weight": "1e-4 rad/s"}})"),
             Catch::Contains("imu_units.gyro") && Catch::Contains("count_zero"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": {"count_weight": 0, "count_zero": 0}})"), Catch::Contains("positive"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": {"count_weight": 1e-4, "count_zero": [1, 2]}})"),
             Catch::Contains("imu_units.gyro.count_zero") && Catch::Contains("an array of 3"));
  CHECK_THAT(manifest_error(R"("imu_units": {"gyro": {"count_weight": 1e-4, "count_zero": 0, "offset": 1}})"),
             Catch::Contains("offset"));
}

TEST_CASE("imu layout: a value that overflows in the unit conversion stays in its own axis", "[imu_layout]") {
  // 1e308 g is infinite in m/s^2: the range check must still name the IMU column it came from,
  // so the other b axes stay finite (no 0 * inf from the axes' zero entries).
  ImuLayout layout;
  layout.C_b_imu = forward_right_down();
  parse_imu_units_list("gyro=deg/s,accelerometer=g", layout);
  const ImuSample raw{1.0, Vector3(1.0, 2.0, 3.0), Vector3(1e308 / 0.01, 0.2, -1.0)};
  const ImuSample b = body_axes_sample(layout, raw, 0.01);
  CHECK(std::isinf(b.dv.y()));  // b y = IMU x
  CHECK(std::isfinite(b.dv.x()));
  CHECK(std::isfinite(b.dv.z()));
  CHECK(b.dtheta.allFinite());
}

TEST_CASE("imu layout: each row of rates uses its own interval, the first one the nominal", "[imu_layout]") {
  ImuLayout layout;
  parse_imu_units_list("gyro=rad/s,accelerometer=m/s^2", layout);
  // Irregular stamps: 0.01, 0.02, 0.035 (the reader's gap check is not this layer's business).
  const std::vector<ImuSample> rows = {{0.01, Vector3(1, 0, 0), Vector3(0, 0, 10)},
                                       {0.02, Vector3(1, 0, 0), Vector3(0, 0, 10)},
                                       {0.035, Vector3(1, 0, 0), Vector3(0, 0, 10)}};
  SECTION("first interval from the second row") {
    VectorSource raw(rows);
    BodyAxesImuSource source(raw, layout, std::nullopt, "imu.csv");
    std::vector<double> dt;
    ImuSample s;
    for (int pass = 0; pass < 2; ++pass) {
      dt.clear();
      while (source.next(s)) dt.push_back(s.dtheta.x());
      source.rewind();
      REQUIRE(dt.size() == 3);
      CHECK(dt[0] == Approx(0.01).epsilon(kRoundOff * 100));
      CHECK(dt[1] == Approx(0.01).epsilon(kRoundOff * 100));
      CHECK(dt[2] == Approx(0.015).epsilon(kRoundOff * 100));
    }
  }
  SECTION("first interval from rate_hz") {
    VectorSource raw(rows);
    BodyAxesImuSource source(raw, layout, 0.005, "imu.csv");
    ImuSample s;
    REQUIRE(source.next(s));
    CHECK(s.dtheta.x() == 0.005);
    CHECK(s.dv.z() == 0.05);
  }
  SECTION("a single row of rates without rate_hz") {
    VectorSource raw({rows[0]});
    BodyAxesImuSource source(raw, layout, std::nullopt, "imu.csv");
    ImuSample s;
    CHECK_THROWS_WITH(source.next(s), Catch::Contains("imu.csv") && Catch::Contains("interval of the first row"));
  }
}

TEST_CASE("imu layout: a result's states and covariance in the IMU's axes", "[imu_layout]") {
  const Matrix3 T = forward_right_down();
  CalibrationResult b;
  b.layout = StateLayout(InstallationModel::full);
  const int n = b.layout.size();
  REQUIRE(n == 30);
  // The full model's triad states are the 12 SPEC parameters in TriadParam order.
  REQUIRE(b.layout.gyro().J_param_state.isIdentity(0.0));
  REQUIRE(b.layout.accelerometer().J_param_state.isIdentity(0.0));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) A(i, k) = normal(rng);
  }
  b.covariance = A * A.transpose();
  b.state_estimate = Eigen::VectorXd::Zero(n);
  for (int i = 6; i < n; ++i) b.state_estimate(i) = normal(rng);
  const int g = b.layout.gyro().offset;
  const int a = b.layout.accelerometer().offset;
  b.estimate.gyro = unpack(b.state_estimate.segment<12>(g));
  b.estimate.accelerometer = unpack(b.state_estimate.segment<12>(a));

  // The map of the states, column by column from the parameter map of mechanization/imu_axes.hpp.
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n, n);
  for (int c = 6; c < n; ++c) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    x(c) = 1.0;
    const ImuParameters p_imu = imu_parameters_in_imu_axes(
        ImuParameters{unpack(x.segment<12>(g)), unpack(x.segment<12>(a))}, T);
    M.col(c).segment<12>(g) = pack(p_imu.gyro);
    M.col(c).segment<12>(a) = pack(p_imu.accelerometer);
  }
  std::vector<std::string> names;
  const CalibrationResult imu = calibration_result_in_imu_axes(b, T, names);
  CHECK(names == b.layout.names());
  const Eigen::MatrixXd expected = M * b.covariance * M.transpose();
  CHECK((imu.covariance - expected).cwiseAbs().maxCoeff() == 0.0);  // entries moved and negated only
  CHECK((imu.state_estimate - M * b.state_estimate).cwiseAbs().maxCoeff() == 0.0);
  CHECK(pack(imu.estimate.gyro) == imu.state_estimate.segment<12>(g));
  CHECK(pack(imu.estimate.accelerometer) == imu.state_estimate.segment<12>(a));

  SECTION("lower-triangular in b: reordered axes rename the installation states") {
    CalibrationResult lower;
    lower.layout = StateLayout(InstallationModel::lower_triangular);
    const int m = lower.layout.size();
    lower.covariance = Eigen::MatrixXd::Identity(m, m);
    lower.state_estimate = Eigen::VectorXd::Zero(m);
    std::vector<std::string> renamed;
    (void)calibration_result_in_imu_axes(lower, T, renamed);
    REQUIRE(renamed.size() == lower.layout.names().size());
    // b's dC(1,0) (y-x) is the IMU's dC(0,1); b's dC(2,0) is the IMU's dC(2,1).
    CHECK(std::find(renamed.begin(), renamed.end(), "gyro.installation[0][1]") != renamed.end());
    CHECK(std::find(renamed.begin(), renamed.end(), "gyro.installation[2][1]") != renamed.end());
    CHECK(std::find(renamed.begin(), renamed.end(), "gyro.installation[1][0]") == renamed.end());
    // Axes kept in order (signs only): the same names.
    (void)calibration_result_in_imu_axes(lower, Vector3(1, -1, -1).asDiagonal().toDenseMatrix(), renamed);
    CHECK(renamed == lower.layout.names());
  }
}
