#include "sinscal/io/calibration_result.hpp"

#include <algorithm>
#include <cmath>

#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/misfit_text.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"

namespace sinscal::io {

const char* to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::observable: return "observable";
    case Verdict::weak: return "weak";
    case Verdict::unobservable: return "unobservable";
  }
  return "unobservable";  // not reached: every verdict is listed
}

const char* to_string(ObservabilityBasis basis) {
  return basis == ObservabilityBasis::analytic ? "analytic" : "posterior/prior";
}

std::vector<DirectionObservability> observability_of_result(const CalibrationResult& result,
                                                            const CalibrationConfig& config,
                                                            const ResultStateNames& names) {
  const StateLayout& layout = result.layout;
  const std::vector<std::string>& state_names = names.states.empty() ? layout.names() : names.states;
  const Eigen::MatrixXd P0 = prior_covariance(layout, config);
  std::vector<DirectionObservability> list;
  // Velocity alone leaves the common misalignment unobservable; a program's commanded turns observe it.
  const bool velocity_only = config.observe == Observation::velocity && !result.commanded_program;
  const auto add = [&](const std::string& name, const Eigen::VectorXd& c, bool null_space) {
    DirectionObservability d;
    d.name = name;
    d.prior_sigma = std::sqrt(std::max(0.0, c.dot(P0 * c)));
    d.posterior_sigma = std::sqrt(std::max(0.0, c.dot(result.covariance * c)));
    if (!(d.prior_sigma > 0.0)) return;
    d.ratio = d.posterior_sigma / d.prior_sigma;
    d.verdict = d.ratio > kUnobservableRatio ? Verdict::unobservable
                : d.ratio > kWeakRatio     ? Verdict::weak
                                           : Verdict::observable;
    if (null_space) {
      d.verdict = Verdict::unobservable;
      d.basis = ObservabilityBasis::analytic;
    }
    list.push_back(d);
  };
  const std::string& axes = names.misalignment_axes;
  for (const MisalignmentCombination kind : {MisalignmentCombination::common, MisalignmentCombination::differential}) {
    const bool common = kind == MisalignmentCombination::common;
    for (int k = 0; k < 3; ++k) {
      add(std::string(common ? "common" : "differential") + " misalignment " + axes[k],
          misalignment_functional(layout, kind, k), common && velocity_only);
    }
  }
  for (int i = layout.parameter_offset(); i < layout.size(); ++i) {
    add(state_names[static_cast<std::size_t>(i)], Eigen::VectorXd::Unit(layout.size(), i), false);
  }
  return list;
}

namespace {

// The JSON name of a MisfitCause (result "not_converged.likely_cause").
const char* misfit_cause_name(MisfitCause cause) {
  switch (cause) {
    case MisfitCause::prior_too_tight: return "prior_too_tight";
    case MisfitCause::table_lever_arm: return "table_lever_arm";
    case MisfitCause::motion_term: return "unmodelled_term_while_turning";
    case MisfitCause::alignment: return "alignment_or_rest_detection";
    case MisfitCause::data_jump: return "jump_in_data_or_diverged";
    case MisfitCause::passes_exhausted: return "passes_exhausted";
  }
  return "unknown";
}

// One observation channel's members of a pass object ("velocity_updates", ...).
void put_channel(nlohmann::json& pass, const std::string& channel, const ChannelStatistics& c) {
  pass[channel + "_updates"] = c.updates;
  pass[channel + "_rejected"] = c.rejected;
  pass[channel + "_forced_after_rejections"] = c.forced;
  pass[channel + "_nis_per_dof"] = c.nis_mean;
}

// One object per filter pass: its updates, rejections and innovation consistency.
nlohmann::json passes_json(const std::vector<PassSummary>& passes) {
  nlohmann::json out = nlohmann::json::array();
  for (const PassSummary& p : passes) {
    nlohmann::json pass = {{"pass", p.pass},
                           {"samples", p.samples},
                           {"velocity_skipped_moving", p.velocity.skipped_moving},
                           {"velocity_nis_per_dof_turning", p.velocity.nis_turning},
                           {"velocity_nis_per_dof_after_motion", p.velocity.nis_after_motion},
                           {"velocity_nis_per_dof_still", p.velocity.nis_still},
                           {"max_change_sigma", p.max_change_sigma},
                           {"nonlinearity_sigma", p.nonlinearity_sigma}};
    put_channel(pass, "velocity", p.velocity);
    put_channel(pass, "attitude", p.attitude);
    out.push_back(pass);
  }
  return out;
}

// The result's "observability": each direction's posterior over prior 1-sigma and its verdict.
nlohmann::json observability_json(const CalibrationResult& result, const CalibrationConfig& config, const RunInfo& run,
                                  const ResultStateNames& names) {
  nlohmann::json directions = nlohmann::json::array();
  nlohmann::json unobservable = nlohmann::json::array();
  nlohmann::json weak = nlohmann::json::array();
  for (const DirectionObservability& d : observability_of_result(result, config, names)) {
    directions.push_back({{"name", d.name},
                          {"prior_sigma", d.prior_sigma},
                          {"posterior_sigma", d.posterior_sigma},
                          {"posterior_over_prior", d.ratio},
                          {"verdict", to_string(d.verdict)},
                          {"basis", to_string(d.basis)}});
    if (d.verdict == Verdict::unobservable) unobservable.push_back(d.name);
    if (d.verdict == Verdict::weak) weak.push_back(d.name);
  }
  nlohmann::json j = {{"reference_kind", run.reference_kind},
                      {"observe", std::string(observation_name(config.observe))},
                      {"unobservable_above", kUnobservableRatio},
                      {"weak_above", kWeakRatio},
                      {"unobservable", unobservable},
                      {"weak", weak},
                      {"directions", directions}};
  if (run.reference_kind == "none") {
    j["note"] =
        "no reference attitude: the common misalignment of both triads (a rotation of the body frame) is not "
        "observable from the zero velocity; it and the attitude (heading above all) keep the coarse alignment's "
        "prior, and each triad's installation matrix is known only relative to the other's";
  }
  return j;
}

}  // namespace

