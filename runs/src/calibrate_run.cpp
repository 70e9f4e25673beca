#include "sinscal/runs/calibrate_run.hpp"

#include <algorithm>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sinscal/filter/commanded_program.hpp"
#include "sinscal/filter/replay_errors.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/misfit_text.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/imu_axes.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/runs/glitch_scan.hpp"
#include "sinscal/runs/memoized_source.hpp"
#include "sinscal/runs/prefetching_source.hpp"

namespace sinscal::runs {

namespace {

// Memory for the samples of one file kept after the first read (MemoizedSource): 256 MiB, 4.2
// million IMU samples of 64 bytes (11.6 hours at 100 Hz, 70 min at 1 kHz); a longer file is parsed in every pass,
// so the memory of calibrate is bounded whatever the run length.
constexpr std::size_t kMemoizedBytes = std::size_t{256} << 20;

// For priors too tight: the first candidate config (tightest first) whose priors hold the estimates
// the run reached within kFittingPriorSigma (a lower bound of what the IMU needs: tight priors hold
// the estimates back); when none does, the closest.
std::string fitting_config_hint(const CalibrationMisfit& misfit, const std::vector<CandidateConfig>& candidates) {
  constexpr double kFittingPriorSigma = 3.0;  // [sigma] inside the prior's 3-sigma range
  if (misfit.cause() != MisfitCause::prior_too_tight || candidates.empty()) return "";
  const CandidateConfig* closest = nullptr;
  double closest_excursion = 0.0;
  for (const CandidateConfig& candidate : candidates) {
    const double excursion =
        largest_prior_excursion(misfit.change(), candidate.config.prior.gyro, candidate.config.prior.accel);
    if (closest == nullptr || excursion < closest_excursion) {
      closest = &candidate;
      closest_excursion = excursion;
    }
    if (excursion <= kFittingPriorSigma) break;  // the first (tightest) that holds them
  }
  std::ostringstream hint;
  hint.precision(3);
  if (closest_excursion <= kFittingPriorSigma) {
    hint << "; the priors of " << closest->path << " hold this run's estimates within " << closest_excursion
         << " sigma: try --config " << closest->path;
  } else {
    // The estimates of a run that did not fit may be far from the IMU's errors: the widest priors
    // are still the place to start.
    hint << "; none of the shipped configs' priors hold this run's estimates within " << kFittingPriorSigma
         << " sigma (closest " << closest->path << ", " << closest_excursion
         << " sigma): widen the config's \"prior\" or start from --config " << closest->path;
  }
  return hint.str();
}

// The request checked against the manifest's reference kind (and the config's turntable).
void check_reference(const CalibrateRequest& o, const io::RunManifest& manifest, bool no_reference,
                     bool observe_given, Observation observe, const CalibrationConfig& config) {
  if (no_reference && observe_given && observe == Observation::velocity_attitude) {
    io::throw_input_error(o.run, "reference_kind",
                          std::string("the run has no reference attitude (\"") + io::to_string(manifest.reference_kind) +
                          "\"): --observe velocity+attitude needs one; "
                          "expected --observe velocity or a reference");
  }
  if (manifest.reference_kind == io::ReferenceKind::gimbal_angles && !config.turntable) {
    io::throw_input_error(o.config.empty() ? o.run : o.config, o.config.empty() ? "reference_kind" : "turntable",
                          "the run's reference is gimbal angles: expected a calibration config (--config) with a "
                          "\"turntable\" geometry");
  }
}

AttitudeKind attitude_kind(io::ReferenceKind kind) {
  switch (kind) {
    case io::ReferenceKind::none: return AttitudeKind::self_aligned;
    case io::ReferenceKind::program: return AttitudeKind::program;
    default: return AttitudeKind::recorded;
  }
}

// The time-series options of the files: the IMU's nominal interval and gaps, the reference's rows.
void set_read_options(PreparedCalibration& r, bool allow_gaps) {
  // The manifest's rate as the IMU's nominal interval [s] (none: the file's first interval).
  r.nominal_interval = r.manifest.rate_hz ? std::optional<double>(1.0 / *r.manifest.rate_hz) : std::nullopt;
  r.imu_options.nominal_interval = r.nominal_interval;
  if (allow_gaps) r.imu_options.gap_tolerance = std::numeric_limits<double>::infinity();
  r.reference_options.gap_tolerance = std::numeric_limits<double>::infinity();  // reference may be decimated / irregular
}

// The config in b: a config's initial estimates are in the IMU's own axes (as results are).
CalibrationConfig in_body_axes(const CalibrationConfig& config, const io::ImuLayout& layout) {
  CalibrationConfig filter_config = config;
  if (!layout.default_axes()) {
    filter_config.initial.gyro = triad_errors_in_body_axes(config.initial.gyro, layout.C_b_imu);
    filter_config.initial.accel = triad_errors_in_body_axes(config.initial.accel, layout.C_b_imu);
    filter_config.initial.extra = imu_extra_in_body_axes(config.initial.extra, layout.C_b_imu);
  }
  return filter_config;
}

std::vector<CandidateConfig> load_candidates(const std::vector<std::string>& paths) {
  std::vector<CandidateConfig> candidates;
  for (const std::string& path : paths) {
    CandidateConfig candidate{path, CalibrationConfig{}};
    try {
      io::load_calibration_config(path, candidate.config);
    } catch (const std::exception&) {
      continue;  // an unreadable candidate is no suggestion
    }
    candidates.push_back(std::move(candidate));
  }
  return candidates;
}

// The reference file as a source: quaternions or the turntable's gimbal angles; none without one.
std::unique_ptr<ReferenceSource> open_reference(const PreparedCalibration& run) {
  const io::RunManifest& manifest = run.manifest;
  if (manifest.reference_kind == io::ReferenceKind::quaternion) {
    return std::make_unique<CsvReferenceSource>(manifest.reference_path, run.reference_options);
  }
  if (manifest.reference_kind == io::ReferenceKind::gimbal_angles) {
    validate(*run.config.turntable);
    return std::make_unique<CsvGimbalReferenceSource>(manifest.reference_path, run.reference_options,
                                                      *run.config.turntable);
  }
  return nullptr;
}

// calibrate() with the attitude input of the run; `alignment` receives the rests' alignment.
CalibrationResult run_filter(const PreparedCalibration& run, const CalibrationConfig& filter_config,
                             CalibrationSources& sources, std::optional<NoReferenceAlignment>& alignment,
                             const std::function<void(const HistoryRecord&)>& on_history) {
  NoReferenceAlignment found;
  CalibrationResult result;
  switch (run.attitude) {
    case AttitudeKind::recorded:
      return calibrate(filter_config, sources.imu(), *sources.reference(), on_history);
    case AttitudeKind::self_aligned:
      result = calibrate_without_reference(filter_config, sources.imu(), &found, on_history);
      break;
    case AttitudeKind::program:
      try {
        std::vector<CommandedTransition> transitions;
        result = calibrate_with_program(filter_config, sources.imu(), *run.program, &found, &transitions, on_history);
      } catch (const ProgramMismatch& e) {
        std::ostringstream where;
        where << "steps[" << e.step() << "]";
        io::throw_input_error(run.manifest.program_path, where.str(),
                              "at t = " + io::format_significant(e.t(), 10) + " s in " + run.manifest.imu + ": " +
                                  e.what());
      }
      break;
  }
  alignment = found;
  return result;
}

// Why no rest was found, when the rate level refused every sample the changes pass: the stillest
// rate of the data is above the Earth-rate level (a gyro bias that hides Earth rate); empty otherwise.
std::string no_rest_hint(const NoRestInterval& e, const RestDetectionConfig& config) {
  const RestDetection& d = e.detection();
  if (config.level_from_still_data || !(d.stillest_level > d.gyro_level_threshold)) return {};
  return " (the stillest gyro rate in the data, | |omega| - Omega_ie | = " + io::format_significant(d.stillest_level, 6) +
         " rad/s (" + io::format_significant(d.stillest_level / units::kDeg, 4) +
         " deg/s), is above the level: a gyro bias this large hides Earth rate; judge rest against the data's own "
         "still rate with --config mems_grade or the config's \"rest_detection\": {\"gyro_level\": \"still_data\"})";
}

// The state names of a result in the IMU's axes: the lower-triangular model with reordered axes
// keeps its states in b order (calibration_result_in_imu_axes), named by their images; its common
// and differential misalignment directions are then b's, named after the IMU axis along them.
io::ResultStateNames state_names_in_imu_axes(const StateLayout& layout, std::vector<std::string> imu_names,
                                            const Matrix3& C_b_imu) {
  io::ResultStateNames names;
  if (imu_names == layout.names()) return names;
  const char* axes = "xyz";
  for (int b = 0; b < 3; ++b) names.misalignment_axes[static_cast<std::size_t>(b)] = axes[imu_axis_along_b(C_b_imu, b).axis];
  names.states = std::move(imu_names);
  return names;
}

// Parses `imu` and `reference` (may be null) to their ends into the recordings, in blocks of IMU
// samples each followed by the reference rows up to the first after its last sample, so that a
// reader of both in time order (the passes) waits little for either; the blocks grow from
// kFirstParsedBlock to kMemoizedBlock samples (the passes start after the first). False when a
// recording is abandoned (beyond its bound); a CSV error propagates.
constexpr std::size_t kFirstParsedBlock = 256;
bool parse_into(ImuSource& imu, ReferenceSource* reference, SharedImuRecording& imu_recording,
                SharedReferenceRecording* reference_recording) {
  std::vector<ImuSample> samples;
  samples.reserve(kMemoizedBlock);
  std::vector<ReferenceSample> rows;
  rows.reserve(kMemoizedBlock);
  bool more_samples = true;
  bool more_rows = reference != nullptr;
  const auto append_rows = [&] {
    const bool kept = rows.empty() || reference_recording->append(rows.data(), rows.size());
    rows.clear();
    return kept;
  };
  std::size_t block = kFirstParsedBlock;
  while (more_samples || more_rows) {
    ImuSample s;
    samples.clear();
    while (more_samples && samples.size() < block) {
      more_samples = imu.next(s);
      if (more_samples) samples.push_back(s);
    }
    if (!samples.empty() && !imu_recording.append(samples.data(), samples.size())) return false;
    block = std::min(2 * block, kMemoizedBlock);
    if (!more_samples) imu_recording.finish();
    const double t_last = more_samples ? samples.back().t : std::numeric_limits<double>::infinity();
    ReferenceSample row;
    while (more_rows) {
      more_rows = reference->next(row);
      if (!more_rows) break;
      rows.push_back(row);
      if (rows.size() == kMemoizedBlock && !append_rows()) return false;
      if (row.t > t_last) break;
    }
    if (!append_rows()) return false;
    if (reference != nullptr && !more_rows) reference_recording->finish();
  }
  return true;
}

}  // namespace

PreparedCalibration prepare_calibration(const CalibrateRequest& o) {
  CalibrationConfig config = io::command_config(o.config, o.model, o.terms);
  // An empty --observe: velocity+attitude, or velocity for a run without a reference.
  const bool observe_given = o.observe.has_value();
  const Observation observe = o.observe.value_or(Observation::velocity_attitude);

  PreparedCalibration r;
  r.run = o.run;
  r.manifest = io::load_run_manifest(o.run);
  const io::RunManifest& manifest = r.manifest;
  r.attitude = attitude_kind(manifest.reference_kind);
  const bool no_reference = r.attitude != AttitudeKind::recorded;
  check_reference(o, manifest, no_reference, observe_given, observe, config);
  // The program (read before the data, so that a malformed one fails fast): its angles' 1-sigma
  // from the manifest, else the config's attitude observation (both the table's attitude accuracy).
  if (r.attitude == AttitudeKind::program) {
    r.program = io::load_program(manifest.program_path, manifest.program_sigma.value_or(config.noise.attitude_observation));
  }
  config.observe = no_reference ? Observation::velocity : observe;
  config.site = manifest.site.position;
  config.gravity = manifest.site.gravity;
  if (o.white_noise) {
    config.noise.gyro_arw = o.white_noise->gyro_arw;
    config.noise.accel_vrw = o.white_noise->accel_vrw;
  }
  if (config.extra_terms.temperature && !manifest.imu_layout.is_default()) {
    io::throw_input_error(o.run, "imu_axes",
                          "the temperature term (--terms temperature) is estimated in the default imu.csv layout only: "
                          "expected no imu_axes or imu_units (convert the file with sinscal import first)");
  }
  set_read_options(r, o.allow_gaps);
  r.layout = calibration_layout(config);
  r.filter_config = in_body_axes(config, manifest.imu_layout);
  r.config = std::move(config);
  r.candidates = load_candidates(o.candidate_configs);
  return r;
}

CalibrationSources::CalibrationSources(const PreparedCalibration& run, ScanOrder order)
    : files_{run.manifest.imu_path, run.manifest.reference_path, run.manifest.imu, run.manifest.reference,
             run.manifest.imu_layout, run.nominal_interval},
      csv_imu_(run.manifest.imu_path, run.imu_options),
      imu_b_(csv_imu_, run.manifest.imu_layout, run.nominal_interval, run.manifest.imu_path),
      // Each file is parsed once: the scan's first read keeps the samples for the scan's second read
      // and the passes (runs/memoized_source.hpp), within kMemoizedBytes per file.
      memoized_imu_(run.manifest.imu_layout.is_default() ? static_cast<ImuSource&>(csv_imu_) : imu_b_,
                    kMemoizedBytes / sizeof(ImuSample)),
      csv_reference_(open_reference(run)) {
  if (run.config.extra_terms.temperature && !csv_imu_.has_temperature_column()) {
    io::throw_input_error(run.manifest.imu_path, "line 1",
                          "the temperature term (--terms temperature) needs the IMU temperature: expected the header " +
                              std::string(io::kImuCsvTemperatureHeader) + " (a temp_c column in degC)");
  }
  const EarthTerms earth = earth_terms(run.config.gravity, run.config.site, Vector3::Zero());
  const GlitchScanSite site{-earth.g_n.z(), earth.omega_ie_n};
  if (order == ScanOrder::beside_the_passes && prefetch_imu()) {
    // One parse of each file on the worker, the scan after it there; the passes read the
    // recordings meanwhile (within kMemoizedBytes per file, else the serial reads again).
    scan_beside_ = true;
    imu_recording_.emplace(kMemoizedBytes / sizeof(ImuSample));
    imu_recorded_.emplace(*imu_recording_);
    if (csv_reference_) {
      reference_recording_.emplace(kMemoizedBytes / sizeof(ReferenceSample));
      reference_recorded_.emplace(*reference_recording_);
    }
    ImuSource& file_imu = run.manifest.imu_layout.is_default() ? static_cast<ImuSource&>(csv_imu_) : imu_b_;
    scan_thread_ = std::thread([this, &file_imu, site, config = run.config.glitches] {
      parse_and_scan(file_imu, csv_reference_.get(), site, config);
    });
    return;
  }
  if (csv_reference_) memoized_reference_.emplace(*csv_reference_, kMemoizedBytes / sizeof(ReferenceSample));
  ReferenceSource* reference = memoized_reference_ ? &*memoized_reference_ : nullptr;
  // The glitch pre-scan (runs/glitch_scan.hpp): the passes read the spikes replaced and the bad
  // reference rows excluded.
  {
    // A worker thread parses the IMU file ahead of the scan, as in the passes.
    std::optional<PrefetchingImuSource> scan_ahead;
    if (prefetch_imu()) scan_ahead.emplace(memoized_imu_);
    glitches_ = scan_glitches(scan_ahead ? static_cast<ImuSource&>(*scan_ahead) : memoized_imu_, reference, files_,
                              site, run.config.glitches);
  }
  repaired_imu_.emplace(memoized_imu_, glitches_);
  if (reference) kept_reference_.emplace(*reference, glitches_);
  // Worker threads read the streams ahead, so that parsing the files overlaps the filter: the IMU
  // stream given a second CPU, the reference too given a third (on two CPUs a third busy thread
  // takes turns with the filter's: slower, docs/benchmarks.md).
  if (prefetch_imu()) imu_ahead_.emplace(*repaired_imu_);
  if (kept_reference_ && prefetch_reference()) reference_ahead_.emplace(*kept_reference_);
}

CalibrationSources::~CalibrationSources() {
  if (scan_thread_.joinable()) scan_thread_.join();
}

void CalibrationSources::parse_and_scan(ImuSource& imu, ReferenceSource* reference, const GlitchScanSite& site,
                                        const GlitchConfig& config) {
  SharedReferenceRecording* reference_recording = reference_recording_ ? &*reference_recording_ : nullptr;
  bool parsed = false;
  try {
    parsed = parse_into(imu, reference, *imu_recording_, reference_recording);
  } catch (...) {
    // A CSV error: the serial reads (CalibrationSources(run)) meet the first one in file order.
  }
  if (!parsed) {
    imu_recording_->abandon();
    if (reference_recording) reference_recording->abandon();
    return;
  }
  recordings_kept_ = true;
  try {
    SharedImuReader imu_reader(*imu_recording_);
    std::optional<SharedReferenceReader> reference_reader;
    if (reference_recording) reference_reader.emplace(*reference_recording);
    glitches_ = scan_glitches(imu_reader, reference_reader ? &*reference_reader : nullptr, files_, site, config);
  } catch (...) {
    scan_error_ = std::current_exception();
  }
}

bool CalibrationSources::finish_scan() {
  if (!scan_beside_) return true;
  if (!scan_finished_) {
    scan_thread_.join();
    scan_finished_ = true;
    // The repaired streams over the recordings' readers (a pass rewinds them first; passes beside
    // the scan still reading the readers keep reading them).
    if (recordings_kept_ && !scan_error_) {
      repaired_imu_.emplace(*imu_recorded_, glitches_);
      if (reference_recorded_) kept_reference_.emplace(*reference_recorded_, glitches_);
    }
  }
  if (!recordings_kept_) return false;
  if (scan_error_) std::rethrow_exception(scan_error_);
  return true;
}

ImuSource& CalibrationSources::imu() {
  if (imu_ahead_) return *imu_ahead_;
  if (repaired_imu_) return *repaired_imu_;
  return *imu_recorded_;
}

ReferenceSource* CalibrationSources::reference() {
  if (reference_ahead_) return &*reference_ahead_;
  if (kept_reference_) return &*kept_reference_;
  return reference_recorded_ ? &*reference_recorded_ : nullptr;
}

namespace {

// The filter's errors as the run's: InputError naming the file at fault; any other error as it is.
[[noreturn]] void throw_estimate_error(const PreparedCalibration& run, const CalibrationSources& sources,
                                       const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const ReferenceCoverageError& e) {
    // A reference that does not cover the IMU data is the reference file's fault.
    throw io::InputError(run.manifest.reference_path + ": " + std::string(e.what()));
  } catch (const NoRestInterval& e) {
    throw io::InputError(run.manifest.imu_path + ": " + std::string(e.what()) +
                         no_rest_hint(e, run.filter_config.rest_detection));
  } catch (const std::invalid_argument& e) {
    // Data the filter cannot use.
    throw io::InputError(run.manifest.imu_path + ": " + std::string(e.what()));
  } catch (const FilterDivergence& e) {
    std::string hint;
    const GapReport& gaps = sources.imu_file().gaps();
    if (gaps.count > 0) {
      // A bridged gap of missing samples loses their increments: a velocity jump of g * gap.
      std::ostringstream text;
      text << " (the IMU data have " << gaps.count << " bridged gap(s), the first ending at t = " << gaps.first_gap_time
           << " s: the increments of missing samples are lost)";
      hint = text.str();
    }
    std::string what = e.what();
    if (const auto* misfit = dynamic_cast<const CalibrationMisfit*>(&e)) {
      what = io::misfit_message(misfit->diagnosis());  // the sentence with the cause and its remedy
      hint += fitting_config_hint(*misfit, run.candidates);
    }
    throw io::InputError(run.run + ": calibration failed, nothing written: " + what + hint);
  }
}

// The config reported: the run's (initial estimates in the IMU's axes), without a reference
// attitude the one the filter ran with (no_reference_filter_config).
CalibrationConfig reported_config(const PreparedCalibration& run, const std::optional<NoReferenceAlignment>& alignment) {
  return alignment ? no_reference_filter_config(run.config, *alignment) : run.config;
}

// Thrown by the history sink of the passes beside the scan when the scan did not find the data clean.
struct ScanNotClean {};

}  // namespace

