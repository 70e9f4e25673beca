// The search for a rotation program: what a turntable can do (Table), a program in the search's
// own coordinates (Program: a mounting, then steps of one rotation followed by a dwell, the dwell
// lengths as weights of the time left after the rotations), its turntable sequence (to_sequence),
// and simulated annealing over programs (Kirkpatrick, Gelatt & Vecchi 1983) scored by
// score_trajectory (objective.hpp), seeded and reproducible.
//
// The chain starts from `SearchOptions::start` or else from a greedy construction: one step
// (rotation, +90 / -90 / 180 deg) at a time, the one of lowest energy over its share of the budget,
// about duration / 135 s steps (imupos19's density), its candidates counted as evaluations.
// Moves (one per candidate, chosen uniformly among those that apply): another table rotation for
// one step, another angle (+-90, +-180 deg, a whole turn), the angle's sign flipped, a step inserted
// or removed, a dwell weight scaled by exp(N(0, 0.5^2)), two steps swapped, another cruise rate for
// one step (the table's maximum, half or a quarter of it; the ramps are the table's acceleration),
// another mounting, a whole turn added to or taken from one step (the same orientation after it,
// up to +-450 deg). Candidates are scored by CachedScorer (scorer.hpp), which reuses the dwells and
// turns they share. The acceptance test is Metropolis' on the energy E = log of the power mean
// (p = 8) of the group ratios, each at least (1 + kFloorBand) times its floor (objective.hpp), plus
// the mean log group ratio (the geometric mean), plus 10 times the log excess of each group over the
// baseline's (SearchOptions::baseline; a soft constraint the chain may cross), at a temperature
// falling geometrically from 0.05 to 0.001 over the evaluations; half way the chain restarts from
// the best program found. The best program is the first in the objective's order (assessed_better:
// within the baseline first, then the smallest largest group ratio with the floors raised, then the
// smallest geometric mean); ties to the earlier. Started from the baseline's own program, the search
// therefore never returns a program worse than the baseline in any group (kRatioTie).
//
// The last SearchOptions::refine_share of the evaluations go to a local refinement from the
// annealing's best (docs/design.md "Local refinement"): coordinate descent, each dwell weight scaled
// up and down by a factor (1.3, then its square roots down to 1.01 after a sweep without a gain),
// then every single-step change (sign, a whole turn, rotation, cruise rate), a change kept if it
// lowers the log of the power mean (p = 32) of every state's sigma / target (floors raised) plus a
// tenth of the mean log group ratio and stays within the baseline. Deterministic; the result is
// never after the annealing's best in the objective's order.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "sinscal/design/objective.hpp"
#include "sinscal/mechanization/turntable.hpp"

namespace sinscal::design {

/// One rotation the table can make: about a coordinate axis fixed in the body or in n.
struct TableRotation {
  RotationAxis axis = RotationAxis::x;
  RotationFrame frame = RotationFrame::body;
};

/// What the turntable can do, SI.
struct Table {
  std::vector<TableRotation> rotations;          // at least one
  double max_rate = 0.17453292519943295;         // cruise rate of every rotation [rad/s] (10 deg/s)
  std::optional<double> max_accel;               // angular acceleration [rad/s^2]; empty: instant start/stop
  double min_dwell = 10.0;                       // shortest dwell [s]
  std::vector<Quaternion> mountings{Quaternion::Identity()};  // initial attitudes q_n_b the fixture allows
  Geodetic site;                                 // the table's site
  GravityModel gravity;                          // normal gravity unless surveyed
  double rate_hz = 100.0;                        // IMU sample rate of the sequence [Hz]
};

/// One step of a program: a table rotation by quarter_turns * 90 deg, then a dwell.
struct ProgramStep {
  int rotation = 0;            // index into Table::rotations
  int quarter_turns = 1;       // +-1 .. +-5
  double dwell_weight = 1.0;   // share of the dwell time (> 0)
  int rate_halvings = 0;       // cruise rate Table::max_rate / 2^rate_halvings (0, 1 or 2)
};

/// A program: a first dwell at the mounting's attitude, then the steps.
struct Program {
  int mounting = 0;                 // index into Table::mountings
  double first_dwell_weight = 1.0;  // share of the dwell time (> 0)
  std::vector<ProgramStep> steps;
};

/// The duration of one rotation of the table [s], whole samples (the cruise rate is lowered when
/// needed so that the rotation lasts a whole number of samples).
double table_rotation_duration(const Table& table, int quarter_turns);

/// The turntable sequence of a program within `duration` [s]: every dwell at least the table's
/// shortest dwell rounded up to whole seconds, the rest of the time after the rotations shared by
/// the weights in whole seconds (largest remainders). Empty if the program does not fit.
std::optional<TurntableSequence> to_sequence(const Table& table, const Program& program, double duration);

/// The program of a sequence whose rotations the table can make, each a multiple of 90 deg (its
/// dwell lengths as weights); empty otherwise. Used to start the search from a known program.
std::optional<Program> program_of(const Table& table, const TurntableSequence& sequence);

struct SearchOptions {
  double duration = 2400.0;       // time budget [s]
  std::uint64_t seed = 1;         // random seed of the search
  int evaluations = 2000;         // candidate programs scored
  int max_steps = 40;             // longest program (rotations)
  std::optional<Program> start;   // program to start from (default: the greedy construction)
  ScoringOptions scoring;         // the scorer's rotation step
  std::vector<GroupRatio> baseline;  // the group ratios no program may exceed (group_ratios); empty: none
  double allowed_excess = 0.0;    // ... by more than this fraction (0: not at all)
  bool cached_scorer = true;      // score with CachedScorer (false: predict_covariance, as before 28)
  double refine_share = 0.4;      // share of the evaluations given to the local refinement after the annealing
};

struct SearchProgress {
  int evaluation = 0;             // candidates scored so far
  int evaluations = 0;            // of this many
  double best_ratio = 0.0;        // objective of the best program so far
  double current_ratio = 0.0;     // objective of the chain's program
  double temperature = 0.0;
};

struct SearchResult {
  Program program;
  TurntableSequence sequence;
  Score score;
  Assessment assessment;          // its place in the objective's order (objective.hpp)
  int evaluations = 0;            // candidates scored
  bool interrupted = false;       // stopped by `stop` before the budget of evaluations
};

/// Runs the search. `progress` (optional) is called after every candidate; `stop` (optional) ends
/// the search early with the best program so far. Throws std::invalid_argument if the table has no
/// rotation or mounting, or if not even a one-step program fits in the duration.
SearchResult search_program(const Table& table, const ScoringModel& model, const Targets& targets,
                            const SearchOptions& options,
                            const std::function<void(const SearchProgress&)>& progress = nullptr,
                            const std::atomic<bool>* stop = nullptr);

}  // namespace sinscal::design
