// sinscal calibrate RUN.json --out RESULT.json [--history HISTORY.csv]
//   [--observe velocity|velocity+attitude] [--model full|lower-triangular|misalignment]
//   [--config CAL.json] [--terms LIST] [--truth TRUTH.json] [--noise NOISE.json|run] [--allow-gaps] [--quiet]
// --terms size-effect,quadratic-scale-factor,g-sensitivity,time-offset,table-lever-arm,temperature (or all: the
// four IMU terms, none; the optional model terms docs/formats.md "Optional model terms") turns on the real-data terms (docs/calibration.md); it replaces the
// config file's "terms".
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

#include "calibration_options.hpp"
#include "commands.hpp"
#include "shipped_files.hpp"
#include "engineering_units.hpp"
#include "measured_noise.hpp"
#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/no_reference.hpp"
#include "sinscal/filter/table_lever_arm.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/calibration_result.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/temperature_coefficients_json.hpp"
#include "sinscal/io/misfit_text.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/term_names.hpp"
#include "sinscal/runs/calibrate_run.hpp"
#include "sinscal/runs/calibration_sources.hpp"

namespace sinscal::cli {

namespace {

// The shipped calibration configs (data/configs): --config takes them by name, and a failing run's
// hint compares the data with each.
const std::vector<std::string>& shipped_configs() {
  static const std::vector<std::string> names = {"navigation_grade", "tactical_grade", "mems_grade"};
  return names;
}

std::string shipped_config_names() {
  std::string text;
  for (const std::string& name : shipped_configs()) text += (text.empty() ? "" : ", ") + name;
  return text;
}

// --config NAME that is neither a file nor a shipped config (a bare word: a misspelt name, not a
// missing CAL.json, which stays a file error): the message lists the shipped names.
std::string known_config_name(const std::string& value) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path path(value);
  if (value.empty() || fs::exists(path, ec) || path.has_parent_path() || path.has_extension()) return {};
  return "no file \"" + value + "\" and no shipped config of that name (shipped: " + shipped_config_names() + ")";
}

// The command's options: the request, filled directly, and what only the command uses.
struct CalibrateCommand {
  runs::CalibrateRequest request;
  std::string truth;  // TRUTH.json; empty: no comparison
  std::string noise;  // NOISE.json of sinscal noise, or "run"; empty: the config's white noise
  bool quiet = false;
};

// The parameter rows of the table: name, estimate, sigma, truth (SI).
struct Row {
  std::string label;
  EngineeringUnit unit;
  double estimate;
  double sigma;
  std::optional<double> truth;
};

std::vector<Row> table_rows(const ImuParameters& estimate, const ImuParameters& sigma,
                            const std::optional<ImuParameters>& truth, InstallationModel model, const Matrix3& C_b_imu) {
  // The b axis of IMU axis i (the lower-triangular model holds b's upper entries at zero).
  const auto b_axis = [&](int i) {
    int b = 0;
    while (C_b_imu(b, i) == 0.0) ++b;
    return b;
  };
  std::vector<Row> rows;
  const char* axes = "xyz";
  const auto triad = [&](const std::string& sensor, const TriadErrors& e, const TriadErrors& s,
                         const TriadErrors* t) {
    const Quantity bias = sensor == "gyro" ? Quantity::gyro_bias : Quantity::accelerometer_bias;
    for (int i = 0; i < 3; ++i) {
      rows.push_back({sensor + " bias " + axes[i], engineering_unit(bias), e.bias(i), s.bias(i),
                      t ? std::optional<double>(t->bias(i)) : std::nullopt});
    }
    for (int i = 0; i < 3; ++i) {
      rows.push_back({sensor + " scale factor " + axes[i], engineering_unit(Quantity::scale_factor),
                      e.scale_factor_error(i), s.scale_factor_error(i),
                      t ? std::optional<double>(t->scale_factor_error(i)) : std::nullopt});
    }
    for (const auto& [i, j] : kInstallationEntries) {
      if (triad_installation_model(model, sensor != "gyro") == InstallationModel::lower_triangular &&
          b_axis(i) < b_axis(j)) {
        continue;  // held at zero
      }
      rows.push_back({sensor + " dC(" + std::to_string(i) + "," + std::to_string(j) + ")",
                      engineering_unit(Quantity::installation), e.installation(i, j), s.installation(i, j),
                      t ? std::optional<double>(t->installation(i, j)) : std::nullopt});
    }
  };
  triad("gyro", estimate.gyro, sigma.gyro, truth ? &truth->gyro : nullptr);
  triad("accel", estimate.accelerometer, sigma.accelerometer, truth ? &truth->accelerometer : nullptr);
  return rows;
}

// Rows of the real-data terms of the layout, named as their states.
void add_extra_rows(std::vector<Row>& rows, const CalibrationResult& result, const std::optional<ImuExtraErrors>& truth) {
  const StateLayout& layout = result.layout;
  Eigen::VectorXd estimate = Eigen::VectorXd::Zero(layout.size());
  Eigen::VectorXd sigma = Eigen::VectorXd::Zero(layout.size());
  Eigen::VectorXd truth_state = Eigen::VectorXd::Zero(layout.size());
  imu_extra_to_state(layout, result.extra_estimate, estimate);
  imu_extra_to_state(layout, result.extra_sigma, sigma);
  if (truth) imu_extra_to_state(layout, *truth, truth_state);
  for (const StateGroup& group : layout.groups()) {
    if (!is_imu_extra_group(group.name)) continue;
    for (int c = 0; c < group.size; ++c) {
      const int i = group.offset + c;
      const std::string& name = group.names[static_cast<std::size_t>(c)];
      const std::size_t dot = name.find('.');
      rows.push_back({dot == std::string::npos ? name : name.substr(dot + 1), engineering_unit(group.quantity), estimate(i), sigma(i),
                      truth ? std::optional<double>(truth_state(i)) : std::nullopt});
    }
  }
}

// Rows of an estimated table lever arm (mm), truth from truth.json's "table_lever_arm".
void add_table_lever_arm_rows(std::vector<Row>& rows, const CalibrationResult& result, const std::optional<Vector3>& truth) {
  const StateGroup* group = result.layout.find_group(kTableLeverArmGroup);
  if (group == nullptr) return;
  for (int i = 0; i < 3; ++i) {
    const std::string& name = group->names[static_cast<std::size_t>(i)];
    rows.push_back({name, engineering_unit(group->quantity), result.table_lever_arm(i), result.table_lever_arm_sigma(i),
                    truth ? std::optional<double>((*truth)(i)) : std::nullopt});
  }
}

// Rows of the temperature coefficients (--terms temperature), named as their states, truth from
// truth.json's "temperature_coefficients" (the simulator's, SI per degC).
void add_temperature_rows(std::vector<Row>& rows, const CalibrationResult& result,
                          const std::optional<TemperatureCoefficients>& truth) {
  const StateLayout& layout = result.layout;
  if (!has_temperature_groups(layout)) return;
  Eigen::VectorXd truth_state = Eigen::VectorXd::Zero(layout.size());
  if (truth) {
    const std::pair<const char*, Vector3> groups[] = {{kGyroBiasTemperatureGroup, truth->gyro.bias},
                                                      {kGyroScaleFactorTemperatureGroup, truth->gyro.scale_factor_error},
                                                      {kAccelBiasTemperatureGroup, truth->accelerometer.bias},
                                                      {kAccelScaleFactorTemperatureGroup, truth->accelerometer.scale_factor_error}};
    for (const auto& [name, value] : groups) truth_state.segment<3>(layout.find_group(name)->offset) = value;
  }
  for (const StateGroup& group : layout.groups()) {
    if (group.name != kGyroBiasTemperatureGroup && group.name != kGyroScaleFactorTemperatureGroup &&
        group.name != kAccelBiasTemperatureGroup && group.name != kAccelScaleFactorTemperatureGroup) {
      continue;
    }
    for (int c = 0; c < group.size; ++c) {
      const int i = group.offset + c;
      rows.push_back({group.names[static_cast<std::size_t>(c)], engineering_unit(group.quantity), result.state_estimate(i),
                      std::sqrt(std::max(result.covariance(i, i), 0.0)),
                      truth ? std::optional<double>(truth_state(i)) : std::nullopt});
    }
  }
}

void print_table(std::ostream& out, const std::vector<Row>& rows, bool with_truth) {
  // 22 wide (the SPEC rows); wider when a real-data term's name needs it.
  int label_width = 22;
  for (const Row& r : rows) label_width = std::max(label_width, static_cast<int>(r.label.size()) + 2);
  out << std::left << std::setw(label_width) << "parameter" << std::setw(8) << "unit" << std::right << std::setw(13)
      << "estimate" << std::setw(12) << "1-sigma";
  if (with_truth) out << std::setw(13) << "truth" << std::setw(12) << "error" << std::setw(10) << "err/sigma";
  out << "\n";
  std::size_t within = 0;
  for (const Row& r : rows) {
    const double k = 1.0 / r.unit.si_per_unit;
    out << std::left << std::setw(label_width) << r.label << std::setw(8) << r.unit.name << std::right << std::setw(13)
        << io::format_fixed(r.estimate * k, 4) << std::setw(5) << "+-" << std::setw(7)
        << io::format_fixed(r.sigma * k, 4);
    if (with_truth && r.truth) {
      const double err = r.estimate - *r.truth;
      const double ratio = r.sigma > 0.0 ? err / r.sigma : 0.0;
      if (std::abs(ratio) <= 3.0) ++within;
      out << std::setw(13) << io::format_fixed(*r.truth * k, 4) << std::setw(12) << io::format_fixed(err * k, 4)
          << std::setw(10) << io::format_fixed(ratio, 2);
    }
    out << "\n";
  }
  if (with_truth) {
    out << "\n" << within << " of " << rows.size() << " parameters within 3 sigma of the truth\n";
  }
}

// The true values to compare with (--truth), read before the work: a bad file fails first.
struct Truth {
  std::optional<ImuParameters> parameters;
  std::optional<ImuExtraErrors> extra;
  std::optional<Vector3> table_lever_arm;
  std::optional<TemperatureCoefficients> temperature;  // truth.json "temperature_coefficients"
};


Truth load_truth(const std::string& path) {
  Truth truth;
  if (!path.empty()) {
    truth.parameters = io::load_imu_parameters(path);
    truth.extra = io::load_imu_extra(path);
    truth.table_lever_arm = io::load_table_lever_arm(path);
    if (const std::optional<io::LinearTemperatureModel> t = io::load_temperature_coefficients(path)) {
      truth.temperature = t->coefficients;
    }
  }
  return truth;
}

// The warnings on stderr (also with --quiet): bridged gaps and a run that did not converge.
void print_warnings(const std::string& run, const runs::CalibrateOutcome& outcome) {
  const CalibrationResult& result = outcome.result;
  if (outcome.gaps.count > 0) {
    std::cerr << "sinscal: warning: " << outcome.imu_path << ": bridged " << outcome.gaps.count
              << " gap(s) in the time stamps (first ending at t = " << outcome.gaps.first_gap_time
              << " s, longest " << outcome.gaps.longest_gap << " s)\n";
  }
  if (!result.converged) {
    std::cerr << "sinscal: warning: " << run << ": NOT converged after " << result.passes.size()
              << " pass(es) (the last moved an estimate by " << result.passes.back().max_change_sigma
              << " sigma, linearisation bound " << result.passes.back().nonlinearity_sigma
              << "; \"converged\": false in the result): "
              << (result.misfit ? io::not_converged_explanation(*result.misfit) : std::string()) << "\n";
  }
}

// The header: run, options, samples, passes, the last pass's updates and the IMU temperature.
void print_summary(std::ostream& out, const std::string& run, const runs::CalibrateOutcome& outcome) {
  const CalibrationResult& result = outcome.result;
  const PassSummary& last = result.passes.back();
  out << "sinscal calibrate: " << run << "  (observe " << io::observation_name(outcome.config.observe) << ", model "
      << io::installation_model_name(outcome.config.model) << ")\n";
  out << "  " << last.samples + 1 << " IMU samples, " << io::format_fixed(result.t_end - result.t_start, 1) << " s";
  // Without a reference the filter starts at the end of the alignment interval (no_reference.hpp).
  if (outcome.alignment) {
    out << " after the alignment over [" << io::format_fixed(outcome.alignment->alignment_interval.t_begin, 2) << ", "
        << io::format_fixed(outcome.alignment->alignment_interval.t_end, 2) << "] s";
  }
  out << "; " << result.passes.size() << " pass(es), "
      << (result.converged ? "converged" : "NOT converged")
      << "; last pass: " << last.velocity.updates << " velocity / " << last.attitude.updates
      << " attitude updates, rejected " << last.velocity.rejected << " / " << last.attitude.rejected
      << ", NIS per dof " << io::format_fixed(last.velocity.nis_mean, 3) << " / "
      << io::format_fixed(last.attitude.nis_mean, 3) << "\n";
  const io::RunInfo& info = outcome.info;
  if (info.temperature) {
    out << "  IMU temperature " << io::format_fixed(info.temperature->mean, 2) << " degC (min "
        << io::format_fixed(info.temperature->min, 2) << ", max " << io::format_fixed(info.temperature->max, 2)
        << ")\n";
  }
  out << "\n";
}

// A run without a reference: the rest detection and the coarse alignment.
void print_alignment(std::ostream& out, const NoReferenceAlignment& alignment, bool level_from_still_data) {
  const RestDetection& d = alignment.detection;
  // The level of the active mode (rest_detection.hpp): against Earth rate, or against the data's still rate.
  out << "  rest detection (" << (d.thresholds_from_data ? "thresholds from the data" : "the config's thresholds")
      << "): " << (level_from_still_data ? "|omega - omega_still|" : "| |omega| - Omega_ie |") << " <= "
      << io::format_fixed(d.gyro_level_threshold / kDegPerHour, 1)
      << " deg/h, change of f <= " << io::format_fixed(d.accel_change_threshold / kMicroG, 1)
      << " ug; ends trimmed by " << io::format_fixed(d.trim, 2) << " s (intervals in RESULT.json reference.rest_intervals)\n";
  if (level_from_still_data) {
    out << "  omega_still, the data's still rate: " << io::format_fixed(d.still_rate.x() / units::kDeg, 4) << " / "
        << io::format_fixed(d.still_rate.y() / units::kDeg, 4) << " / " << io::format_fixed(d.still_rate.z() / units::kDeg, 4)
        << " deg/s\n";
  }
  out << "  no reference attitude: " << alignment.rest.size() << " rest intervals detected; coarse alignment over ["
      << io::format_fixed(alignment.alignment_interval.t_begin, 2) << ", "
      << io::format_fixed(alignment.alignment_interval.t_end, 2) << "] s, attitude prior E/N/U "
      << io::format_fixed(alignment.attitude_sigma_n.x() / kArcsec, 1) << " / "
      << io::format_fixed(alignment.attitude_sigma_n.y() / kArcsec, 1) << " / "
      << io::format_fixed(alignment.attitude_sigma_n.z() / kArcsec, 1) << " arcsec\n\n";
}

// Without a reference the common rotation of both triads is unobserved, unless a program's body
// turns observed it (CalibrationResult::commanded_program): then the table frame, as with a reference.
bool common_rotation_unobserved(const runs::CalibrateOutcome& outcome) {
  return outcome.no_reference && !outcome.result.commanded_program;
}

// The parameter table, against the truth if given.
void print_parameters(std::ostream& out, const runs::CalibrateOutcome& outcome, const Truth& truth) {
  const CalibrationResult& result = outcome.result;
  const Matrix3& C_b_imu = outcome.imu_layout.C_b_imu;
  std::vector<Row> rows = table_rows(result.estimate, result.sigma, truth.parameters, outcome.config.model, C_b_imu);
  if (common_rotation_unobserved(outcome)) {
    // No data without a reference fix the rotation common to both triads: compare in the
    // accelerometer frame (no_reference.hpp, to_accelerometer_frame), lower triangular in the IMU's axes.
    const AccelerometerFrameComparison frame = in_accelerometer_frame(result, truth.parameters);
    rows = table_rows(frame.estimate, frame.sigma, frame.truth, InstallationModel::gyro_full_accel_lower,
                      Matrix3::Identity());
    out << "  installation in the accelerometer frame (Ka lower triangular; estimate, sigma and truth each rotated)\n\n";
  }
  add_extra_rows(rows, result, truth.extra);
  add_table_lever_arm_rows(rows, result, truth.table_lever_arm);
  add_temperature_rows(rows, result, truth.temperature);
  print_table(out, rows, truth.parameters.has_value());
}

// What the data could not tell (posterior / prior sigma, io::observability_of_result).
void print_observability(std::ostream& out, const runs::CalibrateOutcome& outcome) {
  std::string unobservable;
  std::string weak;
  for (const io::DirectionObservability& d : io::observability_of_result(outcome.result, outcome.config)) {
    const std::string item =
        d.name + " (" + io::format_fixed(d.ratio, 2) + (d.basis == io::ObservabilityBasis::analytic ? ", null space" : "") + ")";
    if (d.verdict == io::Verdict::unobservable) unobservable += (unobservable.empty() ? "" : ", ") + item;
    if (d.verdict == io::Verdict::weak) weak += (weak.empty() ? "" : ", ") + item;
  }
  out << "\nobservability (posterior/prior sigma): ";
  if (unobservable.empty() && weak.empty()) {
    out << "every parameter and misalignment direction observable (ratio <= " << io::format_fixed(io::kWeakRatio, 1)
        << ")\n";
    return;
  }
  if (!unobservable.empty()) {
    out << "\n  unobservable (> " << io::format_fixed(io::kUnobservableRatio, 1) << " or in the null space): " << unobservable;
  }
  if (!weak.empty()) out << "\n  weak (> " << io::format_fixed(io::kWeakRatio, 1) << "): " << weak;
  out << "\n";
  if (common_rotation_unobserved(outcome)) {
    out << "  without a reference attitude the common misalignment of both triads (a rotation of the body frame)\n"
           "  cannot be seen in the zero velocity: it keeps the coarse alignment's prior, the installation\n"
           "  matrices are known only relative to each other\n";
  }
}

int run_calibrate(const CalibrateCommand& command) {
  const Truth truth = load_truth(command.truth);
  runs::CalibrateRequest request = command.request;
  if (!command.noise.empty()) {
    const MeasuredWhiteNoise white = measured_white_noise(command.noise, request.run);
    request.white_noise = NavProcessNoise{white.gyro_arw, white.accel_vrw};
    if (!command.quiet) std::cout << white.description << "\n";
  }
  for (const std::string& name : shipped_configs()) {
    request.candidate_configs.push_back(resolve_shipped_file(name, "configs"));
  }
  // Every glitch on stderr as it is found (also with --quiet: the data were changed).
  request.on_glitch = [](const runs::GlitchReport& glitch) {
    std::cerr << "sinscal: glitch: " << runs::glitch_message(glitch) << "\n";
  };
  const runs::CalibrateOutcome outcome = runs::calibrate_run(request);
  print_warnings(request.run, outcome);
  if (command.quiet) return 0;
  std::ostream& out = std::cout;
  print_summary(out, request.run, outcome);
  if (outcome.alignment) print_alignment(out, *outcome.alignment, outcome.config.rest_detection.level_from_still_data);
  print_parameters(out, outcome, truth);
  print_observability(out, outcome);
  out << "\nwrote " << request.out;
  if (!request.history.empty()) out << " and " << request.history;
  if (!request.innovations.empty()) out << " and " << request.innovations;
  out << "\n";
  return 0;
}

}  // namespace

