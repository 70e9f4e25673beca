// Subcommand registration for the sinscal executable. Each command lives in its own file and adds
// itself to the CLI11 app; main() runs the one that was parsed and maps errors to exit statuses
// (docs/formats.md section 6): 0 success, 2 bad usage, 1 bad input or failure.
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace sinscal::cli {

struct Command {
  CLI::App* app = nullptr;       // the parsed subcommand
  std::function<int()> run;      // returns the exit status; throws io::InputError on bad input
};

using CommandList = std::vector<Command>;

/// Validators for number options with a message that says what was expected (CLI11's own
/// PositiveNumber / NonNegativeNumber print the range up to DBL_MAX in full).
inline CLI::Validator number_above(double lower, bool inclusive) {
  std::ostringstream bound;
  bound << (inclusive ? ">= " : "> ") << lower;
  const std::string expected = "expected a finite number " + bound.str();
  return CLI::Validator(
      [lower, inclusive, expected](std::string& text) {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        const bool parsed = !text.empty() && end == text.c_str() + text.size() && std::isfinite(value);
        const bool ok = parsed && (inclusive ? value >= lower : value > lower);
        return ok ? std::string() : expected + ", got '" + text + "'";
      },
      "NUMBER " + bound.str());
}
inline CLI::Validator positive_number() { return number_above(0.0, false); }
inline CLI::Validator non_negative_number() { return number_above(0.0, true); }

void add_decompose_command(CLI::App& app, CommandList& commands);
void add_simulate_command(CLI::App& app, CommandList& commands);
void add_calibrate_command(CLI::App& app, CommandList& commands);
void add_observability_command(CLI::App& app, CommandList& commands);
void add_navigate_command(CLI::App& app, CommandList& commands);
void add_compensate_command(CLI::App& app, CommandList& commands);
void add_export_command(CLI::App& app, CommandList& commands);
void add_import_command(CLI::App& app, CommandList& commands);
void add_noise_command(CLI::App& app, CommandList& commands);
void add_design_command(CLI::App& app, CommandList& commands);
void add_report_command(CLI::App& app, CommandList& commands);
void add_campaign_command(CLI::App& app, CommandList& commands);

}  // namespace sinscal::cli
