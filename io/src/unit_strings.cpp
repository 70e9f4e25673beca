#include "sinscal/io/unit_strings.hpp"
#include "sinscal/mechanization/units.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <system_error>

namespace sinscal::io {

namespace {

using sinscal::units::kDeg;
using sinscal::units::kPi;
constexpr double kHour = 3600.0;
constexpr double kSqrtHour = 60.0;  // sqrt(3600 s)

const std::vector<UnitDefinition> kAngularRate = {{"rad/s", 1.0, 1.0},    {"mrad/s", 1.0, 1e3},
                                                  {"urad/s", 1.0, 1e6},   {"deg/s", kDeg, 1.0},
                                                  {"deg/h", kDeg, kHour}, {"rad/h", 1.0, kHour}};
const std::vector<UnitDefinition> kAcceleration = {
    {"m/s^2", 1.0, 1.0}, {"g", kStandardGravity, 1.0}, {"mg", kStandardGravity, 1e3}, {"ug", kStandardGravity, 1e6}};
const std::vector<UnitDefinition> kDimensionless = {{"", 1.0, 1.0}, {"ppm", 1.0, 1e6}, {"ppb", 1.0, 1e9}, {"%", 1.0, 1e2}};
const std::vector<UnitDefinition> kAngle = {{"rad", 1.0, 1.0},    {"mrad", 1.0, 1e3},      {"urad", 1.0, 1e6},
                                            {"deg", kDeg, 1.0},   {"arcmin", kDeg, 60.0}, {"arcsec", kDeg, 3600.0}};
const std::vector<UnitDefinition> kAngleRandomWalk = {{"rad/sqrt(s)", 1.0, 1.0},
                                                      {"rad/s/sqrt(Hz)", 1.0, 1.0},
                                                      {"deg/sqrt(h)", kDeg, kSqrtHour},
                                                      {"deg/sqrt(s)", kDeg, 1.0},
                                                      {"deg/h/sqrt(Hz)", kDeg, kHour}};
const std::vector<UnitDefinition> kVelocityRandomWalk = {{"m/s/sqrt(s)", 1.0, 1.0},
                                                         {"m/s^2/sqrt(Hz)", 1.0, 1.0},
                                                         {"m/s/sqrt(h)", 1.0, kSqrtHour},
                                                         {"g/sqrt(Hz)", kStandardGravity, 1.0},
                                                         {"mg/sqrt(Hz)", kStandardGravity, 1e3},
                                                         {"ug/sqrt(Hz)", kStandardGravity, 1e6}};
const std::vector<UnitDefinition> kLength = {{"m", 1.0, 1.0}, {"cm", 1.0, 1e2}, {"mm", 1.0, 1e3}};
// 1 ug/g^2 = 1e-6 g / g^2 = 1e-6 / 9.80665 per m/s^2.
const std::vector<UnitDefinition> kQuadraticScaleFactor = {
    {"s^2/m", 1.0, 1.0}, {"ug/g^2", 1.0 / kStandardGravity, 1e6}, {"ppm/g", 1.0 / kStandardGravity, 1e6}};
// 1 deg/h/g = (pi / 180 / 3600 rad/s) / 9.80665 m/s^2.
const std::vector<UnitDefinition> kGSensitivity = {{"rad/s/(m/s^2)", 1.0, 1.0},
                                                   {"deg/h/g", kDeg / kStandardGravity, kHour},
                                                   {"deg/s/g", kDeg / kStandardGravity, 1.0}};
// 1 ppm/(deg/s) = 1e-6 / (pi / 180) per rad/s; 1 ug/g^3 = 1e-6 / 9.80665^2 per (m/s^2)^2.
const std::vector<UnitDefinition> kRateScaleFactor = {{"s/rad", 1.0, 1.0}, {"ppm/(deg/s)", 1.0 / kDeg, 1e6}};
const std::vector<UnitDefinition> kCubicScaleFactor = {{"s^4/m^2", 1.0, 1.0},
                                                       {"ug/g^3", 1.0 / (kStandardGravity * kStandardGravity), 1e6}};
const std::vector<UnitDefinition> kVelocity = {{"m/s", 1.0, 1.0}, {"mm/s", 1.0, 1e3}};
const std::vector<UnitDefinition> kTime = {{"s", 1.0, 1.0}, {"ms", 1.0, 1e3}, {"min", 60.0, 1.0}, {"h", kHour, 1.0}};

std::string trim(const std::string& text) {
  const char* spaces = " \t\r\n";
  const std::size_t begin = text.find_first_not_of(spaces);
  if (begin == std::string::npos) {
    return "";
  }
  const std::size_t end = text.find_last_not_of(spaces);
  return text.substr(begin, end - begin + 1);
}

std::string unit_list(Dimension dimension) {
  std::string list;
  for (const UnitDefinition& unit : units_of(dimension)) {
    if (unit.name[0] == '\0') {
      continue;  // the bare number of a dimensionless quantity
    }
    if (!list.empty()) {
      list += ", ";
    }
    list += unit.name;
  }
  return list;
}

}  // namespace

std::string dimension_description(Dimension dimension) {
  switch (dimension) {
    case Dimension::angular_rate:
      return "an angular rate";
    case Dimension::acceleration:
      return "an acceleration";
    case Dimension::dimensionless:
      return "a dimensionless number";
    case Dimension::angle:
      return "an angle";
    case Dimension::angle_random_walk:
      return "an angle random walk";
    case Dimension::velocity_random_walk:
      return "a velocity random walk";
    case Dimension::time:
      return "a time";
    case Dimension::length:
      return "a length";
    case Dimension::quadratic_scale_factor:
      return "a quadratic scale factor";
    case Dimension::g_sensitivity:
      return "a g-sensitivity";
    case Dimension::velocity:
      return "a velocity";
    case Dimension::rate_scale_factor:
      return "a rate-dependent scale factor";
    case Dimension::cubic_scale_factor:
      return "a cubic scale factor";
  }
  return "a quantity";
}

const std::vector<UnitDefinition>& units_of(Dimension dimension) {
  switch (dimension) {
    case Dimension::angular_rate:
      return kAngularRate;
    case Dimension::acceleration:
      return kAcceleration;
    case Dimension::dimensionless:
      return kDimensionless;
    case Dimension::angle:
      return kAngle;
    case Dimension::angle_random_walk:
      return kAngleRandomWalk;
    case Dimension::velocity_random_walk:
      return kVelocityRandomWalk;
    case Dimension::time:
      return kTime;
    case Dimension::length:
      return kLength;
    case Dimension::quadratic_scale_factor:
      return kQuadraticScaleFactor;
    case Dimension::g_sensitivity:
      return kGSensitivity;
    case Dimension::velocity:
      return kVelocity;
    case Dimension::rate_scale_factor:
      return kRateScaleFactor;
    case Dimension::cubic_scale_factor:
      return kCubicScaleFactor;
  }
  return kDimensionless;
}

double parse_quantity(const std::string& text, Dimension dimension) {
  const std::string quoted = "cannot parse \"" + text + "\": ";
  const std::string body = trim(text);
  const char* begin = body.data();
  const char* end = body.data() + body.size();
  double value = 0.0;
  const std::from_chars_result result = std::from_chars(begin, end, value);
  if (result.ec != std::errc() || body.empty()) {
    throw std::invalid_argument(quoted + "expected a number optionally followed by a unit (" +
                                dimension_description(dimension) + ": " + unit_list(dimension) + ")");
  }
  if (!std::isfinite(value)) {
    throw std::invalid_argument(quoted + "expected a finite number");
  }
  const std::string unit = trim(std::string(result.ptr, end));
  for (const UnitDefinition& definition : units_of(dimension)) {
    if (unit == definition.name) {
      return value * definition.multiplier / definition.divisor;
    }
  }
  if (unit.empty()) {
    return value;  // plain numbers are SI
  }
  throw std::invalid_argument(quoted + "unknown unit \"" + unit + "\" (expected " + dimension_description(dimension) +
                              ": " + unit_list(dimension) + ")");
}

double read_quantity(const JsonView& value, Dimension dimension) {
  if (value.is_number()) {
    return value.number();
  }
  if (!value.is_string()) {
    value.fail_expected(dimension_description(dimension) + " (a number in SI units or a string such as \"" +
                        std::string("1 ") + units_of(dimension).back().name + "\")");
  }
  try {
    return parse_quantity(value.string(), dimension);
  } catch (const std::invalid_argument& e) {
    value.fail(e.what());
  }
}

double read_non_negative_quantity(const JsonView& value, Dimension dimension) {
  const double x = read_quantity(value, dimension);
  if (x < 0.0) {
    value.fail("expected a non-negative value, got " + (value.is_string() ? "\"" + value.string() + "\"" : value.raw().dump()));
  }
  return x;
}

}  // namespace sinscal::io
