// IMU parameter files (docs/formats.md section 4) and the decomposition JSON (docs/formats.md section 5), SI units:
//
//   { "gyro":          {"bias": [3], "scale_factor_error": [3], "installation": [[3],[3],[3]]},
//     "accelerometer": {"bias": [3], "scale_factor_error": [3], "installation": [[3],[3],[3]]} }
//
// bias in rad/s (gyro) and m/s^2 (accelerometer), scale_factor_error dimensionless, installation
// the dC of docs/formats.md section 2 in rad with a zero diagonal. Other members (a calibration result's
// "sigma", "decomposition", "covariance", ...) are allowed anywhere and ignored by the reader.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "sinscal/io/json_view.hpp"
#include "sinscal/mechanization/imu_extra_errors.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal::io {

/// Reads one triad object. Throws InputError "FILE: PATH: expected ..." for a missing member, a
/// wrong shape, a non-number, a non-zero diagonal of "installation", a scale_factor_error <= -1
/// (1 + k must be positive) or an installation with det(I + dC) <= 0 (not invertible).
TriadErrors read_triad_errors(const JsonView& triad);

/// Reads a parameter document: members "gyro" and "accelerometer" of the root object.
ImuParameters read_imu_parameters(const JsonView& root);

/// Loads a parameter file (parse errors name the line and column) and reads it.
ImuParameters load_imu_parameters(const std::string& path);

/// {"bias": [3], "scale_factor_error": [3], "installation": [[3],[3],[3]]}. Throws
/// std::invalid_argument for a non-zero installation diagonal (the file would not read back).
nlohmann::json triad_errors_to_json(const TriadErrors& triad);

/// {"gyro": triad, "accelerometer": triad}: the file read_imu_parameters() reads back exactly.
nlohmann::json imu_parameters_to_json(const ImuParameters& parameters);

/// The real-data terms, SI, keyed by their state-group names (docs/calibration.md):
///   {"accelerometer.lever_arm": [[3],[3],[3]] (row i = accelerometer i's position r_i [m]; row 0,
///    the x accelerometer, is the origin and zero), "accelerometer.quadratic_scale_factor": [3]
///    [1/(m/s^2)], "gyro.g_sensitivity": [[3],[3],[3]] [rad/s per m/s^2], "time_offset": s [s]}
/// and, only when not zero, the optional model terms "gyro.scale_factor_asymmetry": [3] [-],
/// "gyro.rate_scale_factor": [3] [1/(rad/s)], "accelerometer.cubic_scale_factor": [3]
/// [1/(m/s^2)^2], "accelerometer.cross_coupling": [[3],[3],[3]] (zero diagonal) [1/(m/s^2)],
/// written as member "real_data_terms" of truth.json and of a calibration result.
nlohmann::json imu_extra_to_json(const ImuExtraErrors& extra);
/// Reads it back (every member optional, absent = zero). Throws InputError on a wrong shape or a
/// non-zero row 0 of the lever arm.
ImuExtraErrors read_imu_extra(const JsonView& object);
/// The "real_data_terms" of a parameter file (truth.json), zero when it has none.
ImuExtraErrors load_imu_extra(const std::string& path);
/// The "table_lever_arm" [x, y, z] of a parameter file (truth.json) [m], zero when it has none.
Vector3 load_table_lever_arm(const std::string& path);

/// D = {"mu": [3], "eta": [3], "mu_inf", "mu_l2", "eta_inf", "eta_l2"} [rad].
nlohmann::json decomposition_angles_to_json(const DecompositionAngles& angles);

/// {"exact": D, "first_order": D} of one triad.
nlohmann::json polar_decomposition_to_json(const PolarDecomposition& decomposition);

/// docs/formats.md section 5: {"gyro": {"exact": D, "first_order": D}, "accelerometer": {...}}, the output of
/// `sinscal decompose --json` and the "decomposition" member of a calibration result.
nlohmann::json decomposition_to_json(const PolarDecomposition& gyro, const PolarDecomposition& accelerometer);

/// Decomposes both installation matrices and returns decomposition_to_json() of the result.
nlohmann::json decomposition_to_json(const ImuParameters& parameters);

}  // namespace sinscal::io