CalibrationEstimate estimate_calibration(const PreparedCalibration& run, CalibrationSources& sources,
                                         const std::function<void(const HistoryRecord&)>& on_history) {
  CalibrationEstimate estimate;
  // The bad reference rows' spans are observed by no attitude.
  CalibrationConfig filter_config = run.filter_config;
  filter_config.attitude_exclusions = attitude_exclusions(sources.glitches());
  try {
    estimate.result = run_filter(run, filter_config, sources, estimate.alignment, on_history);
  } catch (...) {
    throw_estimate_error(run, sources, std::current_exception());
  }
  estimate.config = reported_config(run, estimate.alignment);
  return estimate;
}

std::optional<CalibrationEstimate> estimate_beside_scan(const PreparedCalibration& run, CalibrationSources& sources,
                                                        bool history_wanted,
                                                        const std::function<void(const HistoryRecord&)>& on_history,
                                                        bool& read_again) {
  read_again = false;
  // A history record is given out only once the scan found the data clean (the passes are then kept).
  bool cleared = false;
  const std::function<void(const HistoryRecord&)> after_clean_scan = [&](const HistoryRecord& h) {
    if (!cleared && (!sources.finish_scan() || !sources.glitches().empty())) throw ScanNotClean{};
    cleared = true;
    on_history(h);
  };
  CalibrationEstimate estimate;
  // No glitch, so no attitude exclusion (attitude_exclusions of none).
  CalibrationConfig filter_config = run.filter_config;
  filter_config.attitude_exclusions.clear();
  std::exception_ptr filter_error;
  try {
    estimate.result = run_filter(run, filter_config, sources, estimate.alignment,
                                 history_wanted ? after_clean_scan : on_history);
  } catch (const ScanNotClean&) {
  } catch (const RecordingAbandoned&) {
  } catch (...) {
    filter_error = std::current_exception();  // raised if the scan finds the data clean
  }
  // The scan's outcome first (its errors come before the filter's, as in the serial order).
  if (!sources.finish_scan()) {
    read_again = true;
    return std::nullopt;
  }
  if (!sources.glitches().empty()) return std::nullopt;
  if (filter_error) throw_estimate_error(run, sources, filter_error);
  estimate.config = reported_config(run, estimate.alignment);
  return estimate;
}