void add_calibrate_command(CLI::App& app, CommandList& commands) {
  auto command = std::make_shared<CalibrateCommand>();
  runs::CalibrateRequest& request = command->request;
  CLI::App* sub = app.add_subcommand("calibrate", "Replay a turntable run and estimate the IMU errors");
  sub->add_option("RUN", request.run, "Run manifest (run.json)")->required();
  sub->add_option("--out", request.out, "Result parameter file (JSON)")->required();
  sub->add_option("--history", request.history, "Covariance-convergence history (CSV)");
  sub->add_option("--innovations", request.innovations,
                  "Running NIS of the velocity and attitude innovations, one row per history row (CSV, "
                  "docs/formats.md)");
  add_observe_option(*sub, request.observe,
                     "Observations (default velocity+attitude; velocity for a run without a reference)");
  add_model_option(*sub, request.model, "Installation model (default full; gyro-full-accel-lower, alias psins: the gyro full, the accelerometer lower-triangular)");
  sub->add_option("--config", request.config,
                  "Calibration config (noise, priors, passes; JSON), or a shipped one by name: " + shipped_config_names())
      ->transform(shipped_file("configs"))
      ->check(known_config_name);
  add_terms_option(*sub, request.terms,
                   "Real-data and model terms to estimate, replacing the config's \"terms\" (all: the four real-data "
                   "IMU terms; nonlinear: the asymmetry, rate, cubic and cross-coupling terms; temperature: the "
                   "first-order temperature coefficients from imu.csv's temp_c): " + io::imu_extra_term_names());
  sub->add_option("--truth", command->truth, "True parameters (e.g. the simulator's truth.json) to compare with");
  sub->add_option("--noise", command->noise,
                  "filter white noise measured instead of configured: the JSON of sinscal noise, or \"run\" to "
                  "estimate it from the run's dwells (overrides the config's noise.gyro_arw / accel_vrw; the result's "
                  "settings.noise records the values used)")
      ->type_name("NOISE.json|run");
  sub->add_flag("--allow-gaps", request.allow_gaps, "Bridge gaps in the IMU time stamps (with a warning)");
  sub->add_flag("--quiet", command->quiet, "Do not print the result table");
  commands.push_back({sub, [command] { return run_calibrate(*command); }});
}

}  // namespace sinscal::cli
