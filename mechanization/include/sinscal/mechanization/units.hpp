// Unit constants: the SI value of one unit. Pure maths code uses them for its documented defaults
// and thresholds; reading and writing units stays in io/ and cli/.
#pragma once

namespace sinscal::units {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDeg = kPi / 180.0;                   // [rad]
inline constexpr double kArcsec = kPi / 180.0 / 3600.0;       // [rad]
inline constexpr double kDegPerHour = kPi / 180.0 / 3600.0;   // [rad/s]
inline constexpr double kDegPerSqrtHour = kPi / 180.0 / 60.0;  // [rad/sqrt(s)]
inline constexpr double kStandardGravity = 9.80665;           // [m/s^2]
inline constexpr double kMicroG = 9.80665e-6;                 // [m/s^2]
inline constexpr double kPpm = 1e-6;                          // [-]

}  // namespace sinscal::units
