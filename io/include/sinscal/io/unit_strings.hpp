// Quantities with written-out engineering units in input files, converted to SI at the edge
// (docs/formats.md section 1). A quantity is a JSON number (already SI) or a string "VALUE UNIT" such as
// "0.01 deg/h", "50 ug", "10 ppm", "10 arcsec", "0.001 deg/sqrt(h)", "5 ug/sqrt(Hz)", "300 s".
// A string without a unit ("1e-5") is SI too. The unit must belong to the required dimension;
// the accepted units of each dimension are listed by units_of() and in docs/simulator.md.
// Units are case-sensitive and written without spaces inside ("deg/h", not "deg / h").
#pragma once

#include <string>
#include <vector>

#include "sinscal/io/json_view.hpp"

#include "sinscal/mechanization/units.hpp"

namespace sinscal::io {

enum class Dimension {
  angular_rate,          // rad/s
  acceleration,          // m/s^2
  dimensionless,         // -
  angle,                 // rad
  angle_random_walk,     // rad/sqrt(s)
  velocity_random_walk,  // m/s/sqrt(s) = m/s^2/sqrt(Hz)
  time,                  // s
  length,                // m (lever arms)
  quadratic_scale_factor,  // 1/(m/s^2) = s^2/m (accelerometer second-order scale factor)
  g_sensitivity,         // rad/s per m/s^2 = rad s/m (gyro g-sensitivity)
  velocity,              // m/s (velocity increments, accelerometer pulse weights)
  rate_scale_factor,     // 1/(rad/s) = s/rad (gyro rate-dependent scale factor)
  cubic_scale_factor,    // 1/(m/s^2)^2 = s^4/m^2 (accelerometer cubic term)
};

/// Standard gravity used by the units g, mg, ug (CGPM 1901): 9.80665 m/s^2.
using sinscal::units::kStandardGravity;

/// SI value = value * multiplier / divisor (an exact power-of-ten divisor keeps "20 ppm" = 2e-05
/// exactly, where multiplying by 1e-6 would give 1.9999999999999998e-05).
struct UnitDefinition {
  const char* name;          // as written in a file, e.g. "deg/h"
  double multiplier = 1.0;   // [SI unit per unit] before the division
  double divisor = 1.0;      // power of ten
};

/// "an angular rate", "an acceleration", ...
std::string dimension_description(Dimension dimension);
/// The accepted units of a dimension, SI unit first.
const std::vector<UnitDefinition>& units_of(Dimension dimension);

/// Parses "VALUE [UNIT]" into SI. Throws std::invalid_argument with the message used in file
/// errors, e.g. `cannot parse "0.01 deg/hr": unknown unit "deg/hr" (expected an angular rate:
/// rad/s, deg/s, deg/h, ...)`.
double parse_quantity(const std::string& text, Dimension dimension);

/// A quantity from a JSON number (SI) or string; errors name the file and JSON path.
double read_quantity(const JsonView& value, Dimension dimension);
/// A non-negative quantity (sigmas, noise densities, times).
double read_non_negative_quantity(const JsonView& value, Dimension dimension);

}  // namespace sinscal::io
