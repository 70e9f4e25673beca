#include "calibration_options.hpp"

#include <functional>
#include <stdexcept>

#include "sinscal/io/option_names.hpp"
#include "sinscal/io/term_names.hpp"

namespace sinscal::cli {

namespace {

// A checked name of io::observation_names (CLI11 validates before the callback runs).
CLI::Option* add_observe(CLI::App& app, std::function<void(Observation)> set, const std::string& description) {
  return app
      .add_option_function<std::string>(
          "--observe", [set](const std::string& name) { set(*io::observation_from_name(name)); }, description)
      ->check(CLI::IsMember(io::observation_names()));
}

}  // namespace

CLI::Option* add_observe_option(CLI::App& app, std::optional<Observation>& observe, const std::string& description) {
  return add_observe(app, [&observe](Observation value) { observe = value; }, description);
}

CLI::Option* add_observe_option(CLI::App& app, Observation& observe, const std::string& description) {
  return add_observe(app, [&observe](Observation value) { observe = value; }, description);
}

CLI::Option* add_model_option(CLI::App& app, InstallationModel& model, const std::string& description) {
  return app
      .add_option_function<std::string>(
          "--model", [&model](const std::string& name) { model = *io::installation_model_from_name(name); },
          description)
      ->check(CLI::IsMember(io::installation_model_names()));
}

CLI::Option* add_terms_option(CLI::App& app, std::optional<ImuExtraTerms>& terms, const std::string& description) {
  return app
      .add_option_function<std::string>(
          "--terms",
          [&terms](const std::string& list) {
            if (!list.empty()) terms = io::parse_imu_extra_terms(list);  // empty: the config's
          },
          description)
      ->check(CLI::Validator(
          [](const std::string& list) {
            try {
              (void)io::parse_imu_extra_terms(list);
              return std::string();
            } catch (const std::invalid_argument& e) {
              return std::string(e.what());
            }
          },
          "TERMS"));
}

}  // namespace sinscal::cli
