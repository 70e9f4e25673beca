// The design of a rotation program, from the options to the sequence file and the report JSON: what
// `sinscal design` and the Python module's sinscal.design() both call, so that both write the same
// bytes. The search itself is design/search.hpp; the report's shape is docs/formats.md section 6 and
// docs/design.md.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sinscal/design/objective.hpp"
#include "sinscal/design/search.hpp"
#include "sinscal/filter/calibrator.hpp"
#include "sinscal/runs/table_json.hpp"

namespace sinscal::runs {

/// The options of `sinscal design` (docs/formats.md section 6, docs/design.md); file names are paths
/// (the callers resolve the short names of shipped files).
struct DesignRequest {
  std::string duration;                       // time budget with a unit, e.g. "40 min"
  std::string out_path;                       // SEQUENCE.json, written atomically (required)
  std::string json_path;                      // REPORT.json, written atomically; empty: not written
  Observation observe = Observation::velocity_attitude;
  InstallationModel model = InstallationModel::full;
  std::optional<ImuExtraTerms> terms;         // real-data terms; empty: the config's
  std::string config_path;                    // CAL.json; empty: the defaults
  std::string table_path;                     // TABLE.json
  std::string baseline_path;                  // SEQUENCE.json of the baseline
  std::uint64_t seed = 1;                     // random seed of the search
  int evaluations = 2000;                     // candidates of the main search (>= 1)
  double allowed_excess = 0.0;                // a group may be worse than the baseline's by this fraction
                                              // (0: no group worse; --allow-worse in percent)
  std::string frontier;                       // durations, e.g. "20 min,60 min"; empty: 0.5, 0.75 and 1.5
                                              // times the budget; "none": no frontier
  // Set: the candidates scored with the program reference (reference_kind "program"), each
  // commanded angle known to this 1-sigma [deg]; observe must be velocity (as observability's).
  std::optional<double> program_sigma_deg;
  /// Called after every candidate with the budget [s] of the search it belongs to (optional).
  std::function<void(const design::SearchProgress&, double budget)> on_progress;
  /// Called when each search ends (the main one, then one per frontier duration) with a notice, empty
  /// when there is none: the search was interrupted, or a frontier duration was skipped and why.
  std::function<void(const std::string& notice)> on_search_end;
  const std::atomic<bool>* stop = nullptr;    // when set: the search stops and keeps the best so far
};

/// A sequence and its predicted accuracy.
struct ScoredSequence {
  std::string path;            // its file
  double duration = 0.0;       // [s]
  design::Score score;
  Eigen::VectorXd raw_sigma;   // predicted 1-sigma before removing the common misalignment (SI)
  std::vector<design::GroupRatio> groups;  // largest sigma / target per group and its floor
};

struct DesignOutcome {
  TableFile table;                   // as read; site and rate from the baseline when the file has none
  CalibrationConfig config;          // the calibration the design is scored for
  design::ScoringModel model;
  double budget = 0.0;               // [s]
  design::SearchResult search;       // the main search
  ScoredSequence designed;           // the written sequence, scored as it reads back
  ScoredSequence baseline;
  bool improved = false;             // the design is better than the baseline in the objective's order
                                     // and no group worse (else the search found nothing better)
  bool within_baseline = false;      // no group worse than the baseline's by more than allowed_excess
  std::vector<std::string> worse_groups;  // groups whose ratio is above the baseline's (kRatioTie)
  std::vector<std::string> notices;  // the non-empty notices passed to on_search_end
  nlohmann::json sequence;           // the --out file's content
  nlohmann::json report;             // the --json file's content: design, baseline, frontier, search
};

/// Reads the table, the baseline and the config, searches, scores the design and the baseline and
/// writes the sequence (and the report if asked) once everything is computed. Throws InputError
/// naming the option or the file (and JSON path) on bad input, or when no program fits the budget.
DesignOutcome design_run(const DesignRequest& request);

}  // namespace sinscal::runs
