#include "sinscal/io/calibration_result.hpp"

#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"

namespace sinscal::io {

nlohmann::json calibration_result_to_json(const CalibrationResult& result, const CalibrationConfig& config,
                                          const RunInfo& run) {
  nlohmann::json j = imu_parameters_to_json(result.estimate);
  j["format"] = "sinscal-calibration";
  j["format_version"] = kCalibrationFormatVersion;
  j["sigma"] = imu_parameters_to_json(result.sigma);
  j["decomposition"] = decomposition_to_json(result.estimate);
  // Real-data terms (issue 9): only when used (SPEC-model results unchanged). Read back by
  // `calibrate --config` "initial_estimate" and load_imu_extra.
  if (config.extra_terms.any() || config.extra_initial.any()) {
    j["real_data_terms"] = imu_extra_to_json(result.extra_estimate);
    j["real_data_terms_sigma"] = imu_extra_to_json(result.extra_sigma);
  }

  const std::vector<std::string>& names = result.layout.names();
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
  j["settings"]["max_consecutive_rejections"] = config.max_consecutive_rejections;

  nlohmann::json passes = nlohmann::json::array();
  std::size_t v_rej = 0;
  std::size_t a_rej = 0;
  for (const PassSummary& p : result.passes) {
    passes.push_back({{"pass", p.pass},
                      {"samples", p.samples},
                      {"velocity_updates", p.velocity_updates},
                      {"attitude_updates", p.attitude_updates},
                      {"velocity_rejected", p.velocity_rejected},
                      {"attitude_rejected", p.attitude_rejected},
                      {"velocity_forced_after_rejections", p.velocity_forced},
                      {"attitude_forced_after_rejections", p.attitude_forced},
                      {"velocity_nis_per_dof", p.velocity_nis_mean},
                      {"attitude_nis_per_dof", p.attitude_nis_mean},
                      {"max_change_sigma", p.max_change_sigma},
                      {"nonlinearity_sigma", p.nonlinearity_sigma}});
    v_rej = p.velocity_rejected;
    a_rej = p.attitude_rejected;
  }
  j["passes"] = passes;
  j["pass_count"] = result.passes.size();
  j["converged"] = result.converged;
  // Of the final pass (the one the result comes from).
  j["rejected_innovations"] = {{"velocity", v_rej}, {"attitude", a_rej}};
  const PassSummary& last = result.passes.back();
  j["innovation_consistency"] = {{"velocity_nis_per_dof", last.velocity_nis_mean},
                                 {"attitude_nis_per_dof", last.attitude_nis_mean}};
  j["run"] = {{"manifest", run.manifest},
              {"imu", run.imu_file},
              {"reference", run.reference_file},
              {"t_start", result.t_start},
              {"t_end", result.t_end},
              {"samples", last.samples + 1}};
  return j;
}

HistoryWriter::HistoryWriter(const std::string& path, const StateLayout& layout) : file_(path) {
  std::string header = "t,pass";
  for (const std::string& name : layout.names()) header += "," + name;
  for (const std::string& name : layout.names()) header += "," + name + ".sigma";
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

}  // namespace sinscal::io
