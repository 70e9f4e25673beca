// The run manifest (docs/formats.md section 4), run.json:
//   {"site": {"latitude_deg": ..., "longitude_deg": ..., "height_m": ..., "gravity_mps2": null},
//    "imu": "imu.csv", "reference": "reference.csv", "rate_hz": 100}
// "imu" and "reference" are paths, relative ones relative to the manifest's folder. "rate_hz"
// (optional, written by the simulator) is the nominal IMU sample rate; "sequence" (optional) names
// the sequence file the run was made from, "description" is free text. Reading checks the types,
// the site (as in a sequence), and that both data files exist and are regular files.
// "reference_kind" names the kind of reference attitude: "quaternion" (the default:
// reference.csv as t,qw,qx,qy,qz), "gimbal_angles" (the turntable's outer/middle/inner angles,
// converted with the calibration config's "turntable" geometry) or "none" (no reference member:
// the run is calibrated from the zero velocity at rest alone) or "program" (no reference member:
// "program" names the sequence file the table or a hand executed, read with read_program, and
// "program_sigma_deg" (optional, > 0) the 1-sigma of each commanded angle).
// "imu_axes" and "imu_units" (optional, docs/formats.md section 4) give the IMU's own axes and the units of
// imu.csv's columns (imu_layout.hpp); absent: right-forward-up, rad and m/s increments.
// "temperature_c" (optional) is the run's temperature [degC] when imu.csv has no temp_c column.
#pragma once

#include <optional>
#include <string>

#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/sequence_json.hpp"

namespace sinscal::io {

enum class ReferenceKind { quaternion, gimbal_angles, none, program };

const char* to_string(ReferenceKind kind);

struct RunManifest {
  Site site;
  std::string imu;                  // path as written in the manifest
  std::string reference;            // path as written in the manifest (empty for ReferenceKind::none)
  ReferenceKind reference_kind = ReferenceKind::quaternion;
  std::optional<double> rate_hz;    // nominal IMU rate [Hz]
  std::optional<std::string> sequence;  // the sequence file, as written
  ImuLayout imu_layout;             // the IMU's own axes and the units of imu.csv
  std::optional<double> temperature_c;  // the run's temperature [degC] (a campaign's runs)
  std::string program;              // ReferenceKind::program: the program file, as written
  std::optional<double> program_sigma;  // its 1-sigma per commanded angle, if given [rad]
  // Resolved paths (absolute or relative to the working directory), filled by the reader:
  std::string imu_path;
  std::string reference_path;
  std::string program_path;
};

/// Reads run.json; relative paths are resolved against the manifest's folder.
RunManifest load_run_manifest(const std::string& path);

/// The manifest document (imu / reference written as given, normally names beside run.json).
nlohmann::json run_manifest_to_json(const RunManifest& manifest);

}  // namespace sinscal::io
