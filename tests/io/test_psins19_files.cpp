// The shipped PSINS demo files (data/sequences/psins19.json, data/imus/psins_demo.json) hold the
// scenario the filter tests build in code (tests/filter/psins19_scenario.hpp).
#include <catch2/catch.hpp>

#include "../filter/psins19_scenario.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/sequence_json.hpp"

using namespace sinscal;

namespace {
const std::string kRoot = SINSCAL_SOURCE_DIR;
// The files give degrees, arcsec, ppm, ug and cm in decimal: the conversions to SI differ from
// the code's products by a few ulps.
constexpr double kUnitConversionRoundOff = 1e-14;  // relative
}  // namespace

TEST_CASE("data/sequences/psins19.json is PSINS's 19-position demo as built in the tests", "[psins]") {
  const TurntableSequence file = io::load_sequence(kRoot + "/data/sequences/psins19.json");
  const TurntableSequence code = test::psins19_sequence();
  CHECK(file.site.latitude == Approx(code.site.latitude).epsilon(kUnitConversionRoundOff));
  CHECK(file.rate_hz == code.rate_hz);
  CHECK(file.q_n_b0.coeffs() == code.q_n_b0.coeffs());
  REQUIRE(file.steps.size() == code.steps.size());
  for (std::size_t k = 0; k < file.steps.size(); ++k) {
    INFO("step " << k);
    const TurntableStep& f = file.steps[k];
    const TurntableStep& c = code.steps[k];
    CHECK(f.kind == c.kind);
    CHECK(f.duration == c.duration);
    CHECK(f.axis == c.axis);
    CHECK(f.frame == c.frame);
    CHECK(f.angle == Approx(c.angle).epsilon(kUnitConversionRoundOff));
    CHECK(f.rate == Approx(c.rate).epsilon(kUnitConversionRoundOff));
    CHECK(f.accel.has_value() == c.accel.has_value());
    if (f.accel && c.accel) CHECK(*f.accel == Approx(*c.accel).epsilon(kUnitConversionRoundOff));
  }
  // PSINS's timing: 982 s (70 + 18 x 9 + 70 + 17 x 40 + ... s of attrottt's segments).
  CHECK(TurntableTrajectory(file).duration() == Approx(982.0));
}

TEST_CASE("data/imus/psins_demo.json holds PSINS imuclbt's default terms as built in the tests", "[psins]") {
  const ImuSpec file = io::load_imu_spec(kRoot + "/data/imus/psins_demo.json");
  const ImuSpec code = test::psins_demo_spec();
  const auto same = [](const auto& a, const auto& b) {
    return (a - b).cwiseAbs().maxCoeff() <= kUnitConversionRoundOff * std::max(1e-300, b.cwiseAbs().maxCoeff());
  };
  CHECK(same(file.gyro.fixed.bias, code.gyro.fixed.bias));
  CHECK(same(file.gyro.fixed.scale_factor_error, code.gyro.fixed.scale_factor_error));
  CHECK(same(file.gyro.fixed.installation, code.gyro.fixed.installation));
  CHECK(same(file.accelerometer.fixed.bias, code.accelerometer.fixed.bias));
  CHECK(same(file.accelerometer.fixed.scale_factor_error, code.accelerometer.fixed.scale_factor_error));
  CHECK(same(file.accelerometer.fixed.installation, code.accelerometer.fixed.installation));
  CHECK(same(file.extra.accel_lever_arm, code.extra.accel_lever_arm));
  CHECK(same(file.extra.accel_quadratic_scale_factor, code.extra.accel_quadratic_scale_factor));
  CHECK(file.extra.time_offset == Approx(code.extra.time_offset).epsilon(kUnitConversionRoundOff));
  CHECK(file.gyro.sigma.bias.isZero());
  CHECK(file.gyro_noise.white_noise_density == 0.0);
  CHECK(file.accelerometer_noise.white_noise_density == 0.0);
}
