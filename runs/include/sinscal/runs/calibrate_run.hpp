// The calibration of a run manifest, from the files to the result JSON: what `sinscal calibrate`
// and the Python module's sinscal.calibrate() both call, so that both write the same bytes.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/no_reference.hpp"
#include "sinscal/io/calibration_result.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/runs/calibration_sources.hpp"
#include "sinscal/runs/glitch_scan.hpp"

namespace sinscal::runs {

/// The options of `sinscal calibrate` (docs/formats.md "calibrate").
struct CalibrateRequest {
  std::string run;          // RUN.json
  std::string out;          // RESULT.json, written atomically; empty: not written
  std::string history;      // HISTORY.csv, written atomically; empty: not written
  std::string innovations;  // INNOVATIONS.csv (the running NIS per history record), atomically; empty: not written
  std::optional<Observation> observe;  // empty: velocity+attitude, or velocity without a reference
  InstallationModel model = InstallationModel::full;
  std::string config;       // CAL.json; empty: the defaults
  std::optional<ImuExtraTerms> terms;  // the real-data terms; empty: the config's
  bool allow_gaps = false;  // bridge gaps in the IMU time stamps
  std::optional<NavProcessNoise> white_noise;  // if set: the filter's white noise instead of the config's (measured)
  std::function<void(const HistoryRecord&)> on_history;  // also called with every history record, if set
  // Configs to name when the priors are too tight (MisfitCause::prior_too_tight): the first whose
  // priors hold the run's estimates (the CLI: the shipped configs).
  std::vector<std::string> candidate_configs;
  std::function<void(const GlitchReport&)> on_glitch;    // called with every glitch when found, if set
};

/// Everything a caller reports about a calibration.
struct CalibrateOutcome {
  CalibrationConfig config;                       // the configuration the filter ran with
  CalibrationResult result;
  std::optional<NoReferenceAlignment> alignment;  // runs without a reference
  io::RunInfo info;
  bool no_reference = false;
  std::string imu_path;                           // the IMU file the manifest names
  io::ImuLayout imu_layout;                           // the IMU's own axes and units (parameters are in its axes)
  GapReport gaps;                                 // bridged gaps of the IMU time stamps (allow_gaps)
  std::vector<GlitchReport> glitches;             // the result's "glitches" (runs/glitch_scan.hpp)
  nlohmann::json json;                            // the result file's content
};

/// Reads the manifest, its IMU and reference files and the config, runs the calibration and writes
/// the result (and history) files if asked. The outputs are opened before the work, so an
/// unwritable path fails fast. Throws InputError (naming the file, line or JSON path) on bad input
/// and when the filter fails; nothing is written then.
CalibrateOutcome calibrate_run(const CalibrateRequest& request);

}  // namespace sinscal::runs
