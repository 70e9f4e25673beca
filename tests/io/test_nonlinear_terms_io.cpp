// The optional model terms in the files and on the command line (docs/formats.md "Optional model
// terms"): their units, the IMU spec fields, the SI real_data_terms members (written only when not
// zero), and the --terms names ("all" as before, "nonlinear" for the four).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "imu_spec_checks.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/term_names.hpp"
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

TEST_CASE("optional model terms: units", "[nonlinear][units]") {
  CHECK(near(parse_quantity("0.5 ppm/(deg/s)", Dimension::rate_scale_factor), 0.5e-6 / kDeg));
  CHECK(near(parse_quantity("20 ug/g^3", Dimension::cubic_scale_factor), 20e-6 / (kG * kG)));
  CHECK(parse_quantity("3 s^4/m^2", Dimension::cubic_scale_factor) == 3.0);
  CHECK_THROWS_WITH(parse_quantity("1 ug/g^2", Dimension::cubic_scale_factor), Catch::Contains("ug/g^3"));
}

TEST_CASE("optional model terms: IMU spec fields and their errors", "[nonlinear][imu_spec]") {
  const nlohmann::json doc = nlohmann::json::parse(R"J({
    "gyro": {"scale_factor_asymmetry": ["30 ppm", "-20 ppm", 0],
             "rate_scale_factor": ["0.5 ppm/(deg/s)", 0, 0]},
    "accelerometer": {"cubic_scale_factor": ["10 ug/g^3", 0, 0],
                      "cross_coupling": [[0, "20 ug/g^2", 0], [0, 0, 0], ["-5 ug/g^2", 0, 0]]} })J");
  const ImuSpec spec = read_imu_spec(JsonView(doc, "imu.json"));
  CHECK(near(spec.extra.gyro_scale_factor_asymmetry(0), 30e-6));
  CHECK(near(spec.extra.gyro_scale_factor_asymmetry(1), -20e-6));
  CHECK(near(spec.extra.gyro_rate_scale_factor(0), 0.5e-6 / kDeg));
  CHECK(near(spec.extra.accel_cubic_scale_factor(0), 10e-6 / (kG * kG)));
  CHECK(near(spec.extra.accel_cross_coupling(0, 1), 20e-6 / kG));
  CHECK(near(spec.extra.accel_cross_coupling(2, 0), -5e-6 / kG));
  CHECK(spec.extra.any());
  CHECK(has_gyro_nonlinearity(spec.extra));
  CHECK_THAT(imu_spec_error_of(R"({"accelerometer": {"cross_coupling": [["1 ug/g^2", 0, 0], [0, 0, 0], [0, 0, 0]]}})"),
             Catch::Contains("accelerometer.cross_coupling[0][0]") && Catch::Contains("expected 0 on the diagonal"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"rate_scale_factor": ["1 ppm", 0, 0]}})"),
             Catch::Contains("gyro.rate_scale_factor[0]") && Catch::Contains("rate-dependent scale factor"));
  CHECK_THAT(imu_spec_error_of(R"({"gyro": {"cubic_scale_factor": [0, 0, 0]}})"), Catch::Contains("gyro.cubic_scale_factor: unknown member"));
}

TEST_CASE("optional model terms: the SI members round-trip and are absent when zero", "[nonlinear][params]") {
  // Zero: the object has exactly the members it had before these terms.
  const nlohmann::json zero = imu_extra_to_json(ImuExtraErrors{});
  CHECK(zero.size() == 4);
  CHECK_FALSE(zero.contains("gyro.scale_factor_asymmetry"));
  ImuExtraErrors e;
  e.gyro_scale_factor_asymmetry = Vector3(3e-5, -2e-5, 1e-5);
  e.gyro_rate_scale_factor = Vector3(1e-5, 2e-5, -3e-5);
  e.accel_cubic_scale_factor = Vector3(1e-7, 0, -2e-7);
  e.accel_cross_coupling << 0, 1e-6, 2e-6, 3e-6, 0, 4e-6, 5e-6, 6e-6, 0;
  const nlohmann::json j = imu_extra_to_json(e);
  CHECK(j.size() == 8);
  CHECK(j["accelerometer.cross_coupling"][1][2] == 4e-6);  // row i = accelerometer i
  const ImuExtraErrors back = read_imu_extra(JsonView(j, "t.json"));
  CHECK(back.gyro_scale_factor_asymmetry == e.gyro_scale_factor_asymmetry);
  CHECK(back.gyro_rate_scale_factor == e.gyro_rate_scale_factor);
  CHECK(back.accel_cubic_scale_factor == e.accel_cubic_scale_factor);
  CHECK(back.accel_cross_coupling == e.accel_cross_coupling);
  nlohmann::json bad = j;
  bad["accelerometer.cross_coupling"][1][1] = 1e-6;
  CHECK_THROWS_WITH(read_imu_extra(JsonView(bad, "t.json")),
                    Catch::Contains("t.json: accelerometer.cross_coupling[1][1]") && Catch::Contains("diagonal"));
  bad = j;
  bad["gyro.rate_scale_factor"] = {1.0, 2.0};
  CHECK_THROWS_WITH(read_imu_extra(JsonView(bad, "t.json")), Catch::Contains("gyro.rate_scale_factor") && Catch::Contains("3 numbers"));
}

TEST_CASE("optional model terms: --terms names, all as before them", "[nonlinear][terms]") {
  const ImuExtraTerms all = parse_imu_extra_terms("all");
  CHECK(to_string(all) == "size-effect,quadratic-scale-factor,g-sensitivity,time-offset");
  CHECK_FALSE(all.scale_factor_asymmetry);
  CHECK_FALSE(all.cross_coupling);
  const ImuExtraTerms nonlinear = parse_imu_extra_terms("nonlinear");
  CHECK(to_string(nonlinear) == "scale-factor-asymmetry,rate-scale-factor,cubic-scale-factor,cross-coupling");
  CHECK_FALSE(nonlinear.size_effect);
  const ImuExtraTerms mixed = parse_imu_extra_terms("time-offset,cross-coupling,rate-scale-factor");
  CHECK(to_string(mixed) == "time-offset,rate-scale-factor,cross-coupling");
  // The list form reads back as the same terms.
  CHECK(to_string(parse_imu_extra_terms(to_string(mixed))) == to_string(mixed));
  CHECK_THROWS_WITH(parse_imu_extra_terms("asymmetry"), Catch::Contains("'asymmetry'") && Catch::Contains("scale-factor-asymmetry"));
}
