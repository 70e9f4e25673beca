// sinscal design --duration D --out SEQUENCE.json [--observe ...] [--model ...] [--terms ...]
//   [--config CAL.json] [--table TABLE.json] [--baseline SEQUENCE.json] [--json REPORT.json] [--seed N]
//   [--evaluations N] [--frontier LIST|none]
//
// Searches rotation programs the table can run within the duration for the smallest largest
// predicted 1-sigma / target over the parameters (design/objective.hpp; docs/design.md), writes the
// best one as a SPEC sequence file and prints its predicted sigma next to the baseline's (default
// the shipped 19-position program as it is) in engineering units. --json adds the report
// {"design": {"states", "predicted_sigma", ...}, "baseline": {...}, "frontier": [...]} (SI).
// Ctrl-C stops the search and writes the best program found so far.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "shipped_files.hpp"
#include "engineering_units.hpp"
#include "sinscal/design/objective.hpp"
#include "sinscal/design/search.hpp"
#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/table_json.hpp"
#include "sinscal/io/units.hpp"

namespace sinscal::cli {

namespace {

struct DesignOptionsCli {
  std::string duration;                          // "40 min"
  std::string out_path;                          // SEQUENCE.json
  std::string observe = "velocity+attitude";
  std::string model = "full";
  std::string terms;                             // empty: the config file's
  std::string config_path;
  std::string table_path = "three_axis";        // a path or a shipped table's short name
  std::string baseline_path = "imupos19";       // a path or a shipped sequence's short name
  std::string json_path;
  std::uint64_t seed = 1;
  int evaluations = 2000;
  std::string frontier;                          // empty: 0.5, 0.75, 1.5 times the duration; "none"
};

// Frontier durations by default, as fractions of --duration, and the share of the evaluations each gets.
constexpr double kFrontierFractions[] = {0.5, 0.75, 1.5};
constexpr int kFrontierEvaluationDivisor = 4;
constexpr int kFrontierMinEvaluations = 20;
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

std::string pad_right(const std::string& text, std::size_t width) {
  return text.size() >= width ? text + " " : text + std::string(width - text.size(), ' ');
}

std::string pad_left(const std::string& text, std::size_t width) {
  return text.size() >= width ? " " + text : std::string(width - text.size(), ' ') + text;
}

std::string minutes(double seconds) { return io::format_fixed(seconds / 60.0, 1) + " min"; }

double duration_of(const TurntableSequence& sequence) { return TurntableTrajectory(sequence).duration(); }

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

struct Scored {
  std::string label;
  std::string path;
  double duration = 0.0;
  design::Score score;
  Eigen::VectorXd raw_sigma;   // before removing the common misalignment
};

nlohmann::json scored_json(const Scored& s, const StateLayout& layout) {
  return {{"sequence", s.path},
          {"duration_s", s.duration},
          {"states", layout.names()},
          {"predicted_sigma", vector_json(s.score.sigma)},
          {"predicted_sigma_before_common_misalignment_removal", vector_json(s.raw_sigma)},
          {"target", vector_json(s.score.target)},
          {"ratio", vector_json(s.score.ratio)},
          {"worst_ratio", s.score.worst_ratio},
          {"worst_state", layout.names()[static_cast<std::size_t>(s.score.worst_state)]},
          {"common_misalignment_removed", s.score.common_misalignment_removed}};
}

Scored score_sequence(const design::ScoringModel& model, const design::Targets& targets,
                      const TurntableSequence& sequence, const std::string& label, const std::string& path) {
  const TurntableTrajectory trajectory(sequence);
  const design::Prediction prediction = design::predict_covariance(model, trajectory);
  Scored s;
  s.label = label;
  s.path = path;
  s.duration = trajectory.duration();
  s.score = design::score_prediction(model, prediction, targets, trajectory.at(0.0).C_n_b);
  s.raw_sigma = prediction.sigma;
  return s;
}

void print_side_by_side(std::ostream& out, const StateLayout& layout, const Scored& design, const Scored& baseline) {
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
  // The largest ratio per group.
  const std::vector<design::TargetGroup> groups = design::target_groups(layout);
  out << "\n  largest sigma / target per group       design   baseline\n";
  for (const design::TargetGroup g :
       {design::TargetGroup::gyro_bias, design::TargetGroup::gyro_scale_factor, design::TargetGroup::gyro_installation,
        design::TargetGroup::accelerometer_bias, design::TargetGroup::accelerometer_scale_factor,
        design::TargetGroup::accelerometer_installation, design::TargetGroup::real_data_term}) {
    double d = 0.0;
    double b = 0.0;
    bool any = false;
    for (int i = NavIdx::size; i < layout.size(); ++i) {
      if (groups[static_cast<std::size_t>(i)] != g) continue;
      any = true;
      d = std::max(d, design.score.ratio(i));
      b = std::max(b, baseline.score.ratio(i));
    }
    if (!any) continue;
    out << "  " << pad_right(design::to_string(g), 36) << pad_left(io::format_fixed(d, 3), 9)
        << pad_left(io::format_fixed(b, 3), 11) << "\n";
  }
}

std::vector<double> frontier_durations(const DesignOptionsCli& o, double duration) {
  std::vector<double> durations;
  if (o.frontier == "none") return durations;
  if (o.frontier.empty()) {
    for (const double f : kFrontierFractions) durations.push_back(std::round(f * duration));
    return durations;
  }
  std::stringstream list(o.frontier);
  std::string item;
  while (std::getline(list, item, ',')) {
    try {
      const double d = io::parse_quantity(item, io::Dimension::time);
      if (!(d > 0.0)) throw std::invalid_argument("expected a positive duration");
      durations.push_back(d);
    } catch (const std::invalid_argument& e) {
      throw io::InputError("--frontier: \"" + item + "\": " + e.what());
    }
  }
  return durations;
}

int run_design(const DesignOptionsCli& given) {
  // The defaults and short names are shipped files (cli/shipped_files.hpp).
  DesignOptionsCli o = given;
  o.table_path = resolve_shipped_file(o.table_path, "tables");
  o.baseline_path = resolve_shipped_file(o.baseline_path, "sequences");
  if (!o.config_path.empty()) o.config_path = resolve_shipped_file(o.config_path, "configs");
  double duration = 0.0;
  try {
    duration = io::parse_quantity(o.duration, io::Dimension::time);
  } catch (const std::invalid_argument& e) {
    throw io::InputError("--duration: " + std::string(e.what()));
  }
  if (!(duration > 0.0)) throw io::InputError("--duration: expected a positive duration, got \"" + o.duration + "\"");
  const std::vector<double> frontier = frontier_durations(o, duration);

  const TurntableSequence baseline = io::load_sequence(o.baseline_path);
  io::TableFile table_file = io::load_table(o.table_path);
  design::Table& table = table_file.table;
  if (!table_file.has_site) {
    table.site = baseline.site;
    table.gravity = baseline.gravity;
  }
  if (!table_file.has_rate) table.rate_hz = baseline.rate_hz;

  CalibrationConfig config;
  if (!o.config_path.empty()) io::load_calibration_config(o.config_path, config);
  config.observe = o.observe == "velocity" ? Observation::velocity : Observation::velocity_attitude;
  config.model = *installation_model_from_name(o.model);
  if (!o.terms.empty()) config.extra_terms = parse_imu_extra_terms(o.terms);  // checked at parse time
  config.site = table.site;
  config.gravity = table.gravity;
  design::ScoringModel model;
  try {
    model = design::scoring_model(config);
    (void)design::table_rotation_duration(table, 1);
  } catch (const std::invalid_argument& e) {
    throw io::InputError((o.config_path.empty() ? o.table_path : o.config_path) + ": " + e.what());
  }
  const design::Targets targets;

  // Search: from the baseline's program when the table can run it, otherwise from a random one.
  design::SearchOptions options;
  options.duration = duration;
  options.seed = o.seed;
  options.evaluations = o.evaluations;
  options.start = design::program_of(table, baseline);
  InterruptScope interrupt_scope;
  g_interrupted.store(false);
  const auto started = std::chrono::steady_clock::now();
  double last_print = -1.0;
  const auto progress = [&](const design::SearchProgress& p) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (elapsed - last_print < kProgressInterval && p.evaluation != p.evaluations) return;
    last_print = elapsed;
    std::cerr << "\rdesign " << minutes(options.duration) << ": " << p.evaluation << "/" << p.evaluations
              << " candidates, best worst sigma/target " << io::format_fixed(p.best_ratio, 4) << ", current "
              << io::format_fixed(p.current_ratio, 4) << ", " << io::format_fixed(elapsed, 0) << " s   " << std::flush;
  };
  design::SearchResult result;
  try {
    result = design::search_program(table, model, targets, options, progress, &g_interrupted);
  } catch (const std::invalid_argument& e) {
    throw io::InputError(o.table_path + ": " + e.what());
  }
  std::cerr << "\n";
  if (result.interrupted) {
    std::cerr << "design: interrupted after " << result.evaluations << " candidates: writing the best so far\n";
  }

