// The navigation budget of a calibration result (`sinscal navigate RESULT.json --budget`,
// docs/formats.md section 5): the inputs read from RESULT.json and the budget as JSON.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sinscal/io/json_view.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/simulator/navigation_budget.hpp"

namespace sinscal::report {

/// What the budget takes from a calibration result.
struct BudgetInputs {
  ImuParameters estimate;              // the estimated SPEC parameters (SI)
  // Over the 24 SPEC parameters (SI): J P J^T of the result's parameter states, J their layout's
  // StateLayout::J_param_state (a misalignment-model state moves two installation entries); zero
  // where not estimated.
  ImuParamMatrix covariance;
  io::Site site;                       // settings.site and settings.gravity_mps2
  std::vector<std::string> left_out;   // parameter states of the covariance that are not SPEC parameters
};

/// Reads estimate, covariance (by state name, docs/formats.md section 5) and site of a RESULT.json.
/// Errors name the file and the JSON path.
BudgetInputs read_budget_inputs(const io::JsonView& result);

/// The budget's configuration at the result's site over `hours`, one output a minute.
NavigationBudgetConfig budget_config(const BudgetInputs& inputs, double hours);

/// {"budget": {"t_s", "position_sigma_m", "velocity_sigma_mps", "heading_sigma_rad", ...},
///  "settings": {...}} (docs/formats.md section 5; SI).
nlohmann::json budget_to_json(const std::vector<NavigationSigma>& budget, const NavigationBudgetConfig& config,
                              const BudgetInputs& inputs, const std::string& result_path);

/// `navigate RESULT.json --budget` as a library call (the command and the Python module).
struct BudgetRequest {
  std::string result_path;           // RESULT.json
  double hours = 48.0;               // [h]
  std::optional<double> latitude;    // [rad]; empty: the result's site
  int monte_carlo = 0;               // draws of the Monte Carlo check; 0: none
  std::uint64_t seed = 1;            // of the draws
  std::string trajectory_path;       // SEQ.json (docs/formats.md section 4): the budget along it; empty: static
};

struct BudgetOutcome {
  BudgetInputs inputs;
  NavigationBudgetConfig config;
  std::vector<NavigationSigma> budget;
  std::vector<NavigationSigma> monte_carlo;  // empty without draws
  nlohmann::json json;                       // the --json document (with "monte_carlo" when drawn)
  std::optional<TurntableTrajectory> trajectory;  // trajectory_path's (its site replaces the result's)
};

/// The budget along `trajectory` at its site (simulator/navigation_budget.hpp navigation_budget_along),
/// a configuration of budget_config() with the site replaced. Throws io::InputError naming
/// `result_path` for a covariance the propagation refuses.
std::vector<NavigationSigma> budget_along(const NavigationBudgetConfig& config, const TurntableTrajectory& trajectory,
                                          const BudgetInputs& inputs, const std::string& result_path);

/// Reads the result and computes the budget (and the Monte Carlo). Throws io::InputError naming the
/// file and the JSON path on bad input.
BudgetOutcome budget_run(const BudgetRequest& request);

}  // namespace sinscal::report
