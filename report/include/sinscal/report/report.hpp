// The calibration report (`sinscal report RESULT.json --out REPORT.html`, docs/report.md): one
// self-contained HTML page built from a calibration result and, when given, its history, the noise
// analysis, the Allan curves and a file of limits. The page's figures are drawn by Chart.js, inlined
// with the page's own script and style; the page loads nothing when it is opened.
#pragma once

#include <string>
#include <vector>

namespace sinscal::report {

struct ReportRequest {
  std::string result_path;       // RESULT.json (sinscal calibrate --out)
  std::string out_path;          // REPORT.html, written atomically; empty: not written
  std::string history_path;      // HISTORY.csv (calibrate --history); empty: no convergence figures
  std::string innovations_path;  // INNOVATIONS.csv (calibrate --innovations); empty: no innovations over time
  std::string noise_path;        // NOISE.json (sinscal noise --json); empty: no noise section
  std::string allan_path;        // ALLAN.csv (sinscal noise --csv); empty: no Allan figure
  std::string spec_path;         // LIMITS.json (docs/report.md); empty: no pass/fail section
  std::string software_version;  // written in the identification
  double budget_hours = 48.0;    // duration of the navigation budget [h]
  std::string trajectory_path;   // SEQ.json: the budget along it too (navigate --budget --trajectory); empty: static only
};

/// One checked limit of the spec file.
struct LimitCheck {
  std::string name;       // state, group member or figure, e.g. "gyro.bias[0]", "navigation.position at 1 h"
  std::string criterion;  // "|estimate|", "1-sigma", "expanded (k = 2)"
  double value = 0.0;     // in `unit`
  double limit = 0.0;     // in `unit`
  std::string unit;       // engineering unit
  bool pass = false;
};

struct ReportOutcome {
  std::string html;
  std::vector<LimitCheck> checks;  // empty without a spec file
  bool pass = true;                // every check passed (true without a spec file)
  int figures = 0;                 // figures on the page
};

/// Reads the inputs, builds the page and writes it if out_path is set. Throws io::InputError naming
/// the file, the line or JSON path on bad input.
ReportOutcome report_run(const ReportRequest& request);

}  // namespace sinscal::report