  // The frontier: the best largest ratio for a few other durations (shorter searches).
  nlohmann::json frontier_json = nlohmann::json::array();
  frontier_json.push_back({{"duration_s", duration_of(result.sequence)},
                           {"budget_s", duration},
                           {"worst_ratio", result.score.worst_ratio},
                           {"evaluations", result.evaluations}});
  for (const double d : frontier) {
    if (g_interrupted.load()) break;
    design::SearchOptions f = options;
    f.duration = d;
    f.evaluations = std::max(kFrontierMinEvaluations, o.evaluations / kFrontierEvaluationDivisor);
    f.start.reset();
    try {
      const design::SearchResult r = design::search_program(table, model, targets, f, progress, &g_interrupted);
      std::cerr << "\n";
      frontier_json.push_back({{"duration_s", duration_of(r.sequence)},
                               {"budget_s", d},
                               {"worst_ratio", r.score.worst_ratio},
                               {"evaluations", r.evaluations}});
    } catch (const std::invalid_argument& e) {
      std::cerr << "\ndesign: frontier " << minutes(d) << " skipped: " << e.what() << "\n";
    }
  }
  std::sort(frontier_json.begin(), frontier_json.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a["budget_s"].get<double>() < b["budget_s"].get<double>();
  });

  const std::string description = "designed by sinscal design for a " + std::string(io::to_string(table_file.kind)) +
                                  " table within " + minutes(duration) + ", observe " + to_string(config.observe) +
                                  ", model " + std::string(installation_model_name(config.model)) + ", seed " +
                                  std::to_string(o.seed) + ": worst predicted sigma/target " +
                                  io::format_fixed(result.score.worst_ratio, 4);
  const nlohmann::json sequence_json = io::sequence_to_json(result.sequence, description);
  // The file must read back as the sequence that was scored.
  const TurntableSequence reread = io::read_sequence(io::JsonView(sequence_json, o.out_path));
  const Scored designed = score_sequence(model, targets, reread, "design", o.out_path);
  const Scored base = score_sequence(model, targets, baseline, "baseline", o.baseline_path);

