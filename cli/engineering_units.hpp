// Engineering units for human-readable output (docs/formats.md section 1: SI inside, engineering units only
// in what people read): deg/h for gyro biases, ug for accelerometer biases, ppm for scale
// factors, arcsec for angles, mm/s for velocity errors; the real-data terms in mm, ug/g^2,
// deg/h/g and ms.
#pragma once

#include <string>

#include "sinscal/filter/state_layout.hpp"
#include "sinscal/io/engineering_units.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::cli {

using units::kArcsec;
using units::kDegPerHour;
using units::kDegPerSqrtHour;
using units::kMicroG;
using units::kPi;
using units::kPpm;
using units::kStandardGravity;  // g of ug/g^2, deg/h/g

using io::EngineeringUnit;
using io::engineering_unit;

}  // namespace sinscal::cli
