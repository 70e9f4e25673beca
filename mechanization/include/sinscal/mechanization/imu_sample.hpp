// One IMU output sample (docs/formats.md section 4, imu.csv): increments over (t_prev, t] in sensor axes.
// Shared by the simulator (writes), the io layer (reads/writes CSV) and the filter (replays).
#pragma once

#include <limits>

#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

/// ImuSample::temperature_c of a sample without a temperature.
inline constexpr double kNoTemperature = std::numeric_limits<double>::quiet_NaN();

struct ImuSample {
  double t = 0.0;                   // end of the sample interval [s]
  Vector3 dtheta = Vector3::Zero(); // angle increment [rad]
  Vector3 dv = Vector3::Zero();     // velocity increment [m/s]
  double temperature_c = kNoTemperature;  // IMU temperature at t [degC] (the temp_c column); NaN: none
};

/// One turntable reference attitude sample (docs/formats.md section 4, reference.csv).
struct ReferenceSample {
  double t = 0.0;                           // [s]
  Quaternion q_n_b = Quaternion::Identity(); // body attitude in n (Hamilton)
};

}  // namespace sinscal
