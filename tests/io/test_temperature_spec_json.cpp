// The IMU spec's "temperature" member (docs/simulator.md "Temperature") and the simulator's
// profile: units, the profile between and beyond its points, and bad input named by its JSON path.
#include <catch2/catch.hpp>

#include "imu_spec_checks.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using namespace sinscal::io;
using sinscal::test::imu_spec_error_of;
using sinscal::test::near;

TEST_CASE("IMU spec: a temperature profile and coefficients per degC", "[imu_spec][temperature]") {
  const nlohmann::json doc = nlohmann::json::parse(R"J({
    "temperature": {"profile": [[0, 10], ["10 min", 40], [900, 40]], "reference_c": 20,
                    "gyro": {"bias_per_degc": "0.002 deg/h", "scale_factor_error_per_degc": ["0.3 ppm", 0, "-1 ppm"]},
                    "accelerometer": {"bias_per_degc": ["0.5 ug", "-0.4 ug", 0]}}})J");
  const ImuSpec spec = read_imu_spec(JsonView(doc, "imu.json"));
  const TemperatureSpec& t = spec.temperature;
  REQUIRE(t.profile.size() == 3);
  CHECK(t.profile[1][0] == 600.0);
  CHECK(t.reference_c == 20.0);
  CHECK(near(t.gyro_bias_per_degc.y(), 0.002 * units::kDegPerHour));
  CHECK(near(t.gyro_scale_factor_per_degc.z(), -1e-6));
  CHECK(near(t.accel_bias_per_degc.x(), 0.5 * units::kMicroG));
  CHECK(t.accel_scale_factor_per_degc == Vector3::Zero());
  // Linear between the points, held beyond the ends.
  CHECK(temperature_at(t, -5.0) == 10.0);
  CHECK(temperature_at(t, 300.0) == Approx(25.0).epsilon(1e-15));
  CHECK(temperature_at(t, 700.0) == 40.0);
  CHECK(temperature_at(t, 2000.0) == 40.0);
  // The errors at T: the truth at T0 plus the coefficients times T - T0.
  ImuParameters truth;
  truth.gyro.bias = Vector3::Constant(1e-7);
  const ImuParameters at = parameters_at_temperature(truth, t, 30.0);
  CHECK(at.gyro.bias.y() == Approx(1e-7 + 10.0 * 0.002 * units::kDegPerHour).epsilon(1e-15));
  CHECK(at.gyro.scale_factor_error.z() == Approx(-1e-5).epsilon(1e-12));
}

TEST_CASE("IMU spec: bad temperature members are named", "[imu_spec][temperature]") {
  CHECK_THAT(imu_spec_error_of(R"({"temperature": {"profile": [[0, 10], [0, 20]]}})"),
             Catch::Contains("imu.json: temperature.profile[1][0]") && Catch::Contains("increase"));
  CHECK_THAT(imu_spec_error_of(R"({"temperature": {"profile": [[0, 300]]}})"),
             Catch::Contains("temperature.profile[0][1]") && Catch::Contains("degC"));
  CHECK_THAT(imu_spec_error_of(R"({"temperature": {"profile": []}})"), Catch::Contains("temperature.profile"));
  CHECK_THAT(imu_spec_error_of(R"({"temperature": {"profile": [[0, 10]], "gyro": {"bias": 1}}})"),
             Catch::Contains("temperature.gyro") && Catch::Contains("bias"));
  CHECK_THAT(imu_spec_error_of(R"({"temperature": {"profile": [[0, 10]]}, "time_offset": "1 ms"})"),
             Catch::Contains("temperature profile does not combine"));
}
