#include "sinscal/runs/calibrate_run.hpp"

#include <limits>
#include <map>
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
#include "sinscal/runs/glitch_scan.hpp"
#include "sinscal/runs/memoized_source.hpp"
#include "sinscal/runs/prefetching_source.hpp"

namespace sinscal::runs {

namespace {

// Memory for the samples of one file kept after the first read (MemoizedSource): 256 MiB, 4.8
// million IMU samples (13 hours at 100 Hz, 80 min at 1 kHz); a longer file is parsed in every pass,
// so the memory of calibrate is bounded whatever the run length.
constexpr std::size_t kMemoizedBytes = std::size_t{256} << 20;

// The lower-triangular model with reordered IMU axes: its states in the IMU's axes are other entries
// than the layout's (calibration_result_in_imu_axes), so the result names them as they are.
// The common and differential misalignment directions are then b's (the filter's states in b
// order): renamed to the IMU axis along the same line.
void rename_states(nlohmann::json& j, const std::vector<std::string>& from, const std::vector<std::string>& to,
                   const Matrix3& C_b_imu) {
  std::map<std::string, std::string> renamed;
  for (std::size_t i = 0; i < from.size(); ++i) renamed[from[i]] = to[i];
  const char* axes = "xyz";
  for (int b = 0; b < 3; ++b) {
    const int i = imu_axis_along_b(C_b_imu, b).axis;
    for (const char* kind : {"common", "differential"}) {
      renamed[std::string(kind) + " misalignment " + axes[b]] = std::string(kind) + " misalignment " + axes[i];
    }
  }
  const auto rename = [&](nlohmann::json& name) {
    const auto found = renamed.find(name.get<std::string>());
    if (found != renamed.end()) name = found->second;
  };
  for (nlohmann::json& name : j["covariance"]["states"]) rename(name);
  nlohmann::json states = nlohmann::json::object();
  for (const auto& [name, value] : j["state_estimate"].items()) {
    const auto found = renamed.find(name);
    states[found != renamed.end() ? found->second : name] = value;
  }
  j["state_estimate"] = states;
  nlohmann::json& observability = j["observability"];
  for (nlohmann::json& d : observability["directions"]) rename(d["name"]);
  for (nlohmann::json& name : observability["unobservable"]) rename(name);
  for (nlohmann::json& name : observability["weak"]) rename(name);
}

// For priors too tight: the first candidate config whose priors hold the estimates the run reached
// within kFittingPriorSigma (a lower bound of what the IMU needs: tight priors hold the estimates back).
std::string fitting_config_hint(const CalibrationMisfit& misfit, const std::vector<std::string>& candidates) {
  constexpr double kFittingPriorSigma = 3.0;  // [sigma] inside the prior's 3-sigma range
  if (misfit.cause() != MisfitCause::prior_too_tight) return "";
  for (const std::string& path : candidates) {
    CalibrationConfig candidate;
    try {
      io::load_calibration_config(path, candidate);
    } catch (const std::exception&) {
      continue;  // an unreadable candidate is no suggestion
    }
    const double excursion = largest_prior_excursion(misfit.change(), candidate.prior.gyro, candidate.prior.accel);
    if (excursion <= kFittingPriorSigma) {
      std::ostringstream hint;
      hint.precision(3);
      hint << "; the priors of " << path << " hold this run's estimates within " << excursion
           << " sigma: try --config " << path;
      return hint.str();
    }
  }
  return "; none of the shipped configs' priors hold this run's estimates: widen the config's \"prior\"";
}

}  // namespace

CalibrateOutcome calibrate_run(const CalibrateRequest& o) {
  CalibrationConfig config = io::command_config(o.config, o.model, o.terms);
  // An empty --observe: velocity+attitude, or velocity for a run without a reference.
  const bool observe_given = o.observe.has_value();
  const Observation observe = o.observe.value_or(Observation::velocity_attitude);

  const io::RunManifest manifest = io::load_run_manifest(o.run);
  // The filter works in b; a config's initial estimates are in the IMU's own axes (as results are).
  const io::ImuLayout& imu_layout = manifest.imu_layout;
  const Matrix3& C_b_imu = imu_layout.C_b_imu;
  const bool program_reference = manifest.reference_kind == io::ReferenceKind::program;
  const bool no_reference = manifest.reference_kind == io::ReferenceKind::none || program_reference;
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
  // The program (read before the data, so that a malformed one fails fast): its angles' 1-sigma
  // from the manifest, else the config's attitude observation (both the table's attitude accuracy).
  std::optional<TableProgram> program;
  if (program_reference) {
    program = io::load_program(manifest.program_path, manifest.program_sigma.value_or(config.noise.attitude_observation));
  }
  config.observe = no_reference ? Observation::velocity : observe;
  config.site = manifest.site.position;
  config.gravity = manifest.site.gravity;
  if (o.white_noise) {
    config.noise.gyro_arw = o.white_noise->gyro_arw;
    config.noise.accel_vrw = o.white_noise->accel_vrw;
  }

  // The manifest's rate as the IMU's nominal interval [s] (none: the file's first interval).
  const std::optional<double> nominal_interval =
      manifest.rate_hz ? std::optional<double>(1.0 / *manifest.rate_hz) : std::nullopt;
  io::TimeSeriesOptions imu_options;
  imu_options.nominal_interval = nominal_interval;
  if (o.allow_gaps) imu_options.gap_tolerance = std::numeric_limits<double>::infinity();
  io::TimeSeriesOptions ref_options;
  ref_options.gap_tolerance = std::numeric_limits<double>::infinity();  // reference may be decimated / irregular

  // Open the outputs before the work (the glitch scan reads the whole run) so an unwritable path
  // fails fast; nothing is left behind on failure.
  const StateLayout layout = calibration_layout(config);
  std::unique_ptr<io::HistoryWriter> history;
  if (!o.history.empty()) history = std::make_unique<io::HistoryWriter>(o.history, layout);
  std::optional<io::InnovationWriter> innovations;
  if (!o.innovations.empty()) innovations.emplace(o.innovations);
  std::optional<io::AtomicFileWriter> result_file;
  if (!o.out.empty()) result_file.emplace(o.out);

  CsvImuSource imu(manifest.imu_path, imu_options);
  io::BodyAxesImuSource imu_b(imu, imu_layout, nominal_interval, manifest.imu_path);
  // Each file is parsed once: the scan's first read keeps the samples for the scan's second read
  // and the passes (runs/memoized_source.hpp), within kMemoizedBytes per file.
  MemoizedImuSource imu_source(imu_layout.is_default() ? static_cast<ImuSource&>(imu) : imu_b,
                               kMemoizedBytes / sizeof(ImuSample));
  CalibrationConfig filter_config = config;
  if (!imu_layout.default_axes()) {
    filter_config.initial.gyro = triad_errors_in_body_axes(config.initial.gyro, C_b_imu);
    filter_config.initial.accel = triad_errors_in_body_axes(config.initial.accel, C_b_imu);
    filter_config.initial.extra = imu_extra_in_body_axes(config.initial.extra, C_b_imu);
  }
  std::unique_ptr<ReferenceSource> reference;
  if (manifest.reference_kind == io::ReferenceKind::quaternion) {
    reference = std::make_unique<CsvReferenceSource>(manifest.reference_path, ref_options);
  } else if (manifest.reference_kind == io::ReferenceKind::gimbal_angles) {
    validate(*config.turntable);
    reference = std::make_unique<CsvGimbalReferenceSource>(manifest.reference_path, ref_options, *config.turntable);
  }
  std::optional<MemoizedReferenceSource> memoized_reference;
  if (reference) memoized_reference.emplace(*reference, kMemoizedBytes / sizeof(ReferenceSample));
  ReferenceSource* reference_source = memoized_reference ? &*memoized_reference : nullptr;
  // The glitch pre-scan (runs/glitch_scan.hpp): the passes read the spikes replaced and the bad
  // reference rows excluded.
  GlitchScanFiles glitch_files{manifest.imu_path, manifest.reference_path, manifest.imu, manifest.reference, imu_layout,
                               nominal_interval};
  const EarthTerms earth = earth_terms(config.gravity, config.site, Vector3::Zero());
  const std::vector<Glitch> glitches = [&] {
    // A worker thread parses the IMU file ahead of the scan, as in the passes.
    std::optional<PrefetchingImuSource> imu_ahead;
    if (prefetch_imu()) imu_ahead.emplace(imu_source);
    return scan_glitches(imu_ahead ? static_cast<ImuSource&>(*imu_ahead) : imu_source, reference_source, glitch_files,
                         GlitchScanSite{-earth.g_n.z(), earth.omega_ie_n}, config.glitches);
  }();
  std::vector<GlitchReport> glitch_reports;
  for (const Glitch& g : glitches) glitch_reports.push_back(glitch_report(g, glitch_files));
  if (o.on_glitch) {
    for (const GlitchReport& r : glitch_reports) o.on_glitch(r);
  }
  RepairedImuSource repaired_imu(imu_source, glitches);
  filter_config.attitude_exclusions = attitude_exclusions(glitches);
  std::unique_ptr<ReferenceSource> kept_reference;
  if (reference_source) kept_reference = std::make_unique<ExcludingReferenceSource>(*reference_source, glitches);
  // Worker threads read the streams ahead, so that parsing the files overlaps the filter: the IMU
  // stream given a second CPU, the reference too given a third (on two CPUs a third busy thread
  // takes turns with the filter's: slower, docs/benchmarks.md).
  std::optional<PrefetchingImuSource> imu_ahead;
  std::optional<PrefetchingReferenceSource> reference_ahead;
  if (prefetch_imu()) imu_ahead.emplace(repaired_imu);
  if (kept_reference && prefetch_reference()) reference_ahead.emplace(*kept_reference);
  ImuSource& filter_imu = imu_ahead ? static_cast<ImuSource&>(*imu_ahead) : repaired_imu;

  CalibrationResult result;
  std::optional<NoReferenceAlignment> alignment;
  const auto on_history = [&](const HistoryRecord& h) {
    if (history) history->write(h);
    if (innovations) innovations->write(h);
    if (o.on_history) o.on_history(h);
  };
  try {
    if (program_reference) {
      NoReferenceAlignment found;
      std::vector<CommandedTransition> transitions;
      try {
        result = calibrate_with_program(filter_config, filter_imu, *program, &found, &transitions, on_history);
      } catch (const ProgramMismatch& e) {
        std::ostringstream where;
        where << "steps[" << e.step() << "]";
        io::throw_input_error(manifest.program_path, where.str(),
                              "at t = " + io::format_significant(e.t(), 10) + " s in " + manifest.imu + ": " + e.what());
      }
      alignment = found;
      config = no_reference_filter_config(config, found);
    } else if (no_reference) {
      NoReferenceAlignment found;
      result = calibrate_without_reference(filter_config, filter_imu, &found, on_history);
      alignment = found;
      config = no_reference_filter_config(config, found);
    } else {
      result = calibrate(filter_config, filter_imu,
                         reference_ahead ? static_cast<ReferenceSource&>(*reference_ahead) : *kept_reference,
                         on_history);
    }
  } catch (const ReferenceCoverageError& e) {
    // A reference that does not cover the IMU data is the reference file's fault.
    throw io::InputError(manifest.reference_path + ": " + std::string(e.what()));
  } catch (const std::invalid_argument& e) {
    // Data the filter cannot use.
    throw io::InputError(manifest.imu_path + ": " + std::string(e.what()));
  } catch (const FilterDivergence& e) {
    std::string hint;
    if (imu.gaps().count > 0) {
      // A bridged gap of missing samples loses their increments: a velocity jump of g * gap.
      std::ostringstream gaps;
      gaps << " (the IMU data have " << imu.gaps().count << " bridged gap(s), the first ending at t = "
           << imu.gaps().first_gap_time << " s: the increments of missing samples are lost)";
      hint = gaps.str();
    }
    std::string what = e.what();
    if (const auto* misfit = dynamic_cast<const CalibrationMisfit*>(&e)) {
      what = io::misfit_message(misfit->diagnosis());  // the sentence with the cause and its remedy
      hint += fitting_config_hint(*misfit, o.candidate_configs);
    }
    throw io::InputError(o.run + ": calibration failed, nothing written: " + what + hint);
  }

  // Parameters in the IMU's own axes (io/imu_layout.hpp), states renamed where their names change.
  std::vector<std::string> imu_state_names = result.layout.names();
  if (!imu_layout.default_axes()) {
    try {
      result = io::calibration_result_in_imu_axes(result, C_b_imu, imu_state_names);
    } catch (const std::invalid_argument& e) {
      io::throw_input_error(o.run, "imu_axes", e.what());
    }
  }

  CalibrateOutcome outcome;
  outcome.info.manifest = o.run;
  outcome.info.imu_file = manifest.imu;
  outcome.info.reference_file = manifest.reference;
  outcome.info.imu_rate_hz = imu.nominal_interval() ? 1.0 / *imu.nominal_interval() : 0.0;
  outcome.info.temperature = imu.temperature();
  outcome.info.manifest_temperature_c = manifest.temperature_c;
  outcome.info.reference_kind = io::to_string(manifest.reference_kind);
  outcome.info.alignment = alignment;
  outcome.json = io::calibration_result_to_json(result, config, outcome.info);
  for (const Glitch& reset : result.navigation_resets) {
    glitch_reports.push_back(glitch_report(reset, glitch_files));
    if (o.on_glitch) o.on_glitch(glitch_reports.back());
  }
  outcome.json["glitches"] = glitches_to_json(glitch_reports);
  if (imu_state_names != result.layout.names()) rename_states(outcome.json, result.layout.names(), imu_state_names, C_b_imu);
  if (!imu_layout.is_default()) {
    io::write_imu_layout(imu_layout, outcome.json["run"]);
    outcome.json["run"]["parameter_axes"] = "imu";
  }
  if (result_file) {
    result_file->stream() << io::dump_json(outcome.json);
    result_file->commit();
  }
  if (history) history->commit();
  if (innovations) innovations->commit();

  outcome.config = config;
  outcome.result = std::move(result);
  outcome.alignment = alignment;
  outcome.no_reference = no_reference;
  outcome.imu_path = manifest.imu_path;
  outcome.imu_layout = imu_layout;
  outcome.gaps = imu.gaps();
  outcome.glitches = std::move(glitch_reports);
  return outcome;
}

}  // namespace sinscal::runs
