#include "sinscal/runs/design_run.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/unit_strings.hpp"
#include "sinscal/runs/observability_run.hpp"

namespace sinscal::runs {

namespace {

// Frontier durations by default, as fractions of the budget, and the share of the evaluations each gets.
constexpr double kFrontierFractions[] = {0.5, 0.75, 1.5};
constexpr int kFrontierEvaluationDivisor = 4;
constexpr int kFrontierMinEvaluations = 20;

std::string minutes(double seconds) { return io::format_fixed(seconds / 60.0, 1) + " min"; }

double duration_of(const TurntableSequence& sequence) { return TurntableTrajectory(sequence).duration(); }

using io::vector_json;

nlohmann::json groups_json(const std::vector<design::GroupRatio>& groups) {
  nlohmann::json out = nlohmann::json::array();
  for (const design::GroupRatio& g : groups) {
    nlohmann::json item = {{"group", design::to_string(g.group)}, {"ratio", g.ratio}, {"at_floor", g.at_floor()}};
    if (g.floor > 0.0) {
      item["floor"] = g.floor;
      item["floor_cause"] = design::to_string(g.cause);
    }
    out.push_back(item);
  }
  return out;
}

nlohmann::json scored_json(const ScoredSequence& s, const StateLayout& layout) {
  return {{"sequence", s.path},
          {"groups", groups_json(s.groups)},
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

ScoredSequence score_sequence(const design::ScoringModel& model, const design::Targets& targets,
                              const TurntableSequence& sequence, const std::string& path) {
  const TurntableTrajectory trajectory(sequence);
  const design::Prediction prediction = design::predict_covariance(model, trajectory);
  ScoredSequence s;
  s.path = path;
  s.duration = trajectory.duration();
  s.score = design::score_prediction(model, prediction, targets, trajectory.at(0.0).C_n_b);
  s.raw_sigma = prediction.sigma;
  s.groups = design::group_ratios(model, s.score, s.score.duration);
  return s;
}

double parse_budget(const std::string& text) {
  double duration = 0.0;
  try {
    duration = io::parse_quantity(text, io::Dimension::time);
  } catch (const std::invalid_argument& e) {
    throw io::UsageError("--duration: " + std::string(e.what()));
  }
  if (!(duration > 0.0)) throw io::UsageError("--duration: expected a positive duration, got \"" + text + "\"");
  return duration;
}

std::vector<double> frontier_durations(const std::string& frontier, double duration) {
  std::vector<double> durations;
  if (frontier == "none") return durations;
  if (frontier.empty()) {
    for (const double f : kFrontierFractions) durations.push_back(std::round(f * duration));
    return durations;
  }
  std::stringstream list(frontier);
  std::string item;
  while (std::getline(list, item, ',')) {
    try {
      const double d = io::parse_quantity(item, io::Dimension::time);
      if (!(d > 0.0)) throw std::invalid_argument("expected a positive duration");
      durations.push_back(d);
    } catch (const std::invalid_argument& e) {
      throw io::UsageError("--frontier: \"" + item + "\": " + e.what());
    }
  }
  return durations;
}

/// The calibration the design is scored for: the config file, the command's options, the table's site.
CalibrationConfig design_config(const DesignRequest& o, const design::Table& table) {
  CalibrationConfig config = io::command_config(o.config_path, o.model, o.terms);
  config.observe = o.observe;
  config.site = table.site;
  config.gravity = table.gravity;
  return config;
}

nlohmann::json frontier_point(const design::SearchResult& r, double budget) {
  return {{"duration_s", duration_of(r.sequence)},
          {"budget_s", budget},
          {"worst_ratio", r.score.worst_ratio},
          {"evaluations", r.evaluations}};
}

bool stopped(const DesignRequest& o) { return o.stop != nullptr && o.stop->load(); }

void notify(const DesignRequest& o, DesignOutcome& outcome, const std::string& notice) {
  if (!notice.empty()) outcome.notices.push_back(notice);
  if (o.on_search_end) o.on_search_end(notice);
}

/// The main search, then the frontier: the best largest ratio for the other durations (shorter searches).
nlohmann::json run_searches(const DesignRequest& o, const TurntableSequence& baseline, const design::Targets& targets,
                            DesignOutcome& outcome) {
  outcome.baseline = score_sequence(outcome.model, targets, baseline, o.baseline_path);
  const design::Table& table = outcome.table.table;
  design::SearchOptions options;
  options.duration = outcome.budget;
  options.seed = o.seed;
  options.evaluations = o.evaluations;
  // From the baseline's program when the table can run it, otherwise from the greedy construction;
  // no group may end worse than the baseline's.
  options.start = design::program_of(table, baseline);
  options.baseline = outcome.baseline.groups;
  options.allowed_excess = o.allowed_excess;
  const auto progress_for = [&o](double budget) {
    return o.on_progress ? std::function<void(const design::SearchProgress&)>(
                               [&o, budget](const design::SearchProgress& p) { o.on_progress(p, budget); })
                         : nullptr;
  };
  try {
    outcome.search =
        design::search_program(table, outcome.model, targets, options, progress_for(options.duration), o.stop);
  } catch (const std::invalid_argument& e) {
    throw io::InputError(o.table_path + ": " + e.what());
  }
  notify(o, outcome,
         outcome.search.interrupted ? "design: interrupted after " + std::to_string(outcome.search.evaluations) +
                                          " candidates: writing the best so far"
                                    : std::string());

  nlohmann::json frontier = nlohmann::json::array();
  frontier.push_back(frontier_point(outcome.search, outcome.budget));
  for (const double d : frontier_durations(o.frontier, outcome.budget)) {
    if (stopped(o)) break;
    design::SearchOptions f = options;
    f.duration = d;
    f.evaluations = std::max(kFrontierMinEvaluations, o.evaluations / kFrontierEvaluationDivisor);
    f.start.reset();
    f.baseline.clear();  // the baseline's ratios hold at its own duration only
    try {
      const design::SearchResult r = design::search_program(table, outcome.model, targets, f, progress_for(d), o.stop);
      notify(o, outcome, "");
      frontier.push_back(frontier_point(r, d));
    } catch (const std::invalid_argument& e) {
      notify(o, outcome, "design: frontier " + minutes(d) + " skipped: " + e.what());
    }
  }
  std::sort(frontier.begin(), frontier.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a["budget_s"].get<double>() < b["budget_s"].get<double>();
  });
  return frontier;
}

}  // namespace

DesignOutcome design_run(const DesignRequest& o) {
  DesignOutcome outcome;
  outcome.budget = parse_budget(o.duration);
  (void)frontier_durations(o.frontier, outcome.budget);  // bad durations fail before the work
  if (o.out_path.empty()) throw io::UsageError("--out: expected a file name for the designed sequence");
  if (!(o.allowed_excess >= 0.0)) throw io::UsageError("--allow-worse: expected a percentage of at least 0");
  if (o.evaluations < 1) throw io::UsageError("--evaluations: expected at least 1, got " + std::to_string(o.evaluations));

  const TurntableSequence baseline = io::load_sequence(o.baseline_path);
  outcome.table = load_table(o.table_path);
  design::Table& table = outcome.table.table;
  if (!outcome.table.has_site) {
    table.site = baseline.site;
    table.gravity = baseline.gravity;
  }
  if (!outcome.table.has_rate) table.rate_hz = baseline.rate_hz;
  outcome.config = design_config(o, table);
  const std::optional<double> angle_sigma = program_angle_sigma(o.program_sigma_deg, outcome.config.observe);
  try {
    outcome.model = design::scoring_model(outcome.config, angle_sigma);
    (void)design::table_rotation_duration(table, 1);
  } catch (const std::invalid_argument& e) {
    throw io::InputError((o.config_path.empty() ? o.table_path : o.config_path) + ": " + e.what());
  }
  const design::Targets targets;
  const nlohmann::json frontier = run_searches(o, baseline, targets, outcome);

  const CalibrationConfig& config = outcome.config;
  const std::string description =
      "designed by sinscal design for a " + std::string(to_string(outcome.table.kind)) + " table within " +
      minutes(outcome.budget) + ", observe " + std::string(io::observation_name(config.observe)) + ", model " +
      std::string(io::installation_model_name(config.model)) +
      (o.program_sigma_deg ? ", program reference " + io::format_significant(*o.program_sigma_deg, 6) + " deg" : "") +
      ", seed " + std::to_string(o.seed) +
      ": worst predicted sigma/target " + io::format_fixed(outcome.search.score.worst_ratio, 4);
  outcome.sequence = io::sequence_to_json(outcome.search.sequence, description);
  // The file must read back as the sequence that was scored.
  const TurntableSequence reread = io::read_sequence(io::JsonView(outcome.sequence, o.out_path));
  outcome.designed = score_sequence(outcome.model, targets, reread, o.out_path);
  // Against the baseline: better in the objective's order, and the groups worse than the baseline's.
  const design::Assessment designed =
      design::assess(outcome.designed.groups, outcome.baseline.groups, o.allowed_excess);
  const design::Assessment base = design::assess(outcome.baseline.groups, outcome.baseline.groups);
  outcome.improved = designed.within_baseline() && design::assessed_better(designed, base);
  outcome.within_baseline = designed.within_baseline();
  for (std::size_t k = 0; k < outcome.designed.groups.size(); ++k) {
    if (outcome.designed.groups[k].ratio > outcome.baseline.groups[k].ratio * (1.0 + design::kRatioTie)) {
      outcome.worse_groups.push_back(design::to_string(outcome.designed.groups[k].group));
    }
  }

  nlohmann::json& report = outcome.report;
  report["design"] = scored_json(outcome.designed, outcome.model.layout);
  report["baseline"] = scored_json(outcome.baseline, outcome.model.layout);
  report["frontier"] = frontier;
  report["comparison"] = {{"improved", outcome.improved},
                          {"within_baseline", outcome.within_baseline},
                          {"allowed_excess", o.allowed_excess},
                          {"excess", designed.excess},
                          {"worse_groups", outcome.worse_groups},
                          {"minimax", designed.minimax},
                          {"baseline_minimax", base.minimax},
                          {"geometric_mean", designed.geometric_mean},
                          {"baseline_geometric_mean", base.geometric_mean}};
  report["search"] = {{"seed", o.seed},
                      {"evaluations", outcome.search.evaluations},
                      {"interrupted", outcome.search.interrupted},
                      {"budget_s", outcome.budget},
                      {"table", o.table_path},
                      {"table_kind", to_string(outcome.table.kind)},
                      {"calibration", io::calibration_settings_to_json(config)}};
  if (o.program_sigma_deg) report["search"]["program_sigma_deg"] = *o.program_sigma_deg;
  std::vector<std::pair<std::string, std::string>> files{{o.out_path, io::dump_json(outcome.sequence)}};
  if (!o.json_path.empty()) files.emplace_back(o.json_path, io::dump_json(report));
  io::write_files_atomically(files);
  return outcome;
}

}  // namespace sinscal::runs