ChannelStatistics pass_channel_from_json(const nlohmann::json& pass, const std::string& channel) {
  ChannelStatistics c;
  c.updates = pass.value(channel + "_updates", std::size_t{0});
  c.rejected = pass.value(channel + "_rejected", std::size_t{0});
  c.forced = pass.value(channel + "_forced_after_rejections", std::size_t{0});
  c.nis_mean = pass.value(channel + "_nis_per_dof", 0.0);
  return c;
}

namespace {

// The result's "reference": its kind and, without a reference attitude, the rests, the coarse
// alignment and the multi-position fit the filter started from.
nlohmann::json reference_json(const RunInfo& run) {
  nlohmann::json reference = {{"kind", run.reference_kind}};
  if (run.alignment) {
    const NoReferenceAlignment& a = *run.alignment;
    nlohmann::json intervals = nlohmann::json::array();
    for (const RestInterval& r : a.rest) intervals.push_back({r.t_begin, r.t_end});
    reference["rest_intervals"] = intervals;
    reference["coarse_alignment"] = {
        {"interval", {a.alignment_interval.t_begin, a.alignment_interval.t_end}},
        {"q_n_b0", {a.q_n_b0.w(), a.q_n_b0.x(), a.q_n_b0.y(), a.q_n_b0.z()}},
        {"attitude_prior_sigma_enu_rad", vector_json(a.attitude_sigma_n)}};
    if (a.start_fit) {
      // The filter's start (self_alignment.initial_estimate "multi_position"), in the parameter
      // file's shape (docs/formats.md section 4), with its residuals.
      const MultiPositionFit& fit = *a.start_fit;
      nlohmann::json start = imu_parameters_to_json(ImuParameters{fit.gyro, fit.accel});
      start["sigma"] = imu_parameters_to_json(ImuParameters{fit.gyro_sigma, fit.accel_sigma});
      start["accelerometer_rms_norm_error_mps2"] = fit.accel_rms_norm_error;
      start["gyro_rms_angle_rad"] = fit.gyro_rms_angle;
      reference["multi_position_fit"] = start;
    }
  }
  return reference;
}

// The temperature coefficients (--terms temperature; docs/formats.md "temperature_coefficients"):
// SI per degC about the reference temperature, with their 1-sigma.
nlohmann::json temperature_coefficients_json(const CalibrationResult& result, const CalibrationConfig& config) {
  const TemperatureCoefficients c = temperature_coefficients_from_state(result.layout, result.state_estimate);
  const TemperatureCoefficients s =
      temperature_coefficients_from_state(result.layout, result.covariance.diagonal().cwiseMax(0.0).cwiseSqrt());
  const auto triad = [](const TriadTemperatureCoefficients& value, const TriadTemperatureCoefficients& sigma) {
    return nlohmann::json{{"bias_per_degc", vector_json(value.bias)},
                          {"bias_per_degc_sigma", vector_json(sigma.bias)},
                          {"scale_factor_error_per_degc", vector_json(value.scale_factor_error)},
                          {"scale_factor_error_per_degc_sigma", vector_json(sigma.scale_factor_error)}};
  };
  return {{"reference_temperature_c", config.temperature.reference_c},
          {"gyro", triad(c.gyro, s.gyro)},
          {"accelerometer", triad(c.accelerometer, s.accelerometer)}};
}

}  // namespace

