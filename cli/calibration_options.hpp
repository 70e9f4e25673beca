// The options that choose what a calibration observes and estimates (--observe, --model, --terms),
// registered alike by calibrate, observability and design: each parsed once, into its enum, by the
// names of io/option_names.hpp and io/term_names.hpp.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"

namespace sinscal::cli {

/// --observe velocity|velocity+attitude into `observe` (left empty when not given).
CLI::Option* add_observe_option(CLI::App& app, std::optional<Observation>& observe, const std::string& description);
/// --observe velocity|velocity+attitude into `observe` (left at its default when not given).
CLI::Option* add_observe_option(CLI::App& app, Observation& observe, const std::string& description);
/// --model full|lower-triangular|misalignment|gyro-full-accel-lower|psins into `model`.
CLI::Option* add_model_option(CLI::App& app, InstallationModel& model, const std::string& description);
/// --terms LIST (io::parse_imu_extra_terms; an unknown term is a usage error naming it) into `terms`.
CLI::Option* add_terms_option(CLI::App& app, std::optional<ImuExtraTerms>& terms, const std::string& description);

}  // namespace sinscal::cli
