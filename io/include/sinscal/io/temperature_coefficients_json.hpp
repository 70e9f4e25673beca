// The "temperature_coefficients" member of RESULT.json (calibrate --terms temperature) and of a
// simulated truth.json (docs/formats.md "calibrate: RESULT.json"):
//   {"reference_temperature_c": T0,
//    "gyro": {"bias_per_degc": [3], "scale_factor_error_per_degc": [3], (RESULT.json: "..._sigma": [3])},
//    "accelerometer": {...}}
// SI per degC; the file's parameters are then the values at T0 (filter/temperature_states.hpp).
#pragma once

#include <optional>
#include <string>

#include "sinscal/filter/temperature_states.hpp"

namespace sinscal::io {

/// A linear temperature model of the biases and scale factors: e(T) = e(T0) + c (T - T0).
struct LinearTemperatureModel {
  double reference_temperature_c = 25.0;  // T0 [degC]
  TemperatureCoefficients coefficients;   // SI per degC
};

/// The file's "temperature_coefficients", or empty without the member. Throws InputError naming the
/// file and the JSON path on a malformed member.
std::optional<LinearTemperatureModel> load_temperature_coefficients(const std::string& path);

}  // namespace sinscal::io
