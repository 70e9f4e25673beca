#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/unit_strings.hpp"

using namespace sinscal;
using namespace sinscal::io;

namespace {
constexpr double kPi = 3.14159265358979323846;
// Unit conversions are one multiplication and one division: within 2 ulp of the exact value.
constexpr double kRelative = 4e-16;

std::string message_of(const std::string& text, Dimension dimension) {
  try {
    parse_quantity(text, dimension);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("engineering units convert to SI", "[units]") {
  const auto near = [](double a, double b) { return std::abs(a - b) <= kRelative * std::abs(b); };
  CHECK(near(parse_quantity("0.01 deg/h", Dimension::angular_rate), 0.01 * kPi / 180 / 3600));
  CHECK(parse_quantity("1e-6 rad/s", Dimension::angular_rate) == 1e-6);
  CHECK(near(parse_quantity("1 deg/s", Dimension::angular_rate), kPi / 180));
  CHECK(near(parse_quantity("50 ug", Dimension::acceleration), 50e-6 * 9.80665));
  CHECK(near(parse_quantity("1 mg", Dimension::acceleration), 9.80665e-3));
  CHECK(parse_quantity("1 g", Dimension::acceleration) == 9.80665);
  CHECK(parse_quantity("1e-4 m/s^2", Dimension::acceleration) == 1e-4);
  CHECK(parse_quantity("10 ppm", Dimension::dimensionless) == 1e-5);  // exact: divided by 1e6
  CHECK(parse_quantity("20 ppm", Dimension::dimensionless) == 2e-5);
  CHECK(parse_quantity("1e-5", Dimension::dimensionless) == 1e-5);
  CHECK(near(parse_quantity("10 arcsec", Dimension::angle), 10 * kPi / 180 / 3600));
  CHECK(near(parse_quantity("1 arcmin", Dimension::angle), kPi / 180 / 60));
  CHECK(near(parse_quantity("0.01 deg", Dimension::angle), 0.01 * kPi / 180));
  CHECK(parse_quantity("1e-5 rad", Dimension::angle) == 1e-5);
  CHECK(near(parse_quantity("0.001 deg/sqrt(h)", Dimension::angle_random_walk), 0.001 * kPi / 180 / 60));
  CHECK(parse_quantity("1e-7 rad/sqrt(s)", Dimension::angle_random_walk) == 1e-7);
  CHECK(near(parse_quantity("5 ug/sqrt(Hz)", Dimension::velocity_random_walk), 5e-6 * 9.80665));
  CHECK(near(parse_quantity("0.06 m/s/sqrt(h)", Dimension::velocity_random_walk), 0.001));
  CHECK(parse_quantity("2e-5 m/s^2/sqrt(Hz)", Dimension::velocity_random_walk) == 2e-5);
  CHECK(parse_quantity("100 s", Dimension::time) == 100.0);
  CHECK(parse_quantity("1 h", Dimension::time) == 3600.0);
  CHECK(parse_quantity("  -3.5e-2   deg/h ", Dimension::angular_rate) < 0.0);
  CHECK(parse_quantity("2deg", Dimension::angle) == parse_quantity("2 deg", Dimension::angle));
  CHECK(parse_quantity("42", Dimension::time) == 42.0);  // plain numbers are SI
}

TEST_CASE("unit errors say what was expected", "[units]") {
  CHECK(message_of("0.01 deg/hr", Dimension::angular_rate) ==
        "cannot parse \"0.01 deg/hr\": unknown unit \"deg/hr\" (expected an angular rate: rad/s, mrad/s, urad/s, "
        "deg/s, deg/h, rad/h)");
  CHECK_THAT(message_of("50 ug", Dimension::angular_rate), Catch::Contains("unknown unit \"ug\"") &&
                                                               Catch::Contains("expected an angular rate"));
  CHECK_THAT(message_of("10 ppm", Dimension::angle), Catch::Contains("expected an angle: rad"));
  CHECK_THAT(message_of("fast", Dimension::angular_rate), Catch::Contains("expected a number"));
  CHECK_THAT(message_of("", Dimension::time), Catch::Contains("expected a number"));
  CHECK_THAT(message_of("inf deg/h", Dimension::angular_rate), Catch::Contains("finite"));
  CHECK_THAT(message_of("nan", Dimension::dimensionless), Catch::Contains("finite"));
  CHECK_THAT(message_of("1 deg / h", Dimension::angular_rate), Catch::Contains("unknown unit \"deg / h\""));
}

TEST_CASE("quantities in JSON name the file and path", "[units]") {
  const nlohmann::json doc = nlohmann::json::parse(R"J({"gyro": {"bias": "0.01 deg/hr", "ok": "1 deg/h",
      "n": 1e-7, "bad": true, "neg": "-1 deg/sqrt(h)"}})J");
  const JsonView gyro = JsonView(doc, "imu.json").at("gyro");
  CHECK_THROWS_WITH(read_quantity(gyro.at("bias"), Dimension::angular_rate),
                    "imu.json: gyro.bias: cannot parse \"0.01 deg/hr\": unknown unit \"deg/hr\" (expected an angular "
                    "rate: rad/s, mrad/s, urad/s, deg/s, deg/h, rad/h)");
  CHECK(read_quantity(gyro.at("n"), Dimension::angular_rate) == 1e-7);
  CHECK(read_quantity(gyro.at("ok"), Dimension::angular_rate) > 0.0);
  CHECK_THROWS_WITH(read_quantity(gyro.at("bad"), Dimension::angular_rate),
                    Catch::StartsWith("imu.json: gyro.bad: expected an angular rate"));
  CHECK_THROWS_WITH(read_non_negative_quantity(gyro.at("neg"), Dimension::angle_random_walk),
                    Catch::Contains("gyro.neg: expected a non-negative value"));
}
