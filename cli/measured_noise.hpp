// The white noise of an IMU for calibrate's filter, measured rather than configured: from the JSON of
// `sinscal noise` (gyro.angle_random_walk, accelerometer.velocity_random_walk per axis), or estimated
// from the dwells of the run itself (noise/imu_noise.hpp) when the source is "run".
#pragma once

#include <string>

#include "sinscal/mechanization/so3.hpp"

namespace sinscal::cli {

struct MeasuredWhiteNoise {
  Vector3 gyro_arw = Vector3::Zero();   // [rad/sqrt(s)] per gyro axis
  Vector3 accel_vrw = Vector3::Zero();  // [m/s/sqrt(s)] per accelerometer axis
  std::string description;              // one line for the user: values, units, source, bounds
};

/// `source` is a NOISE.json path or "run" (then the run manifest `run`'s recording is analysed).
/// Throws io::InputError naming the file on bad input or when a value is not positive.
MeasuredWhiteNoise measured_white_noise(const std::string& source, const std::string& run);

}  // namespace sinscal::cli
