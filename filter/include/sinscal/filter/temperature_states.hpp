// The first-order temperature coefficients of both triads as filter states (the term
// `temperature`, docs/campaign.md "A ramp run"). The biases and scale-factor errors are linear in
// the IMU temperature T (the temp_c column of imu.csv) about the reference temperature T0:
//
//   b(T) = b0 + b1 (T - T0),   k(T) = k0 + k1 (T - T0)      (per axis, both triads)
//
// b0, k0 are the triads' usual bias and scale_factor_error states (now: the values at T0); b1, k1
// are four groups of three states appended after the triads:
//
//   gyro.bias_temperature_coefficient[i]                    [rad/s / degC]
//   gyro.scale_factor_temperature_coefficient[i]            [1 / degC]
//   accelerometer.bias_temperature_coefficient[i]           [m/s^2 / degC]
//   accelerometer.scale_factor_temperature_coefficient[i]   [1 / degC]
//
// Every sample is compensated with the triad errors at its own temperature, e(T) (at_temperature).
// The coefficients' columns of F_np follow from the chain rule: d e(T) / d b1_i = (T - T0) d e / d b_i,
// so column b1_i is (T - T0) times column b_i, both evaluated at e(T) (Titterton & Weston 2004
// eqs. 12.6 / 12.12 for the triad columns; error_model.hpp). At a constant temperature the
// coefficient's column is a fixed multiple of the bias's: b1 is then collinear with b0 and only
// b0 + b1 (T - T0) is observable (docs/campaign.md). T0 is CalibrationConfig::temperature
// (default 25 degC, the campaign's default reference temperature, so that b0, k0 and b1, k1 are
// directly comparable with a campaign's c0 and c1).
#pragma once

#include <Eigen/Core>

#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

inline constexpr const char* kGyroBiasTemperatureGroup = "gyro.bias_temperature_coefficient";
inline constexpr const char* kGyroScaleFactorTemperatureGroup = "gyro.scale_factor_temperature_coefficient";
inline constexpr const char* kAccelBiasTemperatureGroup = "accelerometer.bias_temperature_coefficient";
inline constexpr const char* kAccelScaleFactorTemperatureGroup = "accelerometer.scale_factor_temperature_coefficient";

/// The reference temperature and the priors of the temperature coefficients (SI per degC;
/// defaults: ten times the sensitivities of a navigation-grade IMU, docs/campaign.md).
struct TemperatureSettings {
  double reference_c = 25.0;                                   // T0 [degC]
  double gyro_bias_sigma = 0.02 * units::kDegPerHour;          // [rad/s / degC]: 0.02 deg/h/degC
  double gyro_scale_factor_sigma = 3.0 * units::kPpm;          // [1 / degC]: 3 ppm/degC
  double accel_bias_sigma = 5.0 * units::kMicroG;              // [m/s^2 / degC]: 5 ug/degC
  double accel_scale_factor_sigma = 3.0 * units::kPpm;         // [1 / degC]: 3 ppm/degC
};

/// The first-order coefficients of one triad [unit per degC].
struct TriadTemperatureCoefficients {
  Vector3 bias = Vector3::Zero();
  Vector3 scale_factor_error = Vector3::Zero();
};
struct TemperatureCoefficients {
  TriadTemperatureCoefficients gyro;
  TriadTemperatureCoefficients accelerometer;
};

/// The triad errors at T - T0 = dT: bias + b1 dT, scale_factor_error + k1 dT.
TriadErrors at_temperature(const TriadErrors& at_reference, const TriadTemperatureCoefficients& c, double dT);

/// Appends the four groups (12 states, zero initial value, priors from `settings`).
void add_temperature_groups(StateLayout& layout, const TemperatureSettings& settings);
/// True if the layout has the temperature groups (all four or none: add_temperature_groups).
bool has_temperature_groups(const StateLayout& layout);
/// The coefficients of a full state vector of the layout (zero without the groups).
TemperatureCoefficients temperature_coefficients_from_state(const StateLayout& layout, const Eigen::VectorXd& state);

/// Sets the coefficients' columns of F.F_np from the triads' bias and scale-factor columns already
/// in it (error_dynamics at e(T)): column b1_i = dT column b_i, k1_i = dT column k_i. No-op
/// without the groups.
void add_temperature_columns(const StateLayout& layout, double dT, ErrorDynamics& F);

}  // namespace sinscal
