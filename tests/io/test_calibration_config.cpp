// The calibration config's members read by apply_glitch_config (io/calibration_config.hpp): values
// with their units, a misspelt member and a zero range named.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "sinscal/io/calibration_config.hpp"

using namespace sinscal;

TEST_CASE("the range and glitch-detection config members", "[io][config]") {
  GlitchConfig config;
  const nlohmann::json good = nlohmann::json::parse(
      R"({"imu_range": {"gyro": "400 deg/s", "accelerometer": "20 g"},
          "glitch_detection": {"threshold_sigma": 30, "max_lever_arm_m": 0.2, "enabled": false}})");
  io::apply_glitch_config(io::JsonView(good, "cal.json"), config);
  CHECK(config.range.max_rate == Approx(400.0 * 3.14159265358979323846 / 180.0));
  CHECK(config.range.max_specific_force == Approx(20.0 * 9.80665));
  CHECK(config.spike_threshold_sigma == 30.0);
  CHECK(config.max_lever_arm == 0.2);
  CHECK_FALSE(config.enabled);
  const nlohmann::json typo = nlohmann::json::parse(R"({"imu_range": {"gyros": "400 deg/s"}})");
  CHECK_THROWS_WITH(io::apply_glitch_config(io::JsonView(typo, "cal.json"), config),
                    Catch::Contains("cal.json") && Catch::Contains("gyros"));
  const nlohmann::json zero = nlohmann::json::parse(R"({"imu_range": {"gyro": 0}})");
  CHECK_THROWS_WITH(io::apply_glitch_config(io::JsonView(zero, "cal.json"), config),
                    Catch::Contains("expected positive ranges"));
}

TEST_CASE("a config's description: a string for the reader, anything else named", "[io][config]") {
  CalibrationConfig config;
  const nlohmann::json described = nlohmann::json::parse(
      R"({"description": "MEMS IMU, hand session", "prior": {"attitude": "2 deg"}})");
  io::apply_calibration_config(io::JsonView(described, "cal.json"), ".", config);
  CHECK(config.prior.attitude_sigma == Approx(2.0 * 3.14159265358979323846 / 180.0));
  const nlohmann::json number = nlohmann::json::parse(R"({"description": 3})");
  CHECK_THROWS_WITH(io::apply_calibration_config(io::JsonView(number, "cal.json"), ".", config),
                    Catch::Contains("cal.json") && Catch::Contains("description") && Catch::Contains("a string"));
}