CalibrationOutputs::CalibrationOutputs(const std::string& result_path, const std::string& history_path,
                                       const std::string& innovations_path,
                                       const std::vector<std::string>& state_names) {
  if (!history_path.empty()) history_ = std::make_unique<io::HistoryWriter>(history_path, state_names);
  if (!innovations_path.empty()) innovations_.emplace(innovations_path);
  if (!result_path.empty()) result_ = std::make_unique<io::AtomicFileWriter>(result_path);
}

void CalibrationOutputs::history(const HistoryRecord& record) {
  if (history_) history_->write(record);
  if (innovations_) innovations_->write(record);
}

void CalibrationOutputs::commit(const nlohmann::json& result) {
  if (result_) {
    result_->stream() << io::dump_json(result);
    result_->commit();
  }
  if (history_) history_->commit();
  if (innovations_) innovations_->commit();
}

std::vector<GlitchReport> report_glitches(const std::vector<Glitch>& glitches, const GlitchScanFiles& files,
                                          const std::function<void(const GlitchReport&)>& on_glitch) {
  std::vector<GlitchReport> reports;
  for (const Glitch& g : glitches) {
    reports.push_back(glitch_report(g, files));
    if (on_glitch) on_glitch(reports.back());
  }
  return reports;
}

CalibrateOutcome report_calibration(const PreparedCalibration& run, const CalibrationSources& sources,
                                    CalibrationEstimate estimate, std::vector<GlitchReport> glitches,
                                    const std::function<void(const GlitchReport&)>& on_glitch) {
  const io::RunManifest& manifest = run.manifest;
  const io::ImuLayout& imu_layout = manifest.imu_layout;
  const CsvImuSource& imu = sources.imu_file();
  CalibrationResult& result = estimate.result;
  // Parameters in the IMU's own axes (io/imu_layout.hpp), states named in those axes.
  io::ResultStateNames names;
  if (!imu_layout.default_axes()) {
    std::vector<std::string> imu_names;
    try {
      result = io::calibration_result_in_imu_axes(result, imu_layout.C_b_imu, imu_names);
    } catch (const std::invalid_argument& e) {
      io::throw_input_error(run.run, "imu_axes", e.what());
    }
    names = state_names_in_imu_axes(result.layout, std::move(imu_names), imu_layout.C_b_imu);
  }
  CalibrateOutcome outcome;
  outcome.info.manifest = run.run;
  outcome.info.imu_file = manifest.imu;
  outcome.info.reference_file = manifest.reference;
  outcome.info.imu_rate_hz = imu.nominal_interval() ? 1.0 / *imu.nominal_interval() : 0.0;
  outcome.info.temperature = imu.temperature();
  outcome.info.manifest_temperature_c = manifest.temperature_c;
  outcome.info.reference_kind = io::to_string(manifest.reference_kind);
  outcome.info.alignment = estimate.alignment;
  outcome.json = io::calibration_result_to_json(result, estimate.config, outcome.info, names);
  for (const NavigationReset& reset : result.navigation_resets) {
    glitches.push_back(glitch_report(reset, sources.files()));
    if (on_glitch) on_glitch(glitches.back());
  }
  outcome.json["glitches"] = glitches_to_json(glitches);
  if (!imu_layout.is_default()) {
    io::write_imu_layout(imu_layout, outcome.json["run"]);
    outcome.json["run"]["parameter_axes"] = "imu";
  }
  outcome.config = std::move(estimate.config);
  outcome.result = std::move(result);
  outcome.alignment = estimate.alignment;
  outcome.no_reference = run.attitude != AttitudeKind::recorded;
  outcome.imu_path = manifest.imu_path;
  outcome.imu_layout = imu_layout;
  outcome.gaps = imu.gaps();
  outcome.glitches = std::move(glitches);
  return outcome;
}

