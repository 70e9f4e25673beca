#include <exception>
#include <iostream>
#include <map>
#include <string>

#include "commands.hpp"
#include "sinscal/io/errors.hpp"

namespace {

using sinscal::cli::CommandList;

void add_commands(CLI::App& app, CommandList& commands) {
  sinscal::cli::add_decompose_command(app, commands);
  sinscal::cli::add_simulate_command(app, commands);
  sinscal::cli::add_calibrate_command(app, commands);
  sinscal::cli::add_observability_command(app, commands);
  sinscal::cli::add_navigate_command(app, commands);
  sinscal::cli::add_compensate_command(app, commands);
  sinscal::cli::add_export_command(app, commands);
  sinscal::cli::add_import_command(app, commands);
  sinscal::cli::add_noise_command(app, commands);
  sinscal::cli::add_design_command(app, commands);
  sinscal::cli::add_report_command(app, commands);
  sinscal::cli::add_campaign_command(app, commands);
}

// `sinscal --help` lists each command in one line; the command's own paragraph moves to the end of
// its `sinscal COMMAND --help` (after the options). A command without a line here keeps its text.
void set_summaries(CLI::App& app, const CommandList& commands) {
  const std::map<std::string, std::string> summaries = {
      {"simulate", "Simulate a turntable run: IMU data, reference attitude and truth of a sequence"},
      {"calibrate", "Estimate the IMU errors of a turntable run (Kalman filter replay)"},
      {"decompose", "Misalignment and non-orthogonal angles of the installation matrices"},
      {"observability", "Rank, unobservable directions and predicted 1-sigma of a sequence"},
      {"navigate", "Static navigation errors left by each simplified installation model"},
      {"compensate", "Apply a calibration to a run's IMU data"},
      {"export", "Write a calibration in the conventions of other tools"},
      {"import", "Convert another tool's IMU data into imu.csv"},
      {"noise", "Allan deviation and noise-term fits of IMU data"},
      {"design", "Search the best rotation program for a table and a time budget"},
      {"report", "One self-contained HTML page of a calibration result"},
      {"campaign", "Fit several calibrations of one IMU as a temperature model with repeatability"},
  };
  for (const auto& command : commands) {
    const auto summary = summaries.find(command.app->get_name());
    if (summary == summaries.end()) continue;
    command.app->footer("\n" + command.app->get_description());
    command.app->description(summary->second);
  }
  app.footer("\nRun 'sinscal COMMAND --help' for a command's options; file formats, exit statuses and the\n"
             "conventions: docs/formats.md (installed in share/doc/sinscal), man sinscal.");
}

// A first argument that is neither an option nor a command is most likely a misspelt command:
// CLI11 alone would only say that a subcommand is required. False (after the message) for one.
bool known_command(int argc, char** argv, const CommandList& commands) {
  if (argc < 2 || argv[1][0] == '-') return true;
  const std::string word = argv[1];
  std::string names;
  bool known = false;
  for (const auto& command : commands) {
    known = known || command.app->get_name() == word;
    names += (names.empty() ? "" : ", ") + command.app->get_name();
  }
  if (!known) {
    std::cerr << "sinscal: unknown command \"" << word << "\" (expected one of " << names << "; see sinscal --help)\n";
  }
  return known;
}

// Runs the parsed command: its exit status, 1 on an error (the message on stderr).
int run_parsed_command(const CommandList& commands) {
  try {
    for (const auto& command : commands) {
      if (command.app->parsed()) {
        return command.run();
      }
    }
  } catch (const sinscal::io::UsageError& e) {  // an option's value found bad after parsing: as CLI11's own
    std::cerr << "sinscal: error: " << e.what() << "\nRun with --help for more information.\n";
    return 2;
  } catch (const std::exception& e) {  // io::InputError included: it names the file and the line
    std::cerr << "sinscal: error: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "sinscal: no command given (see --help)\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sinscal: system-level calibration of strapdown inertial navigation systems", "sinscal"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "sinscal " SINSCAL_VERSION);

  CommandList commands;
  add_commands(app, commands);
  set_summaries(app, commands);
  if (!known_command(argc, argv, commands)) return 2;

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
  return run_parsed_command(commands);
}
