#include "sinscal/io/option_names.hpp"

#include <array>
#include <stdexcept>
#include <utility>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/term_names.hpp"

namespace sinscal::io {

namespace {

constexpr std::array<std::pair<Observation, std::string_view>, 2> kObservationNames = {{
    {Observation::velocity, "velocity"},
    {Observation::velocity_attitude, "velocity+attitude"},
}};

constexpr std::array<std::pair<InstallationModel, std::string_view>, 4> kModelNames = {{
    {InstallationModel::full, "full"},
    {InstallationModel::lower_triangular, "lower-triangular"},
    {InstallationModel::misalignment, "misalignment"},
    {InstallationModel::gyro_full_accel_lower, "gyro-full-accel-lower"},
}};
// PSINS's model (gyro full, accelerometer lower triangular) by its other name.
constexpr std::string_view kPsinsModelName = "psins";

}  // namespace

std::string_view observation_name(Observation observation) {
  for (const auto& [value, name] : kObservationNames) {
    if (value == observation) return name;
  }
  throw std::invalid_argument("observation_name: unknown observation");
}

std::optional<Observation> observation_from_name(std::string_view name) {
  for (const auto& [value, known] : kObservationNames) {
    if (known == name) return value;
  }
  return std::nullopt;
}

std::vector<std::string> observation_names() {
  std::vector<std::string> names;
  for (const auto& entry : kObservationNames) names.emplace_back(entry.second);
  return names;
}

std::string_view installation_model_name(InstallationModel model) {
  for (const auto& [value, name] : kModelNames) {
    if (value == model) return name;
  }
  throw std::invalid_argument("installation_model_name: unknown model");
}

std::optional<InstallationModel> installation_model_from_name(std::string_view name) {
  for (const auto& [value, known] : kModelNames) {
    if (known == name) return value;
  }
  if (name == kPsinsModelName) return InstallationModel::gyro_full_accel_lower;
  return std::nullopt;
}

std::vector<std::string> installation_model_names() {
  std::vector<std::string> names;
  for (const auto& entry : kModelNames) names.emplace_back(entry.second);
  names.emplace_back(kPsinsModelName);
  return names;
}

Observation parse_observe_option(std::string_view name) {
  const std::optional<Observation> observation = observation_from_name(name);
  if (!observation) throw InputError("observe: expected velocity or velocity+attitude, got '" + std::string(name) + "'");
  return *observation;
}

InstallationModel parse_model_option(std::string_view name) {
  const std::optional<InstallationModel> model = installation_model_from_name(name);
  if (!model) {
    throw InputError("model: expected full, lower-triangular, misalignment or gyro-full-accel-lower (psins), got '" +
                     std::string(name) + "'");
  }
  return *model;
}

ImuExtraTerms parse_terms_option(const std::string& list) {
  try {
    return parse_imu_extra_terms(list);
  } catch (const std::invalid_argument& e) {
    throw InputError("terms: " + std::string(e.what()));
  }
}

}  // namespace sinscal::io
