// The calibration config file (`sinscal calibrate --config CAL.json`, also read by
// `sinscal observability --config`). Every member is optional and overrides the default of
// sinscal::CalibrationConfig (a navigation-grade IMU on a precision turntable, README "Calibration
// config"). Quantities may carry written-out units ("0.1 deg/h", "300 ppm", "5 arcmin"); plain
// numbers are SI. Unknown members are errors (a typo must not silently fall back to a default).
//
//   { "filter_rate_hz": 10,
//     "noise": {"gyro_arw": "0.001 deg/sqrt(h)", "accel_vrw": "5 ug/sqrt(Hz)",
//               "velocity_observation_mps": 1e-4, "attitude_observation": "2 arcsec"},
//     "prior": {"attitude": "10 arcsec", "velocity_mps": 1e-3,
//               "gyro": {"bias": "0.1 deg/h", "scale_factor_error": "300 ppm", "installation": "5 arcmin"},
//               "accelerometer": {"bias": "500 ug", "scale_factor_error": "300 ppm", "installation": "5 arcmin"}},
//     "initial_estimate": "params.json" | {parameter object of docs/formats.md section 4},
//     "bias_random_walk": {"gyro": "0 deg/h/sqrt(h)"..., "accelerometer": ...}   (SI numbers)
//     "gate_probability": 0.99999,
//     "passes": {"max": 5, "convergence_sigma": 0.1},
//     "history_interval_s": 1.0,
//     "terms": ["size-effect", "quadratic-scale-factor", "g-sensitivity", "time-offset"] }
// "terms" turns on the real-data terms (docs/calibration.md; default none); their priors
// go in "prior": {"lever_arm": "10 cm", "quadratic_scale_factor": "100 ug/g^2",
// "g_sensitivity": "1 deg/h/g", "time_offset": "10 ms"}; an "initial_estimate" file's
// "real_data_terms" (a calibration result's) is their initial estimate and is compensated even
// for the terms not estimated. "table_lever_arm": {"value_m": [x, y, z]} is the IMU's lever arm from
// the table's rotation centre in b (known; the initial estimate with the term "table-lever-arm",
// whose prior is "prior": {"table_lever_arm": "10 cm"}).
#pragma once

#include <optional>

#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/json_view.hpp"

namespace sinscal::io {

/// The "imu_range" and "glitch_detection" members of a calibration config.
void apply_glitch_config(const JsonView& root, GlitchConfig& config);

/// Applies the members of a config document to `config` (which holds the defaults).
void apply_calibration_config(const JsonView& root, const std::string& base_folder, CalibrationConfig& config);

/// Loads CAL.json and applies it to `config`.
void load_calibration_config(const std::string& path, CalibrationConfig& config);

/// The config of a command: the file (if any) with the command's --model and --terms applied (terms
/// empty: the file's). The options' names are read at the edge (io/option_names.hpp).
CalibrationConfig command_config(const std::string& config_path, InstallationModel model,
                                 const std::optional<ImuExtraTerms>& terms);

/// The settings actually used, for the result file (SI units, with unit names in the keys).
nlohmann::json calibration_settings_to_json(const CalibrationConfig& config);

}  // namespace sinscal::io
