// sinscal import psins FILE --out imu.csv [--rate-hz R] [--binary] [--allow-gaps] [--quiet]
// Converts IMU data of another tool into the SPEC imu.csv so existing recordings can be replayed.
// psins: PSINS imu arrays [wm(3) vm(3) t] (rad, m/s, s) as text or binfile (io/psins_import.hpp).
// The output is written atomically: nothing is left behind when a row is rejected.
#include <iostream>
#include <limits>
#include <memory>
#include <string>

#include "commands.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/psins_import.hpp"

namespace sinscal::cli {

namespace {

struct ImportOptions {
  std::string format;    // "psins"
  std::string input;     // FILE
  std::string out;       // imu.csv
  double rate_hz = 0.0;  // 0: none given
  bool binary = false;
  bool allow_gaps = false;
  bool quiet = false;
};

int run_import(const ImportOptions& options) {
  io::PsinsImportOptions psins;
  if (options.rate_hz > 0.0) psins.rate_hz = options.rate_hz;
  psins.binary = options.binary;
  if (options.allow_gaps) psins.gap_tolerance = std::numeric_limits<double>::infinity();

  io::AtomicFileWriter out(options.out);
  const io::PsinsImportSummary summary = io::import_psins(options.input, psins, out.stream());
  out.commit();
  if (!options.quiet) {
    std::cout << "sinscal import: " << summary.rows << " rows of " << options.input << " ("
              << (options.binary ? "binary" : std::to_string(summary.columns) + " columns") << ", "
              << io::format_fixed(summary.t_first, 3) << " s to " << io::format_fixed(summary.t_last, 3) << " s";
    if (summary.nominal_interval > 0.0) {
      std::cout << ", " << io::format_double(1.0 / summary.nominal_interval) << " Hz";
    }
    std::cout << ") written to " << options.out << "\n";
  }
  return 0;
}

}  // namespace

void add_import_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<ImportOptions>();
  CLI::App* sub = app.add_subcommand(
      "import", "Convert IMU data of another tool into the SPEC imu.csv (psins: rows of wm(3) vm(3) t, rad, m/s, s)");
  sub->add_option("format", options->format, "input layout")
      ->required()
      ->check(CLI::IsMember({"psins"}))
      ->type_name("psins");
  sub->add_option("file", options->input, "input data file")->required()->type_name("FILE");
  sub->add_option("--out", options->out, "output imu.csv (SPEC section 4)")->required()->type_name("imu.csv");
  sub->add_option("--rate-hz", options->rate_hz,
                  "nominal sample rate: checks the time steps; required for 6-column files (then t = k / rate)")
      ->check(positive_number())
      ->type_name("R");
  sub->add_flag("--binary", options->binary, "PSINS binfile layout: 7 float64 a row (wm vm t), no header");
  sub->add_flag("--allow-gaps", options->allow_gaps, "accept irregular time steps (missing samples)");
  sub->add_flag("--quiet", options->quiet, "print nothing on success");
  commands.push_back({sub, [options] { return run_import(*options); }});
}

}  // namespace sinscal::cli
