// The IMU spec JSON read by `sinscal simulate --imu` (format in docs/simulator.md):
//   { "description": "...",
//     "gyro": { "bias": ..., "scale_factor_error": ..., "installation": ...,
//               "angle_random_walk": "0.001 deg/sqrt(h)",
//               "bias_instability": {"sigma": "0.003 deg/h", "correlation_time": "300 s"} },
//     "accelerometer": { "bias": ..., "scale_factor_error": ..., "installation": ...,
//                        "velocity_random_walk": "5 ug/sqrt(Hz)", "bias_instability": {...} },
//     "reference_attitude_noise": "2 arcsec",
//     "reference_decimation": 1,
//     "time_offset": "1 ms" }
// Real-data terms (fixed values, SI or with units; absent = zero, the SPEC model):
//   gyro.g_sensitivity: 3 x 3 [[..],[..],[..]], row i = gyro i, column j = specific force j, "deg/h/g";
//   accelerometer.lever_arm: {"y": [x, y, z], "z": [x, y, z]} positions of the y and z accelerometers
//     from the x accelerometer (the origin) in body axes, "mm"/"cm"/"m";
//   accelerometer.quadratic_scale_factor: [3] per axis, "ug/g^2";
//   time_offset: the accelerometer channel lags the gyro channel by this, "ms" (SI: s).
// Optional model terms (docs/formats.md "Optional model terms"):
//   gyro.scale_factor_asymmetry: [3], "ppm"; gyro.rate_scale_factor: [3], "ppm/(deg/s)";
//   accelerometer.cubic_scale_factor: [3], "ug/g^3"; accelerometer.cross_coupling: 3 x 3 with a
//     zero diagonal, row i = accelerometer i, column j = the product u_i u_j, "ug/g^2".
// (model: mechanization/imu_extra_errors.hpp).
// An error term (bias, scale_factor_error: a 3-vector; installation: 3x3 with a zero diagonal) is
//   - fixed:  [x, y, z] (numbers in SI or strings with units) / [[...],[...],[...]], or one value
//             for all three axes (bias and scale_factor_error only);
//   - drawn:  {"sigma": S} with S one value or per component ([3] / 3x3), drawn zero-mean normal
//             from the seed; {"value": V, "sigma": S} draws around V.
// Every member is optional (absent = zero); unknown members are errors. Units are checked against
// the dimension: bias deg/h, rad/s (gyro) or ug, mg, m/s^2 (accelerometer), scale factor ppm,
// installation arcsec, etc. (io/unit_strings.hpp).
#pragma once

#include <string>

#include "sinscal/io/json_view.hpp"
#include "sinscal/simulator/imu_spec.hpp"

namespace sinscal::io {

ImuSpec read_imu_spec(const JsonView& root);
ImuSpec load_imu_spec(const std::string& path);

}  // namespace sinscal::io
