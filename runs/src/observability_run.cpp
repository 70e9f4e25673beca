#include "sinscal/runs/observability_run.hpp"

#include <cmath>
#include <optional>
#include <stdexcept>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::runs {

namespace {

using io::matrix_json;
using io::vector_json;

// A matrix as an array of its columns (each a direction in the state space).
nlohmann::json columns_json(const Eigen::MatrixXd& M) { return matrix_json(M.transpose()); }

nlohmann::json subspace_json(const SubspaceAnalysis& a) {
  nlohmann::json j;
  j["rank"] = a.rank;
  j["singular_values"] = vector_json(a.singular_values);
  j["threshold"] = a.decision.threshold * a.decision.threshold;
  j["round_off_floor"] = a.decision.round_off_floor * a.decision.round_off_floor;
  // gap: sigma_r / sigma_{r+1} of the information (null when nothing is dropped or sigma_{r+1} = 0).
  j["gap"] = std::isfinite(a.decision.gap) ? nlohmann::json(a.decision.gap * a.decision.gap) : nlohmann::json();
  j["unobservable"] = columns_json(a.unobservable);
  j["null_basis_normalised"] = columns_json(a.null_normalised);
  j["pivot_states"] = a.pivot_states;
  j["participation"] = vector_json(a.participation);
  j["coupling_principal_angles_normalised_rad"] = vector_json(a.coupling_angles_normalised);
  j["coupling_principal_angles_si_rad"] = vector_json(a.coupling_angles_si);
  j["matches_coupling"] = a.matches_coupling;
  j["aligned_to_coupling"] = a.aligned_to_coupling;
  return j;
}

}  // namespace

nlohmann::json observability_report_to_json(const ObservabilityReport& r, const CalibrationConfig& config,
                           const ObservabilityRequest& options) {
  // docs/formats.md section 5: states, rank, singular_values, unobservable of the whole-trajectory analysis.
  nlohmann::json j = subspace_json(r.information);
  j["states"] = r.layout.names();
  j["coupling"] = {{"representable", r.coupling_representable},
                   {"directions", columns_json(r.coupling_directions)}};
  nlohmann::json segments = nlohmann::json::array();
  for (const SegmentObservability& s : r.pwcs.segments) {
    segments.push_back({{"step", s.step_index},
                        {"t_start_s", s.t_start},
                        {"t_end_s", s.t_end},
                        {"epochs", s.epochs},
                        {"rank", s.rank},
                        {"condition_residual", s.condition_residual},
                        {"condition_holds", s.condition_holds}});
  }
  j["pwcs"] = {{"som", subspace_json(r.pwcs.som)},
               {"tom", subspace_json(r.pwcs.tom)},
               {"condition_holds", r.pwcs.condition_holds},
               {"segments", segments}};
  const CovarianceAnalysis& c = r.covariance;
  j["prior_sigma"] = vector_json(c.prior_sigma);
  j["predicted_sigma"] = vector_json(c.predicted_sigma);
  j["degree_of_observability"] = vector_json(c.degree_of_observability);
  j["predicted_parameter_sigma"] = io::imu_parameters_to_json(c.parameter_sigma);
  j["predicted_covariance"] = {{"states", r.layout.names()}, {"matrix", matrix_json(c.covariance)}};
  nlohmann::json history = nlohmann::json::array();
  for (const SigmaRecord& h : c.history) {
    history.push_back({{"step", h.step_index}, {"t_s", h.t}, {"sigma", vector_json(h.sigma)}});
  }
  j["sigma_after_step"] = history;
  j["settings"] = {{"sequence", options.sequence_path},
                   {"rank_safety", options.rank_safety},
                   {"information_floor", options.information_floor},
                   {"duration_s", r.duration},
                   {"samples", r.samples},
                   {"epochs", r.epochs},
                   {"calibration", io::calibration_settings_to_json(config)}};
  if (options.program_sigma_deg) j["settings"]["program_sigma_deg"] = *options.program_sigma_deg;
  return j;
}


std::optional<double> program_angle_sigma(const std::optional<double>& program_sigma_deg, Observation observe) {
  if (!program_sigma_deg) return std::nullopt;
  if (!(*program_sigma_deg > 0.0)) {
    throw io::UsageError("--program-sigma-deg: expected a positive 1-sigma of the commanded angles [deg]");
  }
  if (observe != Observation::velocity) {
    throw io::UsageError("--program-sigma-deg: the program reference observes the velocity and the commanded "
                         "attitude changes: expected --observe velocity");
  }
  return *program_sigma_deg * units::kDeg;
}

ObservabilityOutcome observability_run(const ObservabilityRequest& o) {
  const TurntableTrajectory trajectory = io::load_trajectory(o.sequence_path);
  CalibrationConfig config = io::command_config(o.config_path, o.model, o.terms);
  config.observe = o.observe;
  config.site = trajectory.sequence().site;
  config.gravity = trajectory.sequence().gravity;

  ObservabilityOptions options;
  options.rank_safety = o.rank_safety;
  options.information_floor = o.information_floor;
  options.program_angle_sigma = program_angle_sigma(o.program_sigma_deg, config.observe);
  ObservabilityReport report;
  try {
    report = analyse_observability(trajectory, config, options);
  } catch (const std::invalid_argument& e) {
    const std::string source = o.config_path.empty() ? o.sequence_path : o.config_path;
    throw io::InputError(source + ": " + e.what());
  } catch (const FilterDivergence& e) {
    throw io::InputError(o.sequence_path + ": covariance analysis failed: " + std::string(e.what()));
  }

  nlohmann::json json = observability_report_to_json(report, config, o);
  return ObservabilityOutcome{trajectory, config, std::move(report), std::move(json)};
}

}  // namespace sinscal::runs
