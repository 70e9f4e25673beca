// sinscal design --duration D --out SEQUENCE.json [--observe ...] [--model ...] [--terms ...]
//   [--config CAL.json] [--table TABLE.json] [--baseline SEQUENCE.json] [--json REPORT.json] [--seed N]
//   [--evaluations N] [--frontier LIST|none] [--program-sigma-deg S]
//
// Searches rotation programs the table can run within the duration for the smallest largest
// predicted 1-sigma / target over the parameters (design/objective.hpp; docs/design.md), writes the
// best one as a sequence file (runs::design_run) and prints its predicted sigma next to the baseline's
// (default the shipped 19-position program as it is) in engineering units. --json adds the report
// {"design": {"states", "predicted_sigma", ...}, "baseline": {...}, "frontier": [...]} (SI).
// Ctrl-C stops the search and writes the best program found so far.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "calibration_options.hpp"
#include "commands.hpp"
#include "engineering_units.hpp"
#include "shipped_files.hpp"
#include "sinscal/design/objective.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/term_names.hpp"
#include "sinscal/runs/design_run.hpp"

namespace sinscal::cli {

namespace {

// The command's options: the run's request, filled directly by the parser (its table, baseline
// and config may be shipped files' short names, resolved when the command runs), and the one
// option whose unit differs from the request's.
struct DesignOptionsCli {
  DesignOptionsCli() {
    request.table_path = "three_axis";  // the defaults are shipped files (cli/shipped_files.hpp)
    request.baseline_path = "imupos19";
  }
  runs::DesignRequest request;
  double allow_worse_percent = 0.0;  // --allow-worse [%]; the request's allowed_excess is a fraction
};

// Progress line refresh interval on stderr.
constexpr double kProgressInterval = 0.5;  // [s]
constexpr std::size_t kNameWidth = 32;

std::atomic<bool> g_interrupted{false};

extern "C" void on_interrupt(int) { g_interrupted.store(true); }

// Installs the SIGINT handler for its lifetime.
class InterruptScope {
 public:
  InterruptScope() { previous_ = std::signal(SIGINT, on_interrupt); }
  ~InterruptScope() { std::signal(SIGINT, previous_); }
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  void (*previous_)(int) = SIG_DFL;
};

using io::pad_left;
using io::pad_right;

std::string minutes(double seconds) { return io::format_fixed(seconds / 60.0, 1) + " min"; }

void print_side_by_side(std::ostream& out, const StateLayout& layout, const runs::ScoredSequence& design,
                        const runs::ScoredSequence& baseline) {
  out << "  " << pad_right("state", kNameWidth) << pad_right("unit", 8) << pad_left("target", 10)
      << pad_left("design", 12) << pad_left("baseline", 12) << pad_left("design/base", 13) << "\n";
  for (int i = NavIdx::size; i < layout.size(); ++i) {
    const std::string& name = layout.names()[static_cast<std::size_t>(i)];
    const EngineeringUnit unit = engineering_unit(layout.quantities()[static_cast<std::size_t>(i)]);
    const double k = 1.0 / unit.si_per_unit;
    out << "  " << pad_right(name, kNameWidth) << pad_right(unit.name, 8)
        << pad_left(io::format_fixed(design.score.target(i) * k, 4), 10)
        << pad_left(io::format_fixed(design.score.sigma(i) * k, 5), 12)
        << pad_left(io::format_fixed(baseline.score.sigma(i) * k, 5), 12)
        << pad_left(io::format_fixed(design.score.sigma(i) / baseline.score.sigma(i), 3), 13) << "\n";
  }
  // The largest ratio per group, its floor and the design's against the baseline's.
  out << "\n  largest sigma / target per group       design   baseline  design/base  floor\n";
  for (std::size_t k = 0; k < design.groups.size() && k < baseline.groups.size(); ++k) {
    const design::GroupRatio& d = design.groups[k];
    const design::GroupRatio& b = baseline.groups[k];
    out << "  " << pad_right(design::to_string(d.group), 36) << pad_left(io::format_fixed(d.ratio, 3), 9)
        << pad_left(io::format_fixed(b.ratio, 3), 11) << pad_left(io::format_fixed(d.ratio / b.ratio, 3), 13)
        << (d.floor > 0.0 ? pad_left(io::format_fixed(d.floor, 3), 7) : std::string()) << "\n";
  }
}

// The groups at their floor (no program moves them) and what bounds them.
void print_floors(std::ostream& out, const runs::ScoredSequence& design) {
  for (const design::GroupRatio& g : design.groups) {
    if (!g.at_floor()) continue;
    out << "  at its floor: " << design::to_string(g.group) << " " << io::format_fixed(g.ratio, 4) << " >= "
        << design::to_string(g.cause) << " = " << io::format_fixed(g.floor, 4) << " (within "
        << io::format_fixed(100.0 * (g.ratio / g.floor - 1.0), 1) << " %): no program of this duration does better\n";
  }
}

void print_report(std::ostream& text, const runs::DesignRequest& o, const runs::DesignOutcome& outcome) {
  const StateLayout& layout = outcome.model.layout;
  const runs::ScoredSequence& designed = outcome.designed;
  const runs::ScoredSequence& base = outcome.baseline;
  text << "sinscal design: " << runs::to_string(outcome.table.kind) << " table " << o.table_path << ", budget "
       << minutes(outcome.budget) << ", observe " << io::observation_name(outcome.config.observe) << ", model "
       << io::installation_model_name(outcome.config.model) << " (" << layout.size() << " states)\n"
       << "  design:   " << designed.duration << " s, " << outcome.search.program.steps.size() << " rotations, "
       << outcome.search.evaluations << " candidates (seed " << o.seed
       << (outcome.search.interrupted ? ", interrupted" : "") << "), worst sigma/target "
       << io::format_fixed(designed.score.worst_ratio, 4) << " ("
       << layout.names()[static_cast<std::size_t>(designed.score.worst_state)] << ")\n"
       << "  baseline: " << base.duration << " s (" << o.baseline_path << "), worst sigma/target "
       << io::format_fixed(base.score.worst_ratio, 4) << " ("
       << layout.names()[static_cast<std::size_t>(base.score.worst_state)] << ")\n";
  if (o.program_sigma_deg) {
    text << "  reference: the program (each commanded motion between the dwells observed as an attitude change, "
            "each angle known to "
         << io::format_significant(*o.program_sigma_deg, 6) << " deg; the zero velocity inside the dwells)\n";
  }
  if (designed.score.common_misalignment_removed) {
    text << "  velocity-only: installation sigma after removing the common misalignment (unobservable, "
            "docs/design.md)\n";
  }
  print_floors(text, designed);
  if (outcome.improved && outcome.worse_groups.empty()) {
    text << "  the design is better than the baseline (objective: docs/design.md) and no group is worse\n";
  } else if (outcome.improved) {
    text << "  the design is better than the baseline (objective: docs/design.md); worse, within the allowed "
         << io::format_fixed(100.0 * o.allowed_excess, 1) << " %, in ";
    for (std::size_t k = 0; k < outcome.worse_groups.size(); ++k) text << (k ? ", " : "") << outcome.worse_groups[k];
    text << "\n";
  } else if (outcome.worse_groups.empty()) {
    text << "  no program better than the baseline was found in " << outcome.search.evaluations
         << " candidates: the design matches the baseline's figures (side by side below)\n";
  } else {
    text << "  no program found that is not worse than the baseline in some group: the best candidate is worse in ";
    for (std::size_t k = 0; k < outcome.worse_groups.size(); ++k) text << (k ? ", " : "") << outcome.worse_groups[k];
    text << " (the baseline's figures beside it below)\n";
  }
  text << "\n  predicted 1-sigma at the end of the program\n";
  print_side_by_side(text, layout, designed, base);
  text << "\n  frontier (best worst sigma/target found per duration):\n";
  for (const nlohmann::json& f : outcome.report["frontier"]) {
    text << "    " << pad_left(minutes(f["duration_s"].get<double>()), 10) << "  "
         << io::format_fixed(f["worst_ratio"].get<double>(), 4) << "\n";
  }
}

int run_design(const DesignOptionsCli& o) {
  runs::DesignRequest request = o.request;
  if (!request.config_path.empty()) request.config_path = resolve_shipped_file(request.config_path, "configs");
  request.table_path = resolve_shipped_file(request.table_path, "tables");
  request.baseline_path = resolve_shipped_file(request.baseline_path, "sequences");
  request.allowed_excess = o.allow_worse_percent / 100.0;
  InterruptScope interrupt_scope;
  g_interrupted.store(false);
  request.stop = &g_interrupted;
  const auto started = std::chrono::steady_clock::now();
  double last_print = -1.0;
  request.on_progress = [&](const design::SearchProgress& p, double budget) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (elapsed - last_print < kProgressInterval && p.evaluation != p.evaluations) return;
    last_print = elapsed;
    std::cerr << "\rdesign " << minutes(budget) << ": " << p.evaluation << "/" << p.evaluations
              << " candidates, best worst sigma/target " << io::format_fixed(p.best_ratio, 4) << ", current "
              << io::format_fixed(p.current_ratio, 4) << ", " << io::format_fixed(elapsed, 0) << " s   " << std::flush;
  };
  request.on_search_end = [](const std::string& notice) {
    std::cerr << "\n";
    if (!notice.empty()) std::cerr << notice << "\n";
  };
  const runs::DesignOutcome outcome = runs::design_run(request);

