#include "sinscal/report/budget_json.hpp"

#include <cmath>
#include <map>
#include <optional>

#include "sinscal/filter/state_layout.hpp"

#include "sinscal/io/errors.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/sequence_json.hpp"

namespace sinscal::report {

namespace {

constexpr double kSecondsPerHour = 3600.0;
constexpr double kOutputInterval = 60.0;  // one budget row a minute [s]
// The covariance must be symmetric to this relative tolerance (a file written by calibrate is
// symmetric to the last digit; an edited one may not be).
constexpr double kSymmetryTolerance = 1e-9;

using ParamColumn = Eigen::Matrix<double, ImuParamIdx::size, 1>;

/// dp (the 24 SPEC parameters, ImuParamIdx) = sum over states of column(state) dx(state): the
/// columns of every installation model's layout (StateLayout::J_param_state), by state name.
const std::map<std::string, ParamColumn>& parameter_columns() {
  static const std::map<std::string, ParamColumn> columns = [] {
    std::map<std::string, ParamColumn> map;
    for (const InstallationModel model : {InstallationModel::full, InstallationModel::misalignment,
                                          InstallationModel::lower_triangular, InstallationModel::gyro_full_accel_lower}) {
      const StateLayout layout(model);
      for (const auto& [block, offset] : {std::pair<const TriadStateBlock*, int>{&layout.gyro(), ImuParamIdx::gyro},
                                          std::pair<const TriadStateBlock*, int>{&layout.accelerometer(),
                                                                                 ImuParamIdx::accelerometer}}) {
        for (int k = 0; k < block->size; ++k) {
          ParamColumn column = ParamColumn::Zero();
          column.segment<TriadParam::size>(offset) = block->J_param_state.col(k);
          map.emplace(block->names[static_cast<std::size_t>(k)], column);
        }
      }
    }
    return map;
  }();
  return columns;
}

bool is_navigation_state(const std::string& name) {
  return name.rfind("attitude_error[", 0) == 0 || name.rfind("velocity_error[", 0) == 0;
}

nlohmann::json series(const std::vector<NavigationSigma>& budget, double NavigationSigma::*member) {
  nlohmann::json values = nlohmann::json::array();
  for (const NavigationSigma& s : budget) values.push_back(s.*member);
  return values;
}

}  // namespace

BudgetInputs read_budget_inputs(const io::JsonView& result) {
  BudgetInputs inputs;
  inputs.estimate = io::read_imu_parameters(result);
  const io::JsonView covariance = result.at("covariance");
  const io::JsonView states = covariance.at("states");
  const io::JsonView matrix = covariance.at("matrix");
  const std::size_t n = states.size();
  if (matrix.size() != n) matrix.fail_expected(std::to_string(n) + " rows (one per state)");
  // J: the parameter states of the covariance as SPEC parameters; P_p = J P_states J^T.
  std::vector<std::size_t> rows;
  std::vector<ParamColumn> columns;
  for (std::size_t r = 0; r < n; ++r) {
    const std::string name = states.at(r).string();
    const auto it = parameter_columns().find(name);
    if (it != parameter_columns().end()) {
      rows.push_back(r);
      columns.push_back(it->second);
    } else if (!is_navigation_state(name)) {
      inputs.left_out.push_back(name);
    }
  }
  Eigen::MatrixXd P_states(rows.size(), rows.size());
  Eigen::MatrixXd J(ImuParamIdx::size, static_cast<Eigen::Index>(rows.size()));
  for (std::size_t a = 0; a < rows.size(); ++a) {
    J.col(static_cast<Eigen::Index>(a)) = columns[a];
    const io::JsonView row = matrix.at(rows[a]);
    if (row.size() != n) row.fail_expected(std::to_string(n) + " numbers");
    for (std::size_t b = 0; b < rows.size(); ++b) {
      P_states(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = row.at(rows[b]).number();
    }
  }
  for (std::size_t r = 0; r < n; ++r) {
    if (matrix.at(r).size() != n) matrix.at(r).fail_expected(std::to_string(n) + " numbers");
  }
  for (Eigen::Index r = 0; r < P_states.rows(); ++r) {
    if (P_states(r, r) < 0.0) matrix.fail("a negative variance on the diagonal");
    for (Eigen::Index c = 0; c < r; ++c) {
      const double scale = std::sqrt(P_states(r, r) * P_states(c, c));
      if (std::abs(P_states(r, c) - P_states(c, r)) > kSymmetryTolerance * scale) matrix.fail("expected a symmetric matrix");
    }
  }
  inputs.covariance = J * P_states * J.transpose();
  const io::JsonView settings = result.at("settings");
  const io::JsonView site = settings.at("site");
  inputs.site.position.latitude = site.at("latitude_rad").number_in(-0.5 * units::kPi, 0.5 * units::kPi);
  inputs.site.position.longitude = site.at("longitude_rad").number();
  inputs.site.position.height = site.at("height_m").number_in(-1e4, 1e5);
  if (const std::optional<io::JsonView> g = settings.find("gravity_mps2")) {
    inputs.site.gravity.surveyed_gravity = g->number_in(9.7, 9.9);
  }
  return inputs;
}

NavigationBudgetConfig budget_config(const BudgetInputs& inputs, double hours) {
  NavigationBudgetConfig config;
  config.site = inputs.site.position;
  config.gravity = inputs.site.gravity;
  config.duration = hours * kSecondsPerHour;
  config.output_interval = std::min(kOutputInterval, config.duration > 0.0 ? config.duration : kOutputInterval);
  return config;
}

nlohmann::json budget_to_json(const std::vector<NavigationSigma>& budget, const NavigationBudgetConfig& config,
                              const BudgetInputs& inputs, const std::string& result_path) {
  nlohmann::json b;
  b["t_s"] = series(budget, &NavigationSigma::t);
  b["position_sigma_m"] = series(budget, &NavigationSigma::position);
  b["velocity_sigma_mps"] = series(budget, &NavigationSigma::velocity);
  b["heading_sigma_rad"] = series(budget, &NavigationSigma::heading);
  b["position_east_sigma_m"] = series(budget, &NavigationSigma::position_east);
  b["position_north_sigma_m"] = series(budget, &NavigationSigma::position_north);
  b["velocity_east_sigma_mps"] = series(budget, &NavigationSigma::velocity_east);
  b["velocity_north_sigma_mps"] = series(budget, &NavigationSigma::velocity_north);
  b["tilt_east_sigma_rad"] = series(budget, &NavigationSigma::tilt_east);
  b["tilt_north_sigma_rad"] = series(budget, &NavigationSigma::tilt_north);
  nlohmann::json document;
  document["budget"] = b;
  document["settings"] = {
      {"result", result_path},
      {"latitude_rad", config.site.latitude},
      {"height_m", config.site.height},
      {"hours", config.duration / kSecondsPerHour},
      {"output_interval_s", config.output_interval},
      {"trajectory", "static: at rest, level, body axes East-North-Up, true initial attitude, velocity and position, "
                     "fixed-height vertical channel"},
      {"method", "linear covariance propagation of the result's parameter covariance through the static error model"},
      {"parameters_left_out", inputs.left_out}};
  return document;
}

std::vector<NavigationSigma> budget_along(const NavigationBudgetConfig& config, const TurntableTrajectory& trajectory,
                                          const BudgetInputs& inputs, const std::string& result_path) {
  try {
    return navigation_budget_along(config, trajectory, inputs.estimate, inputs.covariance);
  } catch (const std::invalid_argument& e) {
    io::throw_input_error(result_path, "covariance", e.what());
  }
}

namespace {

/// --trajectory: the budget along the sequence at its site (and the Monte Carlo).
void run_along(const BudgetRequest& request, BudgetOutcome& outcome) {
  outcome.trajectory.emplace(io::load_trajectory(request.trajectory_path));
  outcome.config.site = outcome.trajectory->sequence().site;
  outcome.config.gravity = outcome.trajectory->sequence().gravity;
  outcome.budget = budget_along(outcome.config, *outcome.trajectory, outcome.inputs, request.result_path);
  if (request.monte_carlo > 0) {
    try {
      outcome.monte_carlo = navigation_budget_along_monte_carlo(outcome.config, *outcome.trajectory, outcome.inputs.estimate,
                                                                outcome.inputs.covariance, request.monte_carlo, request.seed);
    } catch (const std::invalid_argument& e) {
      io::throw_input_error(request.result_path, "covariance", e.what());
    }
  }
}

}  // namespace

BudgetOutcome budget_run(const BudgetRequest& request) {
  BudgetOutcome outcome;
  const nlohmann::json document = io::load_json_file(request.result_path);
  outcome.inputs = read_budget_inputs(io::JsonView(document, request.result_path));
  outcome.config = budget_config(outcome.inputs, request.hours);
  if (request.latitude) outcome.config.site.latitude = *request.latitude;
  if (!request.trajectory_path.empty()) {
    run_along(request, outcome);
  } else {
    try {
      outcome.budget = navigation_budget(outcome.config, outcome.inputs.estimate, outcome.inputs.covariance);
      if (request.monte_carlo > 0) {
        outcome.monte_carlo = navigation_budget_monte_carlo(outcome.config, outcome.inputs.estimate,
                                                            outcome.inputs.covariance, request.monte_carlo, request.seed);
      }
    } catch (const std::invalid_argument& e) {
      io::throw_input_error(request.result_path, "covariance", e.what());
    }
  }
  outcome.json = budget_to_json(outcome.budget, outcome.config, outcome.inputs, request.result_path);
  if (outcome.trajectory) {
    outcome.json["settings"]["trajectory"] =
        "along " + request.trajectory_path + " (docs/formats.md section 4: its exact kinematics at its site, at the table "
        "centre), then at rest in its final attitude; true initial attitude, velocity and position, fixed-height "
        "vertical channel";
    outcome.json["settings"]["trajectory_file"] = request.trajectory_path;
    outcome.json["settings"]["method"] =
        "linear covariance propagation of the result's parameter covariance through the static error model with "
        "the trajectory's time-varying input";
  }
  if (!outcome.monte_carlo.empty()) {
    outcome.json["monte_carlo"] = {
        {"draws", request.monte_carlo},
        {"seed", request.seed},
        {"budget", budget_to_json(outcome.monte_carlo, outcome.config, outcome.inputs, request.result_path)["budget"]}};
  }
  return outcome;
}

}  // namespace sinscal::report