  std::ostringstream text;
  text << "sinscal design: " << io::to_string(table_file.kind) << " table " << o.table_path << ", budget "
       << minutes(duration) << ", observe " << to_string(config.observe) << ", model "
       << installation_model_name(config.model) << " (" << model.layout.size() << " states)\n"
       << "  design:   " << designed.duration << " s, " << result.program.steps.size() << " rotations, "
       << result.evaluations << " candidates (seed " << o.seed << (result.interrupted ? ", interrupted" : "")
       << "), worst sigma/target " << io::format_fixed(designed.score.worst_ratio, 4) << " ("
       << model.layout.names()[static_cast<std::size_t>(designed.score.worst_state)] << ")\n"
       << "  baseline: " << base.duration << " s (" << o.baseline_path << "), worst sigma/target "
       << io::format_fixed(base.score.worst_ratio, 4) << " ("
       << model.layout.names()[static_cast<std::size_t>(base.score.worst_state)] << ")\n";
  if (designed.score.common_misalignment_removed) {
    text << "  velocity-only: installation sigma after removing the common misalignment (unobservable, "
            "docs/design.md)\n";
  }
  text << "\n  predicted 1-sigma at the end of the program\n";
  print_side_by_side(text, model.layout, designed, base);
  text << "\n  frontier (best worst sigma/target found per duration):\n";
  for (const nlohmann::json& f : frontier_json) {
    text << "    " << pad_left(minutes(f["duration_s"].get<double>()), 10) << "  "
         << io::format_fixed(f["worst_ratio"].get<double>(), 4) << "\n";
  }

