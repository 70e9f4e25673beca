// Engineering units for human-readable output (docs/formats.md section 1: SI inside, engineering
// units only in what people read): deg/h for gyro biases, ug for accelerometer biases, ppm for scale
// factors, arcsec for angles, mm/s for velocity errors; the real-data terms in mm, ug/g^2, deg/h/g
// and ms. Used by the command line's tables and the report.
#pragma once

#include <string>

#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::io {

struct EngineeringUnit {
  std::string name;    // e.g. "deg/h"
  double si_per_unit;  // SI value of one unit
};

/// The unit a state of that quantity is shown in.
inline EngineeringUnit engineering_unit(Quantity quantity) {
  switch (quantity) {
    case Quantity::attitude:
    case Quantity::installation: return {"arcsec", units::kArcsec};
    case Quantity::velocity: return {"mm/s", 1e-3};
    case Quantity::gyro_bias: return {"deg/h", units::kDegPerHour};
    case Quantity::accelerometer_bias: return {"ug", units::kMicroG};
    case Quantity::scale_factor: return {"ppm", units::kPpm};
    case Quantity::lever_arm: return {"mm", 1e-3};
    case Quantity::quadratic_scale_factor: return {"ug/g^2", units::kMicroG / (units::kStandardGravity * units::kStandardGravity)};
    case Quantity::g_sensitivity: return {"deg/h/g", units::kDegPerHour / units::kStandardGravity};
    case Quantity::time_offset: return {"ms", 1e-3};
    case Quantity::rate_scale_factor: return {"ppm/(deg/s)", units::kPpm / units::kDeg};
    case Quantity::cubic_scale_factor: return {"ug/g^3", units::kMicroG / (units::kStandardGravity * units::kStandardGravity * units::kStandardGravity)};
    case Quantity::gyro_bias_per_degc: return {"deg/h/degC", units::kDegPerHour};
    case Quantity::accelerometer_bias_per_degc: return {"ug/degC", units::kMicroG};
    case Quantity::scale_factor_per_degc: return {"ppm/degC", units::kPpm};
  }
  return {"arcsec", units::kArcsec};  // not reached: every quantity is listed
}

}  // namespace sinscal::io
