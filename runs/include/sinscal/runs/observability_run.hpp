// The observability analysis of a sequence file, from the files to the report JSON: what
// `sinscal observability` and the Python module's sinscal.observability() both call.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/mechanization/turntable.hpp"
#include "sinscal/observability/observability.hpp"

namespace sinscal::runs {

/// The options of `sinscal observability` (docs/formats.md "observability").
struct ObservabilityRequest {
  std::string sequence_path;                 // SEQUENCE.json
  Observation observe = Observation::velocity_attitude;
  InstallationModel model = InstallationModel::full;
  std::string config_path;                   // CAL.json, empty: defaults
  std::optional<ImuExtraTerms> terms;        // empty: the config file's (default none)
  double rank_safety = ObservabilityOptions{}.rank_safety;
  double information_floor = ObservabilityOptions{}.information_floor;
  // Set: the sequence as the program reference (reference_kind "program"), each commanded angle
  // known to this 1-sigma [deg]; observe must be "velocity".
  std::optional<double> program_sigma_deg;
};

struct ObservabilityOutcome {
  TurntableTrajectory trajectory;
  CalibrationConfig config;  // the configuration analysed
  ObservabilityReport report;
  nlohmann::json json;       // the --json file's content
};

/// The report as written by --json: states, rank, singular_values, unobservable (SI) of the
/// whole-trajectory analysis, the PWCS analysis, the coupling, the predicted sigma, the settings.
nlohmann::json observability_report_to_json(const ObservabilityReport& report, const CalibrationConfig& config,
                                            const ObservabilityRequest& request);

/// --program-sigma-deg (`program_sigma_deg` [deg]) as the program reference's angle sigma [rad] of
/// observability and design: positive, with `observe` velocity (throws InputError naming the option
/// otherwise); empty without it.
std::optional<double> program_angle_sigma(const std::optional<double>& program_sigma_deg, Observation observe);

/// Reads the sequence and the config and runs the analysis. Throws InputError naming the file (and
/// JSON path) on bad input and when the covariance analysis fails.
ObservabilityOutcome observability_run(const ObservabilityRequest& request);

}  // namespace sinscal::runs
