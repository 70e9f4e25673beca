// sinscal report RESULT.json --out REPORT.html [--history H.csv] [--innovations I.csv] [--noise N.json] [--allan A.csv]
// [--spec LIMITS.json] [--hours H]: one self-contained HTML page of a calibration (report/report.hpp,
// docs/report.md). Exit status 0 when written (also when a limit fails: the page says so and the
// command prints it), 1 on bad input.
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "shipped_files.hpp"
#include "sinscal/report/report.hpp"

namespace sinscal::cli {

namespace {

int run_report(const report::ReportRequest& request) {
  const report::ReportOutcome outcome = report::report_run(request);
  std::size_t failed = 0;
  for (const report::LimitCheck& check : outcome.checks) failed += check.pass ? 0 : 1;
  std::cout << "sinscal report: " << request.result_path << " -> " << request.out_path << " ("
            << outcome.html.size() / 1024 << " KiB, " << outcome.figures << " figures)\n";
  if (!outcome.checks.empty()) {
    std::cout << (failed == 0 ? "PASS" : "FAIL") << ": " << outcome.checks.size() - failed << " of "
              << outcome.checks.size() << " limits of " << request.spec_path << " met\n";
    for (const report::LimitCheck& check : outcome.checks) {
      if (!check.pass) std::cout << "  not met: " << check.name << " " << check.criterion << "\n";
    }
  }
  return 0;
}

}  // namespace

void add_report_command(CLI::App& app, CommandList& commands) {
  auto request = std::make_shared<report::ReportRequest>();
  request->software_version = SINSCAL_VERSION;
  CLI::App* sub = app.add_subcommand(
      "report",
      "One self-contained HTML page of a calibration (nothing is loaded from the network when it is opened): "
      "identification and SHA-256 of the inputs, parameters with 1-sigma and expanded uncertainty (k = 2) in "
      "engineering units, decomposition, convergence, innovation consistency, time line with glitches, noise, "
      "observability, navigation budget, and pass/fail against a file of limits (docs/report.md)");
  sub->add_option("result", request->result_path, "calibration result (sinscal calibrate --out)")
      ->required()
      ->type_name("RESULT.json");
  sub->add_option("--out", request->out_path, "the HTML page, written atomically")->required()->type_name("REPORT.html");
  sub->add_option("--history", request->history_path, "the calibration's history (calibrate --history): convergence figures")
      ->type_name("HISTORY.csv");
  sub->add_option("--innovations", request->innovations_path,
                  "the calibration's innovations (calibrate --innovations): the running NIS against its band over time")
      ->type_name("INNOVATIONS.csv");
  sub->add_option("--noise", request->noise_path, "noise terms (sinscal noise --json)")->type_name("NOISE.json");
  sub->add_option("--allan", request->allan_path, "Allan curves (sinscal noise --csv)")->type_name("ALLAN.csv");
  sub->add_option("--spec", request->spec_path, "limits to check the calibration against (docs/report.md)")
      ->type_name("LIMITS.json");
  sub->add_option("--hours", request->budget_hours, "duration of the navigation budget in hours (default 48)")
      ->type_name("H")
      ->check(number_above(0.0, false))
      ->check(CLI::Range(0.0, 8766.0));
  sub->add_option("--trajectory", request->trajectory_path,
                  "also the navigation budget along a turntable sequence (docs/formats.md section 4; navigate --budget "
                  "--trajectory)")
      ->type_name("SEQ.json")
      ->transform(shipped_file("sequences"));
  commands.push_back({sub, [request] { return run_report(*request); }});
}

}  // namespace sinscal::cli
