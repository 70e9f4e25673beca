// `sinscal campaign RESULT.json... --out MODEL.json` and the model's use by `compensate`
// (docs/campaign.md, docs/formats.md "Campaign model"):
//   - each RESULT.json gives its run's temperature (run.temperature_c.mean: the temp_c column's mean or
//     run.json's temperature_c) and the covariance of its parameter states (covariance.states without
//     the attitude_error and velocity_error entries, in the result's order; every result must have the
//     same ones) with their estimates (state_estimate);
//   - campaign/temperature_model.hpp fits them;
//   - MODEL.json holds per parameter the coefficients, their sigma, the repeatability and the degree
//     check, the full covariance of the coefficients, the runs and the temperature range.
// A MODEL.json read back evaluates to an ImuParameters at a temperature (the docs/formats.md section 2 parameters
// named by the state names; the misalignment model's angles as dC = [eta x]).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sinscal/campaign/temperature_model.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal::runs {

/// One calibration result as a campaign run.
struct CampaignResultFile {
  std::string path;
  std::vector<std::string> states;   // the parameter states, in the result's order
  campaign::CampaignRun run;
};

/// Reads RESULT.json. InputError naming the file and the JSON path for a result without
/// run.temperature_c, without a covariance, or with a state_estimate that lacks a state.
CampaignResultFile load_campaign_result(const std::string& path);

/// The campaign model with its state names and inputs.
struct CampaignModel {
  std::vector<std::string> states;
  std::vector<std::string> results;  // the result files, as given
  std::vector<double> temperatures_c;
  campaign::TemperatureModel model;
};

/// Loads the results (every one must have run 0's states, in any order: they are put in run 0's) and
/// fits them. InputError for mismatched states; too few runs or bad covariances as InputError naming
/// the results.
CampaignModel fit_campaign(const std::vector<std::string>& result_paths, const campaign::FitOptions& options);

/// MODEL.json (docs/formats.md "Campaign model").
nlohmann::json campaign_model_to_json(const CampaignModel& model);

/// True when a parameter file is a campaign model (member "reference_temperature_c" and "parameters").
bool is_campaign_model(const nlohmann::json& document);
/// Reads MODEL.json back (InputError naming the JSON path).
CampaignModel read_campaign_model(const nlohmann::json& document, const std::string& path);

/// The parameters at a temperature: state names gyro./accelerometer. bias[i], scale_factor_error[i],
/// installation[i][j] and misalignment[k]; parameters not named are zero. InputError for other names
/// (what compensate cannot apply) or a temperature outside the model's range (unless allowed).
ImuParameters campaign_parameters_at(const CampaignModel& model, double temperature_c, const std::string& path,
                                     bool allow_extrapolation);

/// A run's temperature for the model: the mean of imu.csv's temp_c column, else run.json's
/// temperature_c. InputError naming run.json when it has neither.
double run_temperature_c(const std::string& manifest_path);

}  // namespace sinscal::runs