CalibrateOutcome calibrate_run(const CalibrateRequest& request) {
  const PreparedCalibration run = prepare_calibration(request);
  // Open the outputs before the work (the glitch scan reads the whole run) so an unwritable path
  // fails fast; nothing is left behind on failure.
  // The history's states in the IMU's axes, named and signed as the result's (report_calibration).
  const Matrix3& C_b_imu = run.manifest.imu_layout.C_b_imu;
  const io::StateMapInImuAxes axes = io::state_map_in_imu_axes(run.layout, C_b_imu);
  CalibrationOutputs outputs(request.out, request.history, request.innovations, axes.names);
  const std::function<void(const HistoryRecord&)> on_history = [&](const HistoryRecord& h_b) {
    const HistoryRecord h = run.manifest.imu_layout.default_axes() ? h_b : io::history_record_in_imu_axes(h_b, axes);
    outputs.history(h);
    if (request.on_history) request.on_history(h);
  };
  // The passes beside the glitch scan (given two CPUs), made again after it if it finds glitches,
  // and the files read again the serial way after a CSV error (which then raises the first one).
  auto sources = std::make_unique<CalibrationSources>(run, ScanOrder::beside_the_passes);
  std::optional<CalibrationEstimate> estimate;
  if (sources->scan_pending()) {
    const bool history_wanted = !request.history.empty() || !request.innovations.empty() || request.on_history;
    bool read_again = false;
    estimate = estimate_beside_scan(run, *sources, history_wanted, on_history, read_again);
    if (read_again) {
      sources.reset();
      sources = std::make_unique<CalibrationSources>(run);
    }
  }
  std::vector<GlitchReport> glitches = report_glitches(sources->glitches(), sources->files(), request.on_glitch);
  if (!estimate) estimate = estimate_calibration(run, *sources, on_history);
  CalibrateOutcome outcome =
      report_calibration(run, *sources, std::move(*estimate), std::move(glitches), request.on_glitch);
  outputs.commit(outcome.json);
  return outcome;
}

}  // namespace sinscal::runs