  nlohmann::json report;
  report["design"] = scored_json(designed, model.layout);
  report["baseline"] = scored_json(base, model.layout);
  report["frontier"] = frontier_json;
  report["search"] = {{"seed", o.seed},
                      {"evaluations", result.evaluations},
                      {"interrupted", result.interrupted},
                      {"budget_s", duration},
                      {"table", o.table_path},
                      {"table_kind", io::to_string(table_file.kind)},
                      {"calibration", io::calibration_settings_to_json(config)}};
  io::write_file_atomically(o.out_path, io::dump_json(sequence_json));
  text << "\nsequence written to " << o.out_path << "\n";
  if (!o.json_path.empty()) {
    io::write_file_atomically(o.json_path, io::dump_json(report));
    text << "report written to " << o.json_path << "\n";
  }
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
  sub->add_option("--duration", options->duration, "time budget with a unit, e.g. \"40 min\"")
      ->required()
      ->type_name("D");
  sub->add_option("--out", options->out_path, "designed sequence (docs/formats.md section 4), written atomically")
      ->required()
      ->type_name("SEQUENCE.json")
      ->check(non_empty_path());
  sub->add_option("--observe", options->observe, "observations (default velocity+attitude)")
      ->check(CLI::IsMember({"velocity", "velocity+attitude"}));
  sub->add_option("--model", options->model, "installation model (default full)")
      ->check(CLI::IsMember({"full", "lower-triangular", "misalignment", "gyro-full-accel-lower", "psins"}));
  sub->add_option("--terms", options->terms,
                  "real-data terms: size-effect,quadratic-scale-factor,g-sensitivity,time-offset (or all, none)")
      ->check(CLI::Validator(
          [](const std::string& list) {
            try {
              if (parse_imu_extra_terms(list).table_lever_arm) {
                return std::string("the design scorer does not model the table lever arm");
              }
              return std::string();
            } catch (const std::invalid_argument& e) {
              return std::string(e.what());
            }
          },
          "TERMS"));
  sub->add_option("--config", options->config_path, "calibration config: noise, priors, filter rate (as calibrate)")
      ->type_name("CAL.json");
  sub->add_option("--table", options->table_path, "turntable file or shipped table (default three_axis)")
      ->type_name("TABLE.json");
  sub->add_option("--baseline", options->baseline_path, "baseline sequence or shipped sequence (default imupos19)")
      ->type_name("SEQUENCE.json");
  sub->add_option("--json", options->json_path, "report (SI units), written atomically")
      ->type_name("REPORT.json")
      ->check(non_empty_path());
  sub->add_option("--seed", options->seed, "random seed of the search (default 1)");
  sub->add_option("--evaluations", options->evaluations, "candidate programs scored (default 2000)")
      ->check(CLI::Range(1, 10000000));
  sub->add_option("--frontier", options->frontier,
                  "durations of the frontier, e.g. \"20 min,60 min\" (default 0.5, 0.75, 1.5 times the budget; none)")
      ->type_name("LIST");
  commands.push_back({sub, [options] { return run_design(*options); }});
}

}  // namespace sinscal::cli
