#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "imu_spec_checks.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using namespace sinscal::io;
using sinscal::test::imu_spec_error_of;
using sinscal::test::near;

namespace {
using sinscal::units::kDeg;
using sinscal::units::kArcsec;
}  // namespace

TEST_CASE("IMU spec: fixed values, draws, noise, units", "[imu_spec]") {
  const nlohmann::json doc = nlohmann::json::parse(R"J({
    "description": "test",
    "gyro": {"bias": ["0.01 deg/h", -1e-8, "0 deg/h"], "scale_factor_error": "10 ppm",
             "installation": [[0, "10 arcsec", 0], [0, 0, "-5 arcsec"], ["1 arcmin", 0, 0]],
             "angle_random_walk": "0.001 deg/sqrt(h)",
             "bias_instability": {"sigma": "0.003 deg/h", "correlation_time": "5 min"}},
    "accelerometer": {"bias": {"sigma": "50 ug"}, "scale_factor_error": {"value": ["1 ppm", 0, 0], "sigma": ["2 ppm", "3 ppm", 0]},
                      "installation": {"sigma": "20 arcsec"}, "velocity_random_walk": "5 ug/sqrt(Hz)"},
    "reference_attitude_noise": "2 arcsec", "reference_decimation": 2 })J");
  const ImuSpec spec = read_imu_spec(JsonView(doc, "imu.json"));
  CHECK(near(spec.gyro.fixed.bias.x(), 0.01 * kDeg / 3600));
  CHECK(spec.gyro.fixed.bias.y() == -1e-8);
  CHECK(spec.gyro.fixed.scale_factor_error == Vector3::Constant(1e-5));
  CHECK(near(spec.gyro.fixed.installation(0, 1), 10 * kArcsec));
  CHECK(near(spec.gyro.fixed.installation(2, 0), 60 * kArcsec));
  CHECK(spec.gyro.sigma.bias == Vector3::Zero());
  CHECK(near(spec.gyro_noise.white_noise_density, 0.001 * kDeg / 60));
  CHECK(near(spec.gyro_noise.bias_instability, 0.003 * kDeg / 3600));
  CHECK(spec.gyro_noise.bias_correlation_time == 300.0);
  CHECK(near(spec.accelerometer.sigma.bias.z(), 50e-6 * 9.80665));
  CHECK(spec.accelerometer.fixed.bias == Vector3::Zero());
  CHECK(spec.accelerometer.fixed.scale_factor_error.x() == 1e-6);
  CHECK(spec.accelerometer.sigma.scale_factor_error.y() == 3e-6);
  CHECK(near(spec.accelerometer.sigma.installation(1, 0), 20 * kArcsec));
  CHECK(spec.accelerometer.sigma.installation(1, 1) == 0.0);
  CHECK(near(spec.accelerometer_noise.white_noise_density, 5e-6 * 9.80665));
  CHECK(near(spec.reference_attitude_noise, 2 * kArcsec));
  CHECK(spec.reference_decimation == 2);
  // Everything optional: an empty spec is a perfect IMU.
  CHECK(imu_spec_error_of("{}") == "no error");
}

TEST_CASE("IMU spec errors name the path and the expected dimension", "[imu_spec]") {
  CHECK(imu_spec_error_of(R"({"gyro": {"bias": "0.01 deg/hr"}})") ==
        "imu.json: gyro.bias: cannot parse \"0.01 deg/hr\": unknown unit \"deg/hr\" (expected an angular rate: rad/s, "
        "mrad/s, urad/s, deg/s, deg/h, rad/h)");
  CHECK_THAT(imu_spec_error_of(R"({"accelerometer": {"bias": ["1 deg/h", 0, 0]}})"),
             Catch::Contains("accelerometer.bias[0]: cannot parse \"1 deg/h\"") && Catch::Contains("expected an acceleration"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"bias": [1, 2]}})"), Catch::Contains("gyro.bias: expected an array of 3 values"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"installation": [[1e-5, 0, 0], [0, 0, 0], [0, 0, 0]]}})"),
             Catch::Contains("gyro.installation[0][0]: expected 0 on the diagonal"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"installation": "10 arcsec"}})"), Catch::Contains("gyro.installation: expected a 3x3 array"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"bias": {"sigma": "-1 deg/h"}}})"), Catch::Contains("gyro.bias.sigma: expected a non-negative value"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"bias": {"value": 1}}})"), Catch::Contains("gyro.bias.sigma: missing required member"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"bias": {"sigma": 1, "mean": 0}}})"), Catch::Contains("gyro.bias.mean: unknown member"));
  CHECK_THAT(imu_spec_error_of(R"J({"gyro": {"velocity_random_walk": "5 ug/sqrt(Hz)"}})J"),
             Catch::Contains("gyro.velocity_random_walk: unknown member"));
  CHECK_THAT(imu_spec_error_of(R"J({"gyro": {"angle_random_walk": "5 ug/sqrt(Hz)"}})J"),
             Catch::Contains("expected an angle random walk: rad/sqrt(s)"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"bias_instability": {"sigma": "0.01 deg/h", "correlation_time": 0}}})"),
             Catch::Contains("gyro.bias_instability.correlation_time: expected a positive correlation time"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"bias_instability": {"sigma": "0.01 deg/h"}}})"),
             Catch::Contains("gyro.bias_instability.correlation_time: missing required member"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"scale_factor_error": -1}})"), Catch::Contains("gyro.scale_factor_error: expected scale-factor errors above -1"));
  CHECK_THAT(imu_spec_error_of(R"({"reference_attitude_noise": "2 ppm"})"), Catch::Contains("reference_attitude_noise: cannot parse"));
  CHECK_THAT(imu_spec_error_of(R"({"reference_decimation": 0})"), Catch::Contains("reference_decimation: expected a whole number >= 1"));
  CHECK_THAT(imu_spec_error_of(R"({"reference_decimation": 1.5})"), Catch::Contains("reference_decimation: expected a non-negative whole number, got 1.5"));
  CHECK_THAT(imu_spec_error_of(R"({"gyros": {}})"), Catch::Contains("imu.json: gyros: unknown member"));
  CHECK_THAT(imu_spec_error_of(R"([1, 2])"), Catch::Contains("imu.json: (document root): expected an IMU spec object"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"bias": true}})"), Catch::Contains("gyro.bias: expected an array of 3 values"));
}

TEST_CASE("the shipped IMU specs read and have the documented magnitudes", "[imu_spec]") {
  const std::string root = std::string(SINSCAL_SOURCE_DIR) + "/data/imus/";
  const ImuSpec navigation = load_imu_spec(root + "navigation_grade.json");
  CHECK(navigation.gyro.fixed.bias.cwiseAbs().maxCoeff() < 0.02 * kDeg / 3600);
  CHECK(near(navigation.gyro_noise.white_noise_density, 0.001 * kDeg / 60));
  CHECK(near(navigation.accelerometer_noise.white_noise_density, 5e-6 * 9.80665));
  CHECK(navigation.gyro_noise.bias_instability == 0.0);  // only the SPEC model terms
  CHECK(near(navigation.reference_attitude_noise, 2 * kArcsec));
  CHECK(navigation.gyro.fixed.installation.cwiseAbs().maxCoeff() < 60 * kArcsec);
  const ImuSpec tactical = load_imu_spec(root + "tactical_grade.json");
  CHECK(near(tactical.gyro.sigma.bias.x(), kDeg / 3600));
  CHECK(near(tactical.accelerometer.sigma.bias.x(), 1e-3 * 9.80665));
  CHECK(tactical.gyro.sigma.installation(0, 1) == 1e-2);
}
