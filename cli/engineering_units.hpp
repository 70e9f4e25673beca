// Engineering units for human-readable output (SPEC section 1: SI inside, engineering units only
// in what people read): deg/h for gyro biases, ug for accelerometer biases, ppm for scale
// factors, arcsec for angles, mm/s for velocity errors; the real-data terms in mm, ug/g^2,
// deg/h/g and ms.
#pragma once

#include <string>

#include "sinscal/mechanization/units.hpp"

namespace sinscal::cli {

using units::kArcsec;
using units::kDegPerHour;
using units::kDegPerSqrtHour;
using units::kMicroG;
using units::kPi;
using units::kPpm;
using units::kStandardGravity;  // g of ug/g^2, deg/h/g

struct EngineeringUnit {
  std::string name;    // e.g. "deg/h"
  double si_per_unit;  // SI value of one unit
};

/// The unit a state (SPEC section 6 name) is shown in.
inline EngineeringUnit engineering_unit(const std::string& state_name) {
  const bool gyro = state_name.rfind("gyro.", 0) == 0;
  // Real-data terms (issue 9): lever arms in mm, ug/g^2, deg/h/g, ms.
  if (state_name.find("lever_arm") != std::string::npos) return {"mm", 1e-3};
  if (state_name.find("quadratic_scale_factor") != std::string::npos) return {"ug/g^2", kMicroG / (kStandardGravity * kStandardGravity)};
  if (state_name.find("g_sensitivity") != std::string::npos) return {"deg/h/g", kDegPerHour / kStandardGravity};
  if (state_name.rfind("time_offset", 0) == 0) return {"ms", 1e-3};
  if (state_name.find(".bias") != std::string::npos) {
    return gyro ? EngineeringUnit{"deg/h", kDegPerHour} : EngineeringUnit{"ug", kMicroG};
  }
  if (state_name.find("scale_factor") != std::string::npos) return {"ppm", kPpm};
  if (state_name.rfind("velocity_error", 0) == 0) return {"mm/s", 1e-3};
  return {"arcsec", kArcsec};  // installation, misalignment, attitude
}

}  // namespace sinscal::cli
