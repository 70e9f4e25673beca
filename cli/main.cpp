#include <exception>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "sinscal/io/errors.hpp"

int main(int argc, char** argv) {
  CLI::App app{"sinscal: system-level calibration of strapdown inertial navigation systems"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "sinscal 0.1.0");

  sinscal::cli::CommandList commands;
  sinscal::cli::add_decompose_command(app, commands);
  sinscal::cli::add_simulate_command(app, commands);
  sinscal::cli::add_calibrate_command(app, commands);
  sinscal::cli::add_observability_command(app, commands);
  sinscal::cli::add_navigate_command(app, commands);
  sinscal::cli::add_compensate_command(app, commands);
  sinscal::cli::add_export_command(app, commands);
  sinscal::cli::add_import_command(app, commands);
  sinscal::cli::add_design_command(app, commands);

  // A first argument that is neither an option nor a command is most likely a misspelt command:
  // CLI11 alone would only say that a subcommand is required.
  if (argc >= 2 && argv[1][0] != '-') {
    const std::string word = argv[1];
    std::string names;
    bool known = false;
    for (const auto& command : commands) {
      known = known || command.app->get_name() == word;
      names += (names.empty() ? "" : ", ") + command.app->get_name();
    }
    if (!known) {
      std::cerr << "sinscal: unknown command \"" << word << "\" (expected one of " << names
                << "; see sinscal --help)\n";
      return 2;
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message and the hint to --help
    return 2;
  }

  try {
    for (const auto& command : commands) {
      if (command.app->parsed()) {
        return command.run();
      }
    }
  } catch (const sinscal::io::InputError& e) {
    std::cerr << "sinscal: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "sinscal: error: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "sinscal: no command given (see --help)\n";
  return 2;
}