  std::ostringstream text;
  print_report(text, request, outcome);
  text << "\nsequence written to " << request.out_path << "\n";
  if (!request.json_path.empty()) text << "report written to " << request.json_path << "\n";
  std::cout << text.str() << std::flush;
  return 0;
}

CLI::Validator non_empty_path() {
  return CLI::Validator([](const std::string& path) { return path.empty() ? std::string("empty file name") : std::string(); },
                        "PATH");
}

}  // namespace

void add_design_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<DesignOptionsCli>();
  CLI::App* sub = app.add_subcommand(
      "design",
      "Design a rotation program: the sequence the table can run within the duration with the smallest largest "
      "predicted 1-sigma / target over the parameters (covariance analysis, no data), next to a baseline");
  sub->add_option("--duration", options->request.duration, "time budget with a unit, e.g. \"40 min\"")
      ->required()
      ->type_name("D");
  sub->add_option("--out", options->request.out_path, "designed sequence (docs/formats.md section 4), written atomically")
      ->required()
      ->type_name("SEQUENCE.json")
      ->check(non_empty_path());
  add_observe_option(*sub, options->request.observe, "observations (default velocity+attitude)");
  add_model_option(*sub, options->request.model, "installation model (default full)");
  add_terms_option(*sub, options->request.terms,
                   "real-data and model terms, as calibrate's --terms: " + io::imu_extra_term_names());
  sub->add_option("--config", options->request.config_path, "calibration config: noise, priors, filter rate (as calibrate)")
      ->type_name("CAL.json");
  sub->add_option("--table", options->request.table_path, "turntable file or shipped table (default three_axis)")
      ->type_name("TABLE.json");
  sub->add_option("--baseline", options->request.baseline_path, "baseline sequence or shipped sequence (default imupos19)")
      ->type_name("SEQUENCE.json");
  sub->add_option("--json", options->request.json_path, "report (SI units), written atomically")
      ->type_name("REPORT.json")
      ->check(non_empty_path());
  sub->add_option("--seed", options->request.seed, "random seed of the search (default 1)");
  sub->add_option("--evaluations", options->request.evaluations, "candidate programs scored (default 2000)")
      ->check(CLI::Range(1, 10000000));
  sub->add_option("--allow-worse", options->allow_worse_percent,
                  "percent by which a group's largest sigma/target may exceed the baseline's (default 0: none)")
      ->check(CLI::Range(0.0, 100.0))
      ->type_name("PCT");
  sub->add_option("--frontier", options->request.frontier,
                  "durations of the frontier, e.g. \"20 min,60 min\" (default 0.5, 0.75, 1.5 times the budget; none)")
      ->type_name("LIST");
  sub->add_option("--program-sigma-deg", options->request.program_sigma_deg,
                  "score the candidates with the program reference (reference_kind \"program\"): the zero velocity "
                  "inside the dwells, each commanded motion as an attitude change with this 1-sigma per angle [deg]; "
                  "with --observe velocity")
      ->check(positive_number());
  commands.push_back({sub, [options] { return run_design(*options); }});
}

}  // namespace sinscal::cli
