// The names of what a calibration observes and estimates, as the command line (--observe, --model,
// --terms), the calibration config and the result JSON spell them (docs/formats.md): one table per
// enum, read and written here only (the real-data terms' table: io/term_names.hpp). Callers convert
// once at the edge and pass the enums on.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"

namespace sinscal::io {

/// "velocity", "velocity+attitude".
std::string_view observation_name(Observation observation);
/// Inverse of observation_name (empty for an unknown name).
std::optional<Observation> observation_from_name(std::string_view name);
/// Every name observation_from_name accepts, in the table's order (the command line's choices).
std::vector<std::string> observation_names();

/// "full", "misalignment", "lower-triangular", "gyro-full-accel-lower".
std::string_view installation_model_name(InstallationModel model);
/// Inverse of installation_model_name, also accepting "psins" for gyro-full-accel-lower (empty for
/// an unknown name).
std::optional<InstallationModel> installation_model_from_name(std::string_view name);
/// Every name installation_model_from_name accepts ("psins" last).
std::vector<std::string> installation_model_names();

/// The options' values at the edge: an InputError naming the option ("observe: ", "model: ",
/// "terms: ") and what was expected for an unknown name.
Observation parse_observe_option(std::string_view name);
InstallationModel parse_model_option(std::string_view name);
ImuExtraTerms parse_terms_option(const std::string& list);

}  // namespace sinscal::io
