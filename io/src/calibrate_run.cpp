#include "sinscal/io/calibrate_run.hpp"

#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/run_manifest.hpp"

namespace sinscal::io {

CalibrateOutcome calibrate_run(const CalibrateRequest& o) {
  CalibrationConfig config;
  if (!o.config.empty()) io::load_calibration_config(o.config, config);
  const std::optional<InstallationModel> model = installation_model_from_name(o.model);
  if (!model) throw InputError("model: expected full, lower-triangular or misalignment, got '" + o.model + "'");
  config.model = *model;
  if (!o.terms.empty()) {
    try {
      config.extra_terms = parse_imu_extra_terms(o.terms);
    } catch (const std::invalid_argument& e) {
      throw InputError("terms: " + std::string(e.what()));
    }
  }
  if (!o.observe.empty() && o.observe != "velocity" && o.observe != "velocity+attitude") {
    throw InputError("observe: expected velocity or velocity+attitude, got '" + o.observe + "'");
  }

  const io::RunManifest manifest = io::load_run_manifest(o.run);
  const bool no_reference = manifest.reference_kind == io::ReferenceKind::none;
  if (no_reference && o.observe == "velocity+attitude") {
    io::throw_input_error(o.run, "reference_kind",
                          "the run has no reference attitude (\"none\"): --observe velocity+attitude needs one; "
                          "expected --observe velocity or a reference");
  }
  if (manifest.reference_kind == io::ReferenceKind::gimbal_angles && !config.turntable) {
    io::throw_input_error(o.config.empty() ? o.run : o.config, o.config.empty() ? "reference_kind" : "turntable",
                          "the run's reference is gimbal angles: expected a calibration config (--config) with a "
                          "\"turntable\" geometry");
  }
  config.observe = o.observe == "velocity" || no_reference ? Observation::velocity : Observation::velocity_attitude;
  config.site = manifest.site.position;
  config.gravity = manifest.site.gravity;

  io::TimeSeriesOptions imu_options;
  if (manifest.rate_hz) imu_options.nominal_interval = 1.0 / *manifest.rate_hz;
  if (o.allow_gaps) imu_options.gap_tolerance = std::numeric_limits<double>::infinity();
  io::TimeSeriesOptions ref_options;
  ref_options.gap_tolerance = std::numeric_limits<double>::infinity();  // reference may be decimated / irregular

  // Open the outputs before the work so an unwritable path fails fast (nothing is left behind).
  std::unique_ptr<io::HistoryWriter> history;
  io::CsvImuSource imu(manifest.imu_path, imu_options);
  std::unique_ptr<ReferenceSource> reference;
  if (manifest.reference_kind == io::ReferenceKind::quaternion) {
    reference = std::make_unique<io::CsvReferenceSource>(manifest.reference_path, ref_options);
  } else if (manifest.reference_kind == io::ReferenceKind::gimbal_angles) {
    validate(*config.turntable);
    reference = std::make_unique<io::CsvGimbalReferenceSource>(manifest.reference_path, ref_options, *config.turntable);
  }
  const StateLayout layout = calibration_layout(config);
  if (!o.history.empty()) history = std::make_unique<io::HistoryWriter>(o.history, layout);
  std::optional<io::AtomicFileWriter> result_file;
  if (!o.out.empty()) result_file.emplace(o.out);

  CalibrationResult result;
  std::optional<NoReferenceAlignment> alignment;
  const auto on_history = [&](const HistoryRecord& h) {
    if (history) history->write(h);
    if (o.on_history) o.on_history(h);
  };
  try {
    if (no_reference) {
      NoReferenceAlignment found;
      result = calibrate_without_reference(config, imu, &found, on_history);
      alignment = found;
      config = no_reference_filter_config(config, found);
    } else {
      result = calibrate(config, imu, *reference, on_history);
    }
  } catch (const std::invalid_argument& e) {
    // Data the filter cannot use; a reference that does not cover the IMU data is the reference
    // file's fault (the calibrator's messages about it name "the reference attitude").
    const std::string what = e.what();
    const bool reference_fault = what.find("the reference attitude") != std::string::npos;
    throw io::InputError((reference_fault ? manifest.reference_path : manifest.imu_path) + ": " + what);
  } catch (const FilterDivergence& e) {
    std::string hint;
    if (imu.gaps().count > 0) {
      // A bridged gap of missing samples loses their increments: a velocity jump of g * gap.
      std::ostringstream gaps;
      gaps << " (the IMU data have " << imu.gaps().count << " bridged gap(s), the first ending at t = "
           << imu.gaps().first_gap_time << " s: the increments of missing samples are lost)";
      hint = gaps.str();
    }
    throw io::InputError(o.run + ": calibration failed, nothing written: " + std::string(e.what()) + hint);
  }

  CalibrateOutcome outcome;
  outcome.info.manifest = o.run;
  outcome.info.imu_file = manifest.imu;
  outcome.info.reference_file = manifest.reference;
  outcome.info.imu_rate_hz = imu.nominal_interval() ? 1.0 / *imu.nominal_interval() : 0.0;
  outcome.info.temperature = imu.temperature();
  outcome.info.reference_kind = io::to_string(manifest.reference_kind);
  outcome.info.alignment = alignment;
  outcome.json = io::calibration_result_to_json(result, config, outcome.info);
  if (result_file) {
    result_file->stream() << io::dump_json(outcome.json);
    result_file->commit();
  }
  if (history) history->commit();

  outcome.config = config;
  outcome.result = std::move(result);
  outcome.alignment = alignment;
  outcome.no_reference = no_reference;
  outcome.imu_path = manifest.imu_path;
  outcome.gaps = imu.gaps();
  return outcome;
}

}  // namespace sinscal::io
