#include "sinscal/report/budget_json.hpp"

#include <cmath>
#include <optional>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/params_json.hpp"

namespace sinscal::report {

namespace {

constexpr double kSecondsPerHour = 3600.0;
constexpr double kOutputInterval = 60.0;  // one budget row a minute [s]
// The covariance must be symmetric to this relative tolerance (a file written by calibrate is
// symmetric to the last digit; an edited one may not be).
constexpr double kSymmetryTolerance = 1e-9;

/// The index of a SPEC parameter state name among the 24 (ImuParamIdx), or none.
std::optional<int> parameter_index(const std::string& name) {
  for (const auto& [prefix, offset] : {std::pair<const char*, int>{"gyro.", ImuParamIdx::gyro},
                                       std::pair<const char*, int>{"accelerometer.", ImuParamIdx::accelerometer}}) {
    const std::string p(prefix);
    if (name.compare(0, p.size(), p) != 0) continue;
    const std::string rest = name.substr(p.size());
    for (int i = 0; i < 3; ++i) {
      if (rest == "bias[" + std::to_string(i) + "]") return offset + TriadParam::bias + i;
      if (rest == "scale_factor_error[" + std::to_string(i) + "]") return offset + TriadParam::scale_factor_error + i;
    }
    for (std::size_t k = 0; k < kInstallationEntries.size(); ++k) {
      const auto [i, j] = kInstallationEntries[k];
      if (rest == "installation[" + std::to_string(i) + "][" + std::to_string(j) + "]") {
        return offset + TriadParam::installation + static_cast<int>(k);
      }
    }
  }
  return std::nullopt;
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
  std::vector<std::optional<int>> index(n);
  for (std::size_t r = 0; r < n; ++r) {
    const std::string name = states.at(r).string();
    index[r] = parameter_index(name);
    if (!index[r] && !is_navigation_state(name)) inputs.left_out.push_back(name);
  }
  inputs.covariance.setZero();
  for (std::size_t r = 0; r < n; ++r) {
    const io::JsonView row = matrix.at(r);
    if (row.size() != n) row.fail_expected(std::to_string(n) + " numbers");
    for (std::size_t c = 0; c < n; ++c) {
      const double value = row.at(c).number();
      if (index[r] && index[c]) inputs.covariance(*index[r], *index[c]) = value;
    }
  }
  for (int r = 0; r < ImuParamIdx::size; ++r) {
    if (inputs.covariance(r, r) < 0.0) matrix.fail("a negative variance on the diagonal");
    for (int c = 0; c < r; ++c) {
      const double scale = std::sqrt(inputs.covariance(r, r) * inputs.covariance(c, c));
      if (std::abs(inputs.covariance(r, c) - inputs.covariance(c, r)) > kSymmetryTolerance * scale) {
        matrix.fail("expected a symmetric matrix");
      }
    }
  }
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

BudgetOutcome budget_run(const BudgetRequest& request) {
  BudgetOutcome outcome;
  const nlohmann::json document = io::load_json_file(request.result_path);
  outcome.inputs = read_budget_inputs(io::JsonView(document, request.result_path));
  outcome.config = budget_config(outcome.inputs, request.hours);
  if (request.latitude) outcome.config.site.latitude = *request.latitude;
  try {
    outcome.budget = navigation_budget(outcome.config, outcome.inputs.estimate, outcome.inputs.covariance);
    if (request.monte_carlo > 0) {
      outcome.monte_carlo = navigation_budget_monte_carlo(outcome.config, outcome.inputs.estimate,
                                                          outcome.inputs.covariance, request.monte_carlo, request.seed);
    }
  } catch (const std::invalid_argument& e) {
    io::throw_input_error(request.result_path, "covariance", e.what());
  }
  outcome.json = budget_to_json(outcome.budget, outcome.config, outcome.inputs, request.result_path);
  if (!outcome.monte_carlo.empty()) {
    outcome.json["monte_carlo"] = {
        {"draws", request.monte_carlo},
        {"seed", request.seed},
        {"budget", budget_to_json(outcome.monte_carlo, outcome.config, outcome.inputs, request.result_path)["budget"]}};
  }
  return outcome;
}

}  // namespace sinscal::report
