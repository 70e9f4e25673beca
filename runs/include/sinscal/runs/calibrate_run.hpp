// The calibration of a run manifest, from the files to the result JSON: what `sinscal calibrate`
// and the Python module's sinscal.calibrate() both call, so that both write the same bytes.
#pragma once

#include <exception>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/commanded_program.hpp"
#include "sinscal/filter/no_reference.hpp"
#include "sinscal/io/calibration_result.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/runs/calibration_sources.hpp"
#include "sinscal/runs/glitch_scan.hpp"
#include "sinscal/runs/memoized_source.hpp"
#include "sinscal/runs/prefetching_source.hpp"
#include "sinscal/runs/shared_recording.hpp"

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
/// and when the filter fails; nothing is written then. The stages below, in this order.
CalibrateOutcome calibrate_run(const CalibrateRequest& request);

// ---- The stages of calibrate_run, each with typed inputs and outputs (tests/runs/test_calibrate_stages.cpp).

/// Where the attitude comes from (filter/attitude_input.hpp), by the manifest's reference_kind.
enum class AttitudeKind {
  recorded,      // quaternion or gimbal_angles: RecordedReference
  self_aligned,  // none: SelfAlignmentAtRest (align_without_reference)
  program,       // program: CommandedProgram (calibrate_with_program)
};

/// A candidate config of CalibrateRequest::candidate_configs, read once (the error path reads no file).
struct CandidateConfig {
  std::string path;
  CalibrationConfig config;
};

/// Stage 1, prepare: the request checked against the manifest, the settings built once.
struct PreparedCalibration {
  std::string run;                     // RUN.json as given (messages)
  io::RunManifest manifest;
  AttitudeKind attitude = AttitudeKind::recorded;
  std::optional<TableProgram> program;  // AttitudeKind::program: read before the data (a malformed one fails fast)
  CalibrationConfig config;            // the run's site, observation and noise; initial estimates in the IMU's axes
  CalibrationConfig filter_config;     // the same in b (the filter's axes; docs/formats.md "imu_axes")
  StateLayout layout{InstallationModel::full};  // calibration_layout(config): the filter's states, in b
  std::optional<double> nominal_interval;       // [s] 1 / the manifest's rate_hz (none: the file's first interval)
  io::TimeSeriesOptions imu_options;
  io::TimeSeriesOptions reference_options;
  std::vector<CandidateConfig> candidates;      // the readable candidate configs, in the request's order
};

/// Parses the request's config, model, terms and observation, reads the manifest (and the program);
/// throws InputError for a request the run cannot satisfy. Opens no data file.
PreparedCalibration prepare_calibration(const CalibrateRequest& request);

/// Stage 2, open the sources: the one owner of the decorator stack of a run's files,
///   IMU: Csv -> BodyAxes (a layout other than the default) -> Memoized -> Repaired -> Prefetching,
///   reference: Csv (quaternions or gimbal angles) -> Memoized -> Excluding -> Prefetching,
/// with the glitch pre-scan between the memoized and the repairing sources (runs/glitch_scan.hpp)
/// and the read-ahead decided here (prefetch_imu / prefetch_reference: by the usable CPUs).
/// Scanned beside the passes (ScanOrder::beside_the_passes, given two usable CPUs), a worker thread
/// parses both files once into a SharedRecording each (runs/shared_recording.hpp) and then scans
/// them, while imu() and reference() already give the samples as parsed, unrepaired, to passes
/// that are kept if the scan finds no glitch (estimate_beside_scan):
///   IMU: Csv -> BodyAxes -> SharedImuRecording -> reader (-> Repaired after the scan),
///   reference: Csv -> SharedReferenceRecording -> reader (-> Excluding after the scan).
enum class ScanOrder { before_the_passes, beside_the_passes };
class CalibrationSources {
 public:
  /// Opens the files and scans them for glitches (reads both files twice), before the passes or
  /// (given two usable CPUs) beside them on a worker thread.
  explicit CalibrationSources(const PreparedCalibration& run, ScanOrder order = ScanOrder::before_the_passes);
  CalibrationSources(const CalibrationSources&) = delete;
  CalibrationSources& operator=(const CalibrationSources&) = delete;
  ~CalibrationSources();

  /// The scan runs beside the reads: glitches(), imu_file() not known before finish_scan().
  bool scan_pending() const { return scan_beside_ && !scan_finished_; }
  /// Waits for the scan beside the reads. False if the files must be read again the serial way (a
  /// CSV error or a file beyond the bound of the kept samples: CalibrationSources(run) meets the
  /// first error in file order). Rethrows the scan's error (a sample beyond the range, too many
  /// glitches), at every call. Then glitches() is known and imu(), reference() give the repaired
  /// streams (read from their first sample after a rewind, as a pass does). True at once when the scan ran before the passes.
  bool finish_scan();

