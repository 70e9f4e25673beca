// `sinscal export`: a calibration written in the file conventions of other tools (the mathematics of
// each conversion is in mechanization/calibration_conventions.hpp and docs/conventions.md).
//
//   kalibr           Kalibr's IMU input file imu.yaml (rostopic, update_rate, the four noise terms) and
//                    its result layout results-imu.yaml ("scale-misalignment" model: M, C_gyro_i,
//                    A, T_i_b; "scale-misalignment-size-effect" with rx_i, ry_i, rz_i)
//   openvins-kalibr  OpenVINS kalibr_imu_chain.yaml, model "kalibr" (Tw, Ta lower triangular, Tg)
//   openvins-rpng    OpenVINS kalibr_imu_chain.yaml, model "rpng"   (Tw, Ta upper triangular, Tg)
//   imu_tk           imu_tk CalibratedTriad files acc.calib and gyro.calib (T, K, B), plus the frame
//   psins            PSINS clbtfile text (.m) in PSINS's frame (Ka lower triangular, to_psins_frame):
//                    Kg, eb [deg/h], Ka, db [ug], Ka2, Kap, rx, ry, rz,
//                    tGA, gSens
//   json             every convention above and the SPEC compensation map, SI, one JSON document
//   text             a human-readable summary in engineering units
//
// Numbers are written in the shortest form that reads back to the same double, so every file
// converts back exactly (tests/interop/test_export_formats.cpp). YAML numbers always carry a decimal
// point and a signed exponent ("1.0e-05"): PyYAML (Kalibr) reads "1e-05" as a string.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sinscal/io/json_view.hpp"
#include "sinscal/mechanization/calibration_conventions.hpp"
#include "sinscal/mechanization/imu_extra_errors.hpp"

namespace sinscal::interop {

/// A noise value for the tools' files and where it comes from (written beside it as a comment).
struct NoiseSetting {
  double value = 0.0;   // SI, in the unit of the tools' key (> 0)
  std::string source;   // e.g. "measured by sinscal noise (noise.json), largest axis"
};

/// A campaign's temperature model (sinscal campaign's MODEL.json, docs/campaign.md). The parameters
/// exported are the model's values at `evaluated_at_c`; the json format carries the whole model
/// (member "temperature_model"), the text format its coefficients, and the other formats, which have
/// no place for a temperature model, say so in a comment and a warning.
struct ThermalModelExport {
  double evaluated_at_c = 0.0;  // [degC]
  nlohmann::json model;         // MODEL.json as read
};

/// What the formats need besides the triad parameters; an absent noise value is left out of the
/// files (a comment says so and export_calibration warns).
struct ExportMetadata {
  std::string source;                              // the parameter file, for the header comment
  std::optional<double> rate_hz;                   // IMU rate [Hz]
  std::optional<NoiseSetting> gyro_noise_density;  // angle random walk [rad/s/sqrt(Hz)]
  std::optional<NoiseSetting> accel_noise_density; // velocity random walk [m/s^2/sqrt(Hz)]
  std::optional<NoiseSetting> gyro_random_walk;    // rate random walk [rad/s^2/sqrt(Hz)]
  std::optional<NoiseSetting> accel_random_walk;   // acceleration random walk [m/s^3/sqrt(Hz)]
  ImuExtraErrors extra;                            // real-data terms (zero: the SPEC model only)
  std::optional<ThermalModelExport> thermal;       // a campaign model's export; empty: a single calibration
};

/// From a calibration result ("settings": imu_rate_hz, noise, bias_random_walk, marked as the
/// filter's settings, not a measurement) or a simulator truth file ("simulation": rate_hz), and
/// the "real_data_terms" of either; absent members stay empty, malformed ones are InputErrors.
/// Values given per axis are reduced to their largest axis (the tools take one number); zero
/// values are left empty (the tools require positive ones).
ExportMetadata read_export_metadata(const io::JsonView& root);

/// Replaces the noise values with those of a `sinscal noise --json` file: white noise and random
/// walks, largest axis, each marked as measured or, where a term is listed in "not_identified",
/// as an upper bound from the Allan curve. Zero values leave the entry empty. InputError on a
/// malformed file.
void apply_noise_file(ExportMetadata& metadata, const io::JsonView& noise_root);

/// PSINS's frame p: the accelerometer triad defines it, as in sysclbt, whose Ka is lower
/// triangular (a run without a reference attitude determines the body frame only up to such a
/// rotation). C_p_b rotates sinscal's body frame into it: C_p_b Ka lower triangular with a
/// positive diagonal. In p: Kg' = C_p_b Kg, eb' = C_p_b eb, Ka' = C_p_b Ka, db' = C_p_b db, the
/// lever arms C_p_b r, gSens' = C_p_b gSens (imuclbt applies it to the raw vm); Ka2 and tGA stay.
struct PsinsFrameCalibration {
  PsinsCalibration calibration;          // in p
  Matrix3 C_p_b = Matrix3::Identity();   // sinscal body frame b -> PSINS's frame p
  ImuExtraErrors extra;                  // the real-data terms in p (lever arms, g-sensitivity)
};
PsinsFrameCalibration to_psins_frame(const ImuParameters& parameters, const ImuExtraErrors& extra);

enum class ExportFormat { kalibr, openvins_kalibr, openvins_rpng, imu_tk, psins, json, text };

/// "kalibr", "openvins-kalibr" (also "openvins"), "openvins-rpng", "imu_tk", "psins", "json", "text".
std::optional<ExportFormat> export_format_from_name(std::string_view name);
std::string_view export_format_name(ExportFormat format);
/// The accepted names for --help, comma separated.
std::string export_format_names();

/// One output file: the file name a folder export uses, and its content.
struct ExportFile {
  std::string name;
  std::string content;
};

/// The files of a format: one file for every format except kalibr (imu.yaml and results-imu.yaml)
/// and imu_tk (acc.calib, gyro.calib and body_to_imu_tk.txt). Throws std::invalid_argument if the calibration cannot be factored (a
/// compensation matrix with a non-positive determinant or diagonal).
/// Terms the format has no place for, and noise values it requires but the metadata lacks, are
/// named in a comment in the files and appended to `warnings` (one line each), never dropped
/// silently.
std::vector<ExportFile> export_calibration(const ImuParameters& parameters, const ExportMetadata& metadata,
                                           ExportFormat format, std::vector<std::string>* warnings = nullptr);

/// The number form of the YAML files: format_double with ".0" added where it has no point.
std::string yaml_number(double x);

}  // namespace sinscal::interop
