// What the simulator needs to know about an IMU (the pure-maths form of the IMU spec JSON,
// docs/simulator.md): the docs/formats.md section 2 error terms, each a fixed value plus an optional 1-sigma
// random draw, the white noise densities, an optional first-order Gauss-Markov bias instability,
// and the noise of the turntable's reference attitude. SI units throughout.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sinscal/mechanization/imu_extra_errors.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// The errors of one triad: value = fixed + sigma .* N(0, 1), drawn once per simulation.
struct TriadErrorSpec {
  TriadErrors fixed;  // fixed part (bias [rad/s] or [m/s^2], k [-], dC [rad])
  TriadErrors sigma;  // 1-sigma of zero-mean normal draws, same units; 0: no draw
};

/// The random processes of one triad, in sensor output units.
struct TriadNoiseSpec {
  double white_noise_density = 0.0;    // ARW [rad/sqrt(s)] or VRW [m/s/sqrt(s)]; 0: off
  double bias_instability = 0.0;       // stationary 1-sigma of the Gauss-Markov bias [rad/s] or [m/s^2]; 0: off
  double bias_correlation_time = 0.0;  // its correlation time [s] (> 0 when bias_instability > 0)
};

/// Pulse outputs (pulse_counter.hpp): the weight of one count of each triad; 0: no quantisation.
struct ImuQuantisation {
  double gyro = 0.0;           // angle per count [rad]
  double accelerometer = 0.0;  // velocity per count [m/s]
  bool any() const { return gyro > 0.0 || accelerometer > 0.0; }
};

/// The IMU's temperature during the run and its first-order temperature sensitivity (the truth of
/// the filter's temperature coefficients, filter/temperature_states.hpp): at sample k (time t_k)
///   T_k = profile(t_k),  bias = b + b1 (T_k - T0),  scale_factor_error = k + k1 (T_k - T0)
/// for both triads (b, k: the drawn truth, at T0), and the sample's temperature_c is T_k.
struct TemperatureSpec {
  // (t [s], T [degC]) points, t strictly increasing: T piecewise linear between them and held
  // beyond the ends (a chamber's ramp and soak). Empty: no temperature (no temp_c column).
  std::vector<std::array<double, 2>> profile;
  double reference_c = 25.0;                       // T0 [degC]
  Vector3 gyro_bias_per_degc = Vector3::Zero();    // b1 [rad/s / degC]
  Vector3 gyro_scale_factor_per_degc = Vector3::Zero();   // k1 [1 / degC]
  Vector3 accel_bias_per_degc = Vector3::Zero();          // [m/s^2 / degC]
  Vector3 accel_scale_factor_per_degc = Vector3::Zero();  // [1 / degC]
  bool any() const { return !profile.empty(); }
};

/// T(t) of a non-empty profile [degC].
double temperature_at(const TemperatureSpec& temperature, double t);
/// The true errors at temperature T [degC]: `truth` (at T0) plus the first-order change.
ImuParameters parameters_at_temperature(const ImuParameters& truth, const TemperatureSpec& temperature, double T);

struct ImuSpec {
  TriadErrorSpec gyro;
  TriadErrorSpec accelerometer;
  TriadNoiseSpec gyro_noise;
  TriadNoiseSpec accelerometer_noise;
  ImuExtraErrors extra;                   // real-data terms, fixed values; zero: the SPEC model
  // The mounting: the IMU reference point (the x accelerometer) sits at r from the table's rotation
  // centre (the point of the table that does not move), in b [m]. Zero: at the centre.
  Vector3 table_lever_arm = Vector3::Zero();
  double reference_attitude_noise = 0.0;  // 1-sigma per axis of the reference attitude [rad]
  std::size_t reference_decimation = 1;   // one reference row every N IMU samples (>= 1)
  ImuQuantisation quantisation;           // pulse outputs in the IMU's own axes; zero: increments
  TemperatureSpec temperature;            // the run's temperature and the IMU's sensitivity; empty: none
};

/// Throws std::invalid_argument if a value is non-finite, the x accelerometer's lever arm
/// (extra.accel_lever_arm column 0, the origin) is not zero, a sigma or density is negative, an
/// installation diagonal is non-zero, a bias instability lacks a positive correlation time, or the
/// decimation is 0, or a pulse weight is negative or not finite, or the temperature profile's
/// times do not increase or a value is not finite.
void validate(const ImuSpec& spec);

/// The true errors of one simulated IMU: the fixed values plus the draws from the `parameters`
/// stream of `seed` (each component drawn in the order bias[0..2], scale_factor_error[0..2],
/// installation in kInstallationEntries order, gyro first; every component consumes one draw,
/// so the draws do not depend on which sigmas are zero).
ImuParameters draw_parameters(const ImuSpec& spec, std::uint64_t seed);

}  // namespace sinscal