  /// The IMU stream the filter reads: b axes, SI, spikes replaced.
  ImuSource& imu();
  /// The reference stream the filter reads (bad rows excluded); null without a reference file.
  ReferenceSource* reference();
  /// The glitches of the scan, sorted by file and index.
  const std::vector<Glitch>& glitches() const { return glitches_; }
  /// The IMU file's properties read in the first pass (nominal interval, gaps, temperature).
  const CsvImuSource& imu_file() const { return csv_imu_; }
  const GlitchScanFiles& files() const { return files_; }
  bool imu_read_ahead() const { return imu_ahead_.has_value(); }
  bool reference_read_ahead() const { return reference_ahead_.has_value(); }

 private:
  GlitchScanFiles files_;
  CsvImuSource csv_imu_;
  io::BodyAxesImuSource imu_b_;
  MemoizedImuSource memoized_imu_;
  std::unique_ptr<ReferenceSource> csv_reference_;
  std::optional<MemoizedReferenceSource> memoized_reference_;
  std::vector<Glitch> glitches_;
  std::optional<RepairedImuSource> repaired_imu_;
  std::optional<ExcludingReferenceSource> kept_reference_;
  std::optional<PrefetchingImuSource> imu_ahead_;
  std::optional<PrefetchingReferenceSource> reference_ahead_;
  // Scanned beside the passes: the files parsed once by scan_thread_, then scanned.
  void parse_and_scan(ImuSource& imu, ReferenceSource* reference, const GlitchScanSite& site, const GlitchConfig& config);
  bool scan_beside_ = false;
  bool scan_finished_ = false;    // finish_scan() joined the worker
  bool recordings_kept_ = false;  // the files were parsed into the recordings whole
  std::optional<SharedImuRecording> imu_recording_;
  std::optional<SharedReferenceRecording> reference_recording_;
  std::optional<SharedImuReader> imu_recorded_;
  std::optional<SharedReferenceReader> reference_recorded_;
  std::exception_ptr scan_error_;  // the scan's error (written by scan_thread_, read after its join)
  std::thread scan_thread_;
};

/// Stage 3, estimate: what the filter made of the data, in b.
struct CalibrationEstimate {
  CalibrationResult result;                       // parameters and states in b
  CalibrationConfig config;                       // the config the filter ran with (initial estimates in the IMU's axes)
  std::optional<NoReferenceAlignment> alignment;  // AttitudeKind::self_aligned and program: the rests and the alignment
};

/// Runs calibrate() with the attitude input of `run.attitude`. Throws InputError naming the file
/// at fault (the reference not covering the IMU, data the filter cannot use, the program's step that
/// does not match) and for a failed filter (with the bridged gaps and, for priors too tight, the
/// first candidate config whose priors hold the estimates).
CalibrationEstimate estimate_calibration(const PreparedCalibration& run, CalibrationSources& sources,
                                         const std::function<void(const HistoryRecord&)>& on_history);

/// Stage 3 beside the scan (CalibrationSources with ScanOrder::beside_the_passes, scan_pending()):
/// the passes on the samples as parsed while the worker scans them, kept if the scan finds no glitch
/// (the repaired streams are then the same samples: the same result bit for bit). Empty when the
/// passes must be made again: after the glitches found (estimate_calibration on the repaired
/// streams), or with `read_again` set when the files must be read again the serial way. The
/// scan's errors come first, then the filter's as estimate_calibration throws them. With
/// `history_wanted`, the first history record waits for the scan and none is given to `on_history`
/// from passes that are not kept.
std::optional<CalibrationEstimate> estimate_beside_scan(const PreparedCalibration& run, CalibrationSources& sources,
                                                        bool history_wanted,
                                                        const std::function<void(const HistoryRecord&)>& on_history,
                                                        bool& read_again);

/// The output files of a run, opened before the work (an unwritable path fails fast) and written
/// atomically at the end; nothing is left behind when the run fails.
class CalibrationOutputs {
 public:
  /// `result_path`, `history_path`, `innovations_path` empty: not written. `state_names`: the
  /// history records' states in order.
  CalibrationOutputs(const std::string& result_path, const std::string& history_path,
                     const std::string& innovations_path, const std::vector<std::string>& state_names);
  void history(const HistoryRecord& record);
  /// Writes the result file, then commits the history and innovations files.
  void commit(const nlohmann::json& result);

 private:
  std::unique_ptr<io::HistoryWriter> history_;
  std::optional<io::InnovationWriter> innovations_;
  std::unique_ptr<io::AtomicFileWriter> result_;
};

/// The reports of `glitches` (glitch_report), each given to `on_glitch` when set.
std::vector<GlitchReport> report_glitches(const std::vector<Glitch>& glitches, const GlitchScanFiles& files,
                                          const std::function<void(const GlitchReport&)>& on_glitch);

/// Stage 4, report: the estimate in the IMU's own axes (io/imu_layout.hpp), its states named from the
/// layout in those axes, and the result JSON with `glitches` (the scan's) and the replay's navigation
/// resets after them (reported to `on_glitch` too). Writes nothing (CalibrationOutputs::commit does).
CalibrateOutcome report_calibration(const PreparedCalibration& run, const CalibrationSources& sources,
                                    CalibrationEstimate estimate, std::vector<GlitchReport> glitches,
                                    const std::function<void(const GlitchReport&)>& on_glitch);

}  // namespace sinscal::runs
