// The real-data terms in the files: IMU spec fields with units, the SI
// real_data_terms object of truth.json / results (round trip), and their errors.
#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "imu_spec_checks.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/unit_strings.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using namespace sinscal::io;
using sinscal::test::imu_spec_error_of;
using sinscal::test::near;

namespace {
using sinscal::units::kDeg;
constexpr double kG = 9.80665;
}  // namespace

TEST_CASE("real-data terms: units", "[imu_extra][units]") {
  CHECK(near(parse_quantity("20 ug/g^2", Dimension::quadratic_scale_factor), 20e-6 / kG));
  CHECK(near(parse_quantity("0.1 deg/h/g", Dimension::g_sensitivity), 0.1 * kDeg / 3600.0 / kG));
  CHECK(parse_quantity("12 mm", Dimension::length) == 0.012);
  CHECK(parse_quantity("1.5 cm", Dimension::length) == 0.015);
}

TEST_CASE("real-data terms: IMU spec fields", "[imu_extra][imu_spec]") {
  const nlohmann::json doc = nlohmann::json::parse(R"J({
    "gyro": {"g_sensitivity": [["0.1 deg/h/g", 0, 0], [0, "-0.2 deg/h/g", 0], [0, 0, 1e-8]]},
    "accelerometer": {"lever_arm": {"y": ["12 mm", "-8 mm", "1 cm"], "z": [0, 0.011, "7 mm"]},
                      "quadratic_scale_factor": ["30 ug/g^2", "-20 ug/g^2", 0]},
    "time_offset": "2 ms" })J");
  const ImuSpec spec = read_imu_spec(JsonView(doc, "imu.json"));
  CHECK(near(spec.extra.gyro_g_sensitivity(0, 0), 0.1 * kDeg / 3600.0 / kG));
  CHECK(near(spec.extra.gyro_g_sensitivity(1, 1), -0.2 * kDeg / 3600.0 / kG));
  CHECK(spec.extra.gyro_g_sensitivity(2, 2) == 1e-8);
  CHECK(spec.extra.accel_lever_arm.col(0).isZero(0.0));
  CHECK(spec.extra.accel_lever_arm.col(1) == Vector3(0.012, -0.008, 0.01));
  CHECK(spec.extra.accel_lever_arm.col(2) == Vector3(0.0, 0.011, 0.007));
  CHECK(near(spec.extra.accel_quadratic_scale_factor(0), 30e-6 / kG));
  CHECK(spec.extra.time_offset == 0.002);
  // The shipped example reads and has every term.
  const ImuSpec shipped = load_imu_spec(std::string(SINSCAL_SOURCE_DIR) + "/data/imus/navigation_grade_real_data.json");
  CHECK(shipped.extra.any());
  CHECK(shipped.extra.time_offset == 0.002);
  CHECK_FALSE(load_imu_spec(std::string(SINSCAL_SOURCE_DIR) + "/data/imus/navigation_grade.json").extra.any());
}

TEST_CASE("real-data terms: spec errors name the path", "[imu_extra][imu_spec]") {
  CHECK_THAT(imu_spec_error_of(R"({"accelerometer": {"lever_arm": {"x": [0, 0, 0]}}})"), Catch::Contains("accelerometer.lever_arm.x: unknown member"));
  CHECK_THAT(imu_spec_error_of(R"({"accelerometer": {"lever_arm": {"y": ["1 deg", 0, 0]}}})"),
             Catch::Contains("accelerometer.lever_arm.y[0]") && Catch::Contains("expected a length"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"g_sensitivity": [1, 2, 3]}})"), Catch::Contains("gyro.g_sensitivity: expected a 3 x 3 array"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"lever_arm": {}}})"), Catch::Contains("gyro.lever_arm: unknown member"));
  CHECK_THAT(imu_spec_error_of(R"({"time_offset": "2 ug"})"), Catch::Contains("time_offset: cannot parse"));
}

TEST_CASE("real-data terms: the SI object round-trips", "[imu_extra][params]") {
  ImuExtraErrors e;
  e.accel_lever_arm.col(1) = Vector3(0.012, -0.008, 0.01);
  e.accel_lever_arm.col(2) = Vector3(-0.009, 0.011, 0.007);
  e.accel_quadratic_scale_factor = Vector3(3e-6, -2e-6, 2.5e-6);
  e.gyro_g_sensitivity << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  e.gyro_g_sensitivity *= 1e-8;
  e.time_offset = -1.5e-3;
  const nlohmann::json j = imu_extra_to_json(e);
  CHECK(j["accelerometer.lever_arm"][2][1] == 0.011);  // row i = accelerometer i
  CHECK(j["accelerometer.lever_arm"][0] == nlohmann::json::array({0.0, 0.0, 0.0}));
  const ImuExtraErrors back = read_imu_extra(JsonView(j, "t.json"));
  CHECK(back.accel_lever_arm == e.accel_lever_arm);
  CHECK(back.accel_quadratic_scale_factor == e.accel_quadratic_scale_factor);
  CHECK(back.gyro_g_sensitivity == e.gyro_g_sensitivity);
  CHECK(back.time_offset == e.time_offset);
  nlohmann::json bad = j;
  bad["accelerometer.lever_arm"][0][1] = 0.001;
  CHECK_THROWS_WITH(read_imu_extra(JsonView(bad, "t.json")), Catch::Contains("t.json: accelerometer.lever_arm[0]") &&
                                                                 Catch::Contains("x accelerometer is the origin"));
}
