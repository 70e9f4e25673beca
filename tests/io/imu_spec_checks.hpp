// Shared by the IMU spec reader tests (test_imu_spec_json.cpp, test_imu_extra_json.cpp).
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/json_view.hpp"

namespace sinscal::test {

// Unit conversions are one multiplication and one division (a few ulp).
inline constexpr double kConversionRelative = 1e-15;

inline bool near(double a, double b) { return std::abs(a - b) <= kConversionRelative * std::abs(b); }

/// The message read_imu_spec gives for this JSON text as "imu.json", or "no error".
inline std::string imu_spec_error_of(const std::string& text) {
  const nlohmann::json doc = nlohmann::json::parse(text);
  try {
    io::read_imu_spec(io::JsonView(doc, "imu.json"));
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace sinscal::test
