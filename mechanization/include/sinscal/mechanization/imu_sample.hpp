// One IMU output sample (docs/formats.md section 4, imu.csv): increments over (t_prev, t] in sensor axes.
// Shared by the simulator (writes), the io layer (reads/writes CSV) and the filter (replays).
#pragma once

#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

struct ImuSample {
  double t = 0.0;                   // end of the sample interval [s]
  Vector3 dtheta = Vector3::Zero(); // angle increment [rad]
  Vector3 dv = Vector3::Zero();     // velocity increment [m/s]
};

/// One turntable reference attitude sample (docs/formats.md section 4, reference.csv).
struct ReferenceSample {
  double t = 0.0;                           // [s]
  Quaternion q_n_b = Quaternion::Identity(); // body attitude in n (Hamilton)
};

}  // namespace sinscal