nlohmann::json calibration_result_to_json(const CalibrationResult& result, const CalibrationConfig& config,
                                          const RunInfo& run, const ResultStateNames& state_names) {
  nlohmann::json j = imu_parameters_to_json(result.estimate);
  j["format"] = "sinscal-calibration";
  j["format_version"] = kCalibrationFormatVersion;
  j["sigma"] = imu_parameters_to_json(result.sigma);
  j["decomposition"] = decomposition_to_json(result.estimate);
  // Real-data terms: only when used (SPEC-model results unchanged). Read back by
  // `calibrate --config` "initial_estimate" and load_imu_extra.
  if (config.extra_terms.any() || config.initial.extra.any()) {
    j["real_data_terms"] = imu_extra_to_json(result.extra_estimate);
    j["real_data_terms_sigma"] = imu_extra_to_json(result.extra_sigma);
  }
  // The table lever arm, only when used; "value_m" reads back as the config's member.
  if (config.extra_terms.table_lever_arm || !config.table_lever_arm.isZero(0.0)) {
    j["table_lever_arm"] = {{"value_m", vector_json(result.table_lever_arm)},
                            {"sigma_m", vector_json(result.table_lever_arm_sigma)},
                            {"estimated", config.extra_terms.table_lever_arm}};
  }

  if (config.extra_terms.temperature && has_temperature_groups(result.layout)) {
    j["temperature_coefficients"] = temperature_coefficients_json(result, config);
  }

  const std::vector<std::string>& names = state_names.states.empty() ? result.layout.names() : state_names.states;
  nlohmann::json matrix = nlohmann::json::array();
  for (Eigen::Index i = 0; i < result.covariance.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index k = 0; k < result.covariance.cols(); ++k) row.push_back(result.covariance(i, k));
    matrix.push_back(row);
  }
  j["covariance"] = {{"states", names}, {"matrix", matrix}};
  nlohmann::json states = nlohmann::json::object();
  for (int i = result.layout.parameter_offset(); i < result.layout.size(); ++i) {
    states[names[static_cast<std::size_t>(i)]] = result.state_estimate(i);
  }
  j["state_estimate"] = states;
  j["settings"] = calibration_settings_to_json(config);
  j["settings"]["imu_rate_hz"] = run.imu_rate_hz;
  j["settings"]["max_consecutive_rejections"] = config.gate.max_consecutive_rejections;

  j["passes"] = passes_json(result.passes);
  j["pass_count"] = result.passes.size();
  j["converged"] = result.converged;
  if (result.misfit) {
    j["not_converged"] = {{"likely_cause", misfit_cause_name(result.misfit->cause)},
                          {"explanation", not_converged_explanation(*result.misfit)}};
  }
  // Of the final pass (the one the result comes from).
  const PassSummary& last = result.passes.back();
  j["rejected_innovations"] = {{"velocity", last.velocity.rejected}, {"attitude", last.attitude.rejected}};
  j["innovation_consistency"] = {{"velocity_nis_per_dof", last.velocity.nis_mean},
                                 {"attitude_nis_per_dof", last.attitude.nis_mean}};
  j["run"] = {{"manifest", run.manifest},
              {"imu", run.imu_file},
              {"reference", run.reference_file},
              {"t_start", result.t_start},
              {"t_end", result.t_end},
              {"samples", last.samples + 1}};
  j["observability"] = observability_json(result, config, run, state_names);
  j["reference"] = reference_json(run);
  if (run.temperature && run.temperature->samples > 0) {
    j["run"]["temperature_c"] = {{"mean", run.temperature->mean},
                                 {"min", run.temperature->min},
                                 {"max", run.temperature->max},
                                 {"samples", run.temperature->samples}};
  } else if (run.manifest_temperature_c) {
    const double t = *run.manifest_temperature_c;
    j["run"]["temperature_c"] = {{"mean", t}, {"min", t}, {"max", t}, {"source", "run.json"}};
  }
  return j;
}

HistoryWriter::HistoryWriter(const std::string& path, const std::vector<std::string>& state_names) : file_(path) {
  std::string header = "t,pass";
  for (const std::string& name : state_names) header += "," + name;
  for (const std::string& name : state_names) header += "," + name + ".sigma";
  file_.stream() << header << "\n";
}

void HistoryWriter::write(const HistoryRecord& record) {
  line_.clear();
  append_double(line_, record.t);
  line_ += ',';
  line_ += std::to_string(record.pass);
  for (Eigen::Index i = 0; i < record.estimate.size(); ++i) {
    line_ += ',';
    append_double(line_, record.estimate(i));
  }
  for (Eigen::Index i = 0; i < record.sigma.size(); ++i) {
    line_ += ',';
    append_double(line_, record.sigma(i));
  }
  line_ += '\n';
  file_.stream() << line_;
}

void HistoryWriter::commit() { file_.commit(); }

InnovationWriter::InnovationWriter(const std::string& path) : file_(path) {
  file_.stream() << "t,pass,velocity_innovations,velocity_nis,attitude_innovations,attitude_nis\n";
}

void InnovationWriter::write(const HistoryRecord& record) {
  line_.clear();
  append_double(line_, record.t);
  line_ += ',' + std::to_string(record.pass) + ',' + std::to_string(record.velocity_innovations) + ',';
  append_double(line_, record.velocity_nis);
  line_ += ',' + std::to_string(record.attitude_innovations) + ',';
  append_double(line_, record.attitude_nis);
  line_ += '\n';
  file_.stream() << line_;
}

void InnovationWriter::commit() { file_.commit(); }

}  // namespace sinscal::io
