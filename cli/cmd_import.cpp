// sinscal import psins FILE --out imu.csv [--rate-hz R] [--binary [--precision 32|64]] [--rebuild-time]
//                       [--allow-gaps] [--quiet]
// Converts IMU data of another tool into the SPEC imu.csv so existing recordings can be replayed.
// psins: PSINS imu arrays [wm(3) vm(3) t] (rad, m/s, s) as text or binfile (io/psins_import.hpp).
// The output is written atomically: nothing is left behind when a row is rejected.
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/interop/psins_import.hpp"

namespace sinscal::cli {

namespace {

struct ImportOptions {
  std::string format;    // "psins"
  std::string input;     // FILE
  std::string out;       // imu.csv
  double rate_hz = 0.0;  // 0: none given
  bool binary = false;
  int precision = 0;     // 0: detected, 32 or 64
  bool float32 = false;  // --float32: --precision 32
  bool float64 = false;  // --float64: --precision 64
  bool rebuild_time = false;
  bool allow_gaps = false;
  bool quiet = false;
};

int run_import(const ImportOptions& options) {
  interop::PsinsImportOptions psins;
  if (options.rate_hz > 0.0) psins.rate_hz = options.rate_hz;
  psins.binary = options.binary || options.precision != 0 || options.float32 || options.float64;
  if (options.precision == 32 || options.float32) psins.precision = interop::PsinsPrecision::float32;
  if (options.precision == 64 || options.float64) psins.precision = interop::PsinsPrecision::float64;
  psins.allow_gaps = options.allow_gaps;
  psins.rebuild_time = options.rebuild_time;

  io::AtomicFileWriter out(options.out);
  const interop::PsinsImportSummary summary = interop::import_psins(options.input, psins, out.stream());
  out.commit();
  if (!options.quiet) {
    std::cout << "sinscal import: " << summary.rows << " rows of " << options.input << " ("
              << (psins.binary ? "binary" : std::to_string(summary.columns) + " columns") << ", "
              << io::format_fixed(summary.t_first, 3) << " s to " << io::format_fixed(summary.t_last, 3) << " s";
    if (summary.nominal_interval > 0.0) {
      std::cout << ", " << io::format_double(1.0 / summary.nominal_interval) << " Hz";
    }
    std::cout << ") written to " << options.out << "\n";
    if (!summary.detection.empty()) std::cout << "  " << summary.detection << "\n";
    if (summary.gaps > 0) {
      std::cout << "  " << summary.gaps << " gaps (longest step " << io::format_double(summary.largest_step)
                << " s), kept as they are\n";
    }
    if (psins.rebuild_time) {
      std::cout << "  time stamps rebuilt as t_1 + k / " << io::format_double(options.rate_hz)
                << " Hz (largest change " << io::format_double(summary.largest_time_correction) << " s)\n";
    }
  }
  return 0;
}

}  // namespace

void add_import_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<ImportOptions>();
  CLI::App* sub = app.add_subcommand(
      "import", "Convert IMU data of another tool into imu.csv (docs/formats.md section 4) (psins: rows of wm(3) vm(3) t, rad, m/s, s)");
  sub->add_option("format", options->format, "input layout")
      ->required()
      ->check(CLI::IsMember({"psins"}))
      ->type_name("psins");
  sub->add_option("file", options->input, "input data file")->required()->type_name("FILE");
  sub->add_option("--out", options->out, "output imu.csv (docs/formats.md section 4)")->required()->type_name("imu.csv");
  sub->add_option("--rate-hz,--rate", options->rate_hz,
                  "nominal sample rate: checks the time steps; required for 6-column files (then t = k / rate)")
      ->check(positive_number())
      ->type_name("R");
  sub->add_flag("--binary", options->binary,
                "PSINS binfile (7 float64 a record) or binfile32 (7 float32) layout, no header; the precision is "
                "detected unless given");
  CLI::Option* precision = sub->add_option("--precision", options->precision, "binary records of float32 or float64")
                               ->check(CLI::IsMember({32, 64}))
                               ->type_name("32|64");
  CLI::Option* f32 = sub->add_flag("--float32", options->float32, "binary records of float32 (--precision 32)");
  CLI::Option* f64 = sub->add_flag("--float64", options->float64, "binary records of float64 (--precision 64)");
  precision->excludes(f32)->excludes(f64);
  f32->excludes(f64);
  CLI::Option* rate = sub->get_option("--rate-hz");
  sub->add_flag("--rebuild-time", options->rebuild_time,
                "replace the time stamps by t_1 + k / R (float32 time stamps carry up to 6e-5 s of rounding)")
      ->needs(rate);
  sub->add_flag("--allow-gaps", options->allow_gaps,
                "accept steps longer than nominal (missing samples, up to 1e4 steps); shorter steps stay errors");
  sub->add_flag("--quiet", options->quiet, "print nothing on success");
  commands.push_back({sub, [options] { return run_import(*options); }});
}

}  // namespace sinscal::cli
