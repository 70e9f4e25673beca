#include "sinscal/design/search.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>

namespace sinscal::design {

namespace {

constexpr double kHalfPi = 1.57079632679489662;
// Angles within this of a multiple of 90 deg are that multiple [rad] (the deg -> rad round-off of a file).
constexpr double kQuarterTurnTolerance = 1e-9;
// Quaternions whose |dot product| is above this are the same mounting.
constexpr double kSameMounting = 1.0 - 1e-9;
// Dwell weights stay in this range (a zero weight would make the dwell the shortest one for good).
constexpr double kMinWeight = 1e-3;
constexpr double kMaxWeight = 1e3;
// The annealing schedule and energy (search.hpp).
constexpr double kStartTemperature = 0.05;
constexpr double kEndTemperature = 0.001;
constexpr double kEnergyPower = 8.0;
constexpr double kWeightStep = 0.5;
// Attempts at a feasible neighbour before the candidate is counted as rejected.
constexpr int kNeighbourAttempts = 20;
// The local refinement (Annealer::refine): the first scale of a dwell weight, the smallest before it
// ends, and the smallest decrease of its energy that counts.
constexpr double kPolishStartStep = 1.3;
constexpr double kPolishEndStep = 1.01;
constexpr double kPolishTolerance = 1e-6;
constexpr double kPolishPower = 32.0;
constexpr double kPolishGeometricWeight = 0.1;
// Seconds of program per rotation of the greedy starting program (imupos19: 2442 s for 18).
constexpr double kStartSecondsPerStep = 135.0;

const int kQuarterTurnChoices[] = {1, -1, 2, -2, 4, -4};
// The longest rotation of a step: 5 quarter turns (450 deg, a quarter turn and a whole one).
constexpr int kMaxQuarterTurns = 5;

// Slowest cruise rate the search tries: Table::max_rate / 2^kMaxRateHalvings.
constexpr int kMaxRateHalvings = 2;

// The rotation step of a table rotation by quarter_turns * 90 deg at max_rate / 2^rate_halvings,
// lasting whole samples.
TurntableStep rotation_step(const Table& table, int rotation, int quarter_turns, int rate_halvings = 0) {
  const TableRotation& r = table.rotations.at(static_cast<std::size_t>(rotation));
  const double angle = quarter_turns * kHalfPi;
  const double max_rate = std::ldexp(table.max_rate, -rate_halvings);
  TurntableStep step = TurntableStep::rotate(r.axis, r.frame, angle, max_rate, table.max_accel);
  const double duration = rotation_duration(step);
  if (whole_samples(duration, table.rate_hz)) return step;
  const double whole = std::ceil(duration * table.rate_hz) / table.rate_hz;
  const double a = std::abs(angle);
  if (!table.max_accel) {
    step.rate = a / whole;
  } else if (a < max_rate * max_rate / *table.max_accel) {
    step.accel = 4.0 * a / (whole * whole);  // a triangle profile: 2 sqrt(a / accel) = whole
  } else {
    // |angle| / rate + rate / accel = whole, the smaller root (the rate below max_rate).
    const double k = *table.max_accel * whole;
    step.rate = 0.5 * (k - std::sqrt(k * k - 4.0 * *table.max_accel * a));
  }
  return step;
}

// The annealing energy of a program (search.hpp): the log of the power mean of the group ratios,
// each at least (1 + kFloorBand) times its floor (a group at its floor adds no slope), plus the mean
// log of the group ratios (the geometric mean, which keeps improving the other groups when the
// largest is held at a floor), plus kExcessWeight times the log excess of every group over the
// baseline's (the constraint, soft so that the chain can cross infeasible programs).
constexpr double kGeometricWeight = 1.0;
constexpr double kExcessWeight = 10.0;

double energy_of(const Assessment& a, const std::vector<GroupRatio>& baseline) {
  const double allowed = std::log1p(a.allowed_excess);
  double power_sum = 0.0;
  double log_sum = 0.0;
  double excess = 0.0;
  for (std::size_t k = 0; k < a.groups.size(); ++k) {
    const GroupRatio& g = a.groups[k];
    power_sum += std::pow(std::max(g.ratio, (1.0 + kFloorBand) * g.floor), kEnergyPower);
    log_sum += std::log(g.ratio);
    if (k < baseline.size()) excess += std::max(0.0, std::log(g.ratio / baseline[k].ratio) - allowed);
  }
  const double count = static_cast<double>(a.groups.size());
  return std::log(power_sum / count) / kEnergyPower + kGeometricWeight * log_sum / count + kExcessWeight * excess;
}

// The local refinement's energy (search.hpp): a smooth largest parameter ratio, the log of the power
// mean (p = kPolishPower) of every scored state's sigma / target, each at least (1 + kFloorBand) times
// its group's floor, plus kPolishGeometricWeight times the mean log group ratio. Unlike the
// annealing's group-level power mean it sees every state of the largest group: a move that lowers
// one of three equal axes and leaves the other two is a gain.
double polish_energy_of(const Score& score, const Assessment& a, const std::vector<TargetGroup>& groups) {
  const double p = kPolishPower;
  double power_sum = 0.0;
  double count = 0.0;
  double log_sum = 0.0;
  for (const GroupRatio& g : a.groups) {
    log_sum += std::log(g.ratio);
    for (std::size_t i = 0; i < groups.size(); ++i) {
      if (groups[i] != g.group) continue;
      const double r = std::max(score.ratio(static_cast<Eigen::Index>(i)), (1.0 + kFloorBand) * g.floor);
      power_sum += std::pow(r / a.minimax, p);
      count += 1.0;
    }
  }
  return std::log(a.minimax) + std::log(power_sum / count) / p +
         kPolishGeometricWeight * log_sum / static_cast<double>(a.groups.size());
}

class Annealer {
 public:
  Annealer(const Table& table, const ScoringModel& model, const Targets& targets, const SearchOptions& options)
      : table_(table),
        model_(model),
        targets_(targets),
        options_(options),
        scorer_(model, options.scoring),
        rng_(options.seed) {}

  Score score(const TurntableSequence& sequence) {
    const TurntableTrajectory trajectory(sequence);
    if (!options_.cached_scorer) return score_trajectory(model_, trajectory, targets_, options_.scoring);
    return score_prediction(model_, scorer_.predict(trajectory), targets_, trajectory.at(0.0).C_n_b);
  }

  std::optional<Score> evaluate(const Program& program) {
    const std::optional<TurntableSequence> sequence = to_sequence(table_, program, options_.duration);
    if (!sequence) return std::nullopt;
    return score(*sequence);
  }

  Assessment assessment(const Score& score) const {
    return assess(group_ratios(model_, score, score.duration), options_.baseline, options_.allowed_excess);
  }

  // A greedy construction: the steps appended one at a time, each the rotation and angle (+90,
  // -90, 180 deg) whose program, over its share of the budget, has the lowest energy. Counts its
  // evaluations in `evaluations`.
  Program greedy_program(int& evaluations) {
    Program p;
    p.first_dwell_weight = 2.0;
    const int steps = std::clamp(static_cast<int>(options_.duration / kStartSecondsPerStep), 1, options_.max_steps);
    for (int k = 0; k < steps; ++k) {
      const double share = options_.duration * (k + 2) / (steps + 1);
      std::optional<ProgramStep> chosen;
      double chosen_energy = 0.0;
      for (int r = 0; r < static_cast<int>(table_.rotations.size()); ++r) {
        for (const int q : {1, -1, 2}) {
          Program candidate = p;
          candidate.steps.push_back(ProgramStep{r, q, 1.0});
          const std::optional<TurntableSequence> sequence = to_sequence(table_, candidate, share);
          if (!sequence) continue;
          ++evaluations;
          // Over a share of the budget the baseline's ratios are no constraint.
          const double energy = energy_of(assess(group_ratios(model_, score(*sequence), 0.0), {}), {});
          if (!chosen || energy < chosen_energy) {
            chosen = candidate.steps.back();
            chosen_energy = energy;
          }
        }
      }
      if (!chosen) break;
      p.steps.push_back(*chosen);
    }
    if (p.steps.empty()) p.steps.push_back(ProgramStep{});
    while (p.steps.size() > 1 && !to_sequence(table_, p, options_.duration)) p.steps.pop_back();
    return p;
  }

  Program neighbour(const Program& from) {
    Program p = from;
    const int steps = static_cast<int>(p.steps.size());
    while (true) {
      switch (uniform(10)) {
        case 0:  // another rotation
          if (table_.rotations.size() < 2) continue;
          p.steps[static_cast<std::size_t>(uniform(steps))].rotation = uniform(static_cast<int>(table_.rotations.size()));
          return p;
        case 1:  // another angle
          p.steps[static_cast<std::size_t>(uniform(steps))].quarter_turns = kQuarterTurnChoices[uniform(6)];
          return p;
        case 2:  // the sign flipped
          p.steps[static_cast<std::size_t>(uniform(steps))].quarter_turns *= -1;
          return p;
        case 3: {  // a step inserted
          if (steps >= options_.max_steps) continue;
          ProgramStep s;
          s.rotation = uniform(static_cast<int>(table_.rotations.size()));
          s.quarter_turns = uniform(2) ? 1 : -1;
          p.steps.insert(p.steps.begin() + uniform(steps + 1), s);
          return p;
        }
        case 4:  // a step removed
          if (steps < 2) continue;
          p.steps.erase(p.steps.begin() + uniform(steps));
          return p;
        case 5: {  // a dwell weight scaled
          const int which = uniform(steps + 1);
          double& w = which == steps ? p.first_dwell_weight : p.steps[static_cast<std::size_t>(which)].dwell_weight;
          w = std::clamp(w * std::exp(kWeightStep * normal_(rng_)), kMinWeight, kMaxWeight);
          return p;
        }
        case 6: {  // two steps swapped (their rotations; the dwells stay in place)
          if (steps < 2) continue;
          const int i = uniform(steps);
          const int j = uniform(steps);
          if (i == j) continue;
          std::swap(p.steps[static_cast<std::size_t>(i)].rotation, p.steps[static_cast<std::size_t>(j)].rotation);
          std::swap(p.steps[static_cast<std::size_t>(i)].quarter_turns,
                    p.steps[static_cast<std::size_t>(j)].quarter_turns);
          std::swap(p.steps[static_cast<std::size_t>(i)].rate_halvings,
                    p.steps[static_cast<std::size_t>(j)].rate_halvings);
          return p;
        }
        case 8: {  // a whole turn added or taken away (the orientation after the step unchanged)
          ProgramStep& s = p.steps[static_cast<std::size_t>(uniform(steps))];
          const int q = s.quarter_turns + (uniform(2) ? 4 : -4);
          if (q == 0 || std::abs(q) > kMaxQuarterTurns) continue;
          s.quarter_turns = q;
          return p;
        }
        case 7:  // another cruise rate
          p.steps[static_cast<std::size_t>(uniform(steps))].rate_halvings = uniform(kMaxRateHalvings + 1);
          return p;
        default:  // another mounting
          if (table_.mountings.size() < 2) continue;
          p.mounting = uniform(static_cast<int>(table_.mountings.size()));
          return p;
      }
    }
  }

  // The programs that differ from `p` in step k alone: its sign, a whole turn more or less, another
  // rotation, another cruise rate.
  std::vector<Program> step_variants(const Program& p, int k) const {
    std::vector<Program> variants;
    const ProgramStep s = p.steps[static_cast<std::size_t>(k)];
    const auto with = [&](const ProgramStep& changed) {
      Program c = p;
      c.steps[static_cast<std::size_t>(k)] = changed;
      variants.push_back(c);
    };
    ProgramStep v = s;
    v.quarter_turns = -s.quarter_turns;
    with(v);
    for (const int d : {4, -4}) {
      v = s;
      v.quarter_turns = s.quarter_turns + d;
      if (v.quarter_turns != 0 && std::abs(v.quarter_turns) <= kMaxQuarterTurns) with(v);
    }
    for (int r = 0; r < static_cast<int>(table_.rotations.size()); ++r) {
      if (r == s.rotation) continue;
      v = s;
      v.rotation = r;
      with(v);
    }
    for (int h = 0; h <= kMaxRateHalvings; ++h) {
      if (h == s.rate_halvings) continue;
      v = s;
      v.rate_halvings = h;
      with(v);
    }
    return variants;
  }

  // The local refinement (search.hpp): coordinate descent from `from` (scored `from_score`) on the
  // polish energy, each dwell weight scaled up and down by `step`, then every single-step change (the
  // sign, a whole turn, another rotation, another rate); a sweep without a decrease halves log(step).
  // Within the baseline stays within it. Calls `visit` with every candidate scored; stops after `budget`
  // candidates or when `stop` says so.
  void refine(const Program& from, const Score& from_score, int budget, const std::function<bool()>& stop,
              const std::function<void(const Program&, const Score&, const Assessment&)>& visit) {
    const std::vector<TargetGroup> groups = target_groups(model_.layout);
    Program current = from;
    Assessment current_a = assessment(from_score);
    double current_e = polish_energy_of(from_score, current_a, groups);
    int used = 0;
    // Scores a candidate; true if it replaced the current program.
    const auto attempt = [&](const Program& candidate) {
      if (used >= budget || stop()) return false;
      const std::optional<Score> score = evaluate(candidate);
      ++used;
      if (!score) return false;
      const Assessment a = assessment(*score);
      visit(candidate, *score, a);
      if (current_a.within_baseline() && !a.within_baseline()) return false;
      const double e = polish_energy_of(*score, a, groups);
      if (!(e < current_e - kPolishTolerance)) return false;
      current = candidate;
      current_a = a;
      current_e = e;
      return true;
    };
    double step = kPolishStartStep;
    while (used < budget && !stop()) {
      bool improved = false;
      const int steps = static_cast<int>(current.steps.size());
      for (int i = 0; i <= steps; ++i) {
        for (const double f : {step, 1.0 / step}) {
          Program c = current;
          double& w = i == steps ? c.first_dwell_weight : c.steps[static_cast<std::size_t>(i)].dwell_weight;
          w = std::clamp(w * f, kMinWeight, kMaxWeight);
          if (attempt(c)) {
            improved = true;
            break;
          }
        }
      }
      for (int k = 0; k < static_cast<int>(current.steps.size()); ++k) {
        for (const Program& c : step_variants(current, k)) {
          if (attempt(c)) {
            improved = true;
            break;
          }
        }
      }
      if (!improved) {
        step = std::sqrt(step);
        if (step < kPolishEndStep) break;
      }
    }
  }

  double uniform01() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }

 private:
  int uniform(int count) { return std::uniform_int_distribution<int>(0, count - 1)(rng_); }

  const Table& table_;
  const ScoringModel& model_;
  const Targets& targets_;
  const SearchOptions& options_;
  CachedScorer scorer_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// The local refinement from the annealing's best (Annealer::refine) with the evaluations left of
// `all`: the best kept in the objective's order, and a smaller largest ratio not after the best;
// never after the annealing's best.
void refine_best(Annealer& annealer, int all, const std::function<void(const SearchProgress&)>& progress,
                 const std::atomic<bool>* stop, SearchResult& result) {
  const SearchResult annealed = result;
  const auto stopped = [stop] { return stop != nullptr && stop->load(); };
  annealer.refine(result.program, result.score, all - result.evaluations, stopped,
                  [&](const Program& p, const Score& s, const Assessment& a) {
                    ++result.evaluations;
                    // Not after the best in the objective's order and a smaller largest ratio: the
                    // refinement's steps are often within kRatioTie.
                    if (assessed_better(a, result.assessment) ||
                        (a.within_baseline() && a.minimax < result.assessment.minimax &&
                         !assessed_better(result.assessment, a))) {
                      result.program = p;
                      result.score = s;
                      result.assessment = a;
                    }
                    if (progress) {
                      SearchProgress sp;
                      sp.evaluation = result.evaluations;
                      sp.evaluations = all;
                      sp.best_ratio = result.score.worst_ratio;
                      sp.current_ratio = s.worst_ratio;
                      progress(sp);
                    }
                  });
  result.interrupted = stopped();
  if (assessed_better(annealed.assessment, result.assessment)) {
    const int evaluations = result.evaluations;
    result = annealed;
    result.evaluations = evaluations;
  }
}

}  // namespace

double table_rotation_duration(const Table& table, int quarter_turns) {
  const TurntableStep step = rotation_step(table, 0, quarter_turns);
  const std::optional<std::size_t> samples = whole_samples(rotation_duration(step), table.rate_hz);
  if (!samples) throw std::invalid_argument("design: a rotation does not last whole samples");
  return static_cast<double>(*samples) / table.rate_hz;
}

std::optional<TurntableSequence> to_sequence(const Table& table, const Program& program, double duration) {
  TurntableSequence sequence;
  sequence.site = table.site;
  sequence.gravity = table.gravity;
  sequence.rate_hz = table.rate_hz;
  sequence.q_n_b0 = table.mountings.at(static_cast<std::size_t>(program.mounting));
  std::vector<TurntableStep> rotations;
  double rotation_time = 0.0;
  for (const ProgramStep& s : program.steps) {
    rotations.push_back(rotation_step(table, s.rotation, s.quarter_turns, s.rate_halvings));
    rotation_time += static_cast<double>(*whole_samples(rotation_duration(rotations.back()), table.rate_hz)) /
                     table.rate_hz;
  }
  const std::size_t dwells = program.steps.size() + 1;
  const double shortest = std::ceil(table.min_dwell - 1e-9);
  const double spare = std::floor(duration - rotation_time - static_cast<double>(dwells) * shortest + 1e-9);
  if (spare < 0.0) return std::nullopt;
  // The spare whole seconds shared by the weights, largest remainders first (ties to the earlier dwell).
  std::vector<double> weights{program.first_dwell_weight};
  for (const ProgramStep& s : program.steps) weights.push_back(s.dwell_weight);
  double total_weight = 0.0;
  for (const double w : weights) total_weight += w;
  std::vector<double> seconds(dwells);
  std::vector<std::pair<double, std::size_t>> remainders;
  double given = 0.0;
  for (std::size_t i = 0; i < dwells; ++i) {
    const double exact = spare * weights[i] / total_weight;
    seconds[i] = std::floor(exact);
    given += seconds[i];
    remainders.emplace_back(exact - seconds[i], i);
  }
  std::stable_sort(remainders.begin(), remainders.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (std::size_t r = 0; r < remainders.size() && given + 0.5 < spare; ++r, given += 1.0) {
    seconds[remainders[r].second] += 1.0;
  }
  sequence.steps.push_back(TurntableStep::dwell(shortest + seconds[0]));
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    sequence.steps.push_back(rotations[i]);
    sequence.steps.push_back(TurntableStep::dwell(shortest + seconds[i + 1]));
  }
  for (const TurntableStep& step : sequence.steps) {
    if (step.kind == TurntableStep::Kind::dwell && !whole_samples(step.duration, table.rate_hz)) return std::nullopt;
  }
  return sequence;
}

std::optional<Program> program_of(const Table& table, const TurntableSequence& sequence) {
  Program program;
  bool mounted = false;
  for (std::size_t m = 0; m < table.mountings.size(); ++m) {
    if (std::abs(table.mountings[m].dot(sequence.q_n_b0)) > kSameMounting) {
      program.mounting = static_cast<int>(m);
      mounted = true;
      break;
    }
  }
  if (!mounted) return std::nullopt;
  const double shortest = std::ceil(table.min_dwell - 1e-9);
  const auto weight = [&](double dwell) { return std::clamp(dwell - shortest, kMinWeight, kMaxWeight); };
  const std::vector<TurntableStep>& steps = sequence.steps;
  if (steps.empty() || steps.front().kind != TurntableStep::Kind::dwell) return std::nullopt;
  program.first_dwell_weight = weight(steps.front().duration);
  for (std::size_t i = 1; i < steps.size(); i += 2) {
    if (i + 1 >= steps.size()) return std::nullopt;
    const TurntableStep& r = steps[i];
    const TurntableStep& d = steps[i + 1];
    if (r.kind != TurntableStep::Kind::rotate || d.kind != TurntableStep::Kind::dwell) return std::nullopt;
    const double quarters = r.angle / kHalfPi;
    const int q = static_cast<int>(std::lround(quarters));
    if (std::abs(quarters - q) * kHalfPi > kQuarterTurnTolerance || q == 0 || std::abs(q) > kMaxQuarterTurns) return std::nullopt;
    ProgramStep s;
    s.quarter_turns = q;
    s.dwell_weight = weight(d.duration);
    // The cruise rate level nearest to the step's rate (in octaves; rotation_step lowers a rate slightly
    // to make a rotation last whole samples).
    if (r.rate > 0.0) {
      s.rate_halvings = std::clamp(static_cast<int>(std::lround(std::log2(table.max_rate / r.rate))), 0, kMaxRateHalvings);
    }
    s.rotation = -1;
    for (std::size_t k = 0; k < table.rotations.size(); ++k) {
      if (table.rotations[k].axis == r.axis && table.rotations[k].frame == r.frame) s.rotation = static_cast<int>(k);
    }
    if (s.rotation < 0) return std::nullopt;
    program.steps.push_back(s);
  }
  return program;
}

SearchResult search_program(const Table& table, const ScoringModel& model, const Targets& targets,
                            const SearchOptions& options, const std::function<void(const SearchProgress&)>& progress,
                            const std::atomic<bool>* stop) {
  if (table.rotations.empty()) throw std::invalid_argument("design: the table has no rotation");
  if (table.mountings.empty()) throw std::invalid_argument("design: the table has no mounting");
  Annealer annealer(table, model, targets, options);
  int greedy_evaluations = 0;
  Program current = options.start && to_sequence(table, *options.start, options.duration)
                        ? *options.start
                        : annealer.greedy_program(greedy_evaluations);
  std::optional<Score> current_score = annealer.evaluate(current);
  if (!current_score) {
    throw std::invalid_argument("design: not even a one-rotation program fits in the duration with the table's "
                                "shortest dwell");
  }
  SearchResult result;
  result.program = current;
  result.score = *current_score;
  result.assessment = annealer.assessment(*current_score);
  result.evaluations = 1 + greedy_evaluations;
  double current_energy = energy_of(result.assessment, options.baseline);
  double best_energy = current_energy;
  const int all = std::max(1, options.evaluations);
  const int polish = static_cast<int>(std::floor(std::clamp(options.refine_share, 0.0, 1.0) * all));
  const int total = all - polish;
  for (int e = result.evaluations; e < total; ++e) {
    if (stop != nullptr && stop->load()) {
      result.interrupted = true;
      break;
    }
    const double temperature =
        kStartTemperature * std::pow(kEndTemperature / kStartTemperature, static_cast<double>(e) / total);
    if (e == total / 2) {
      current = result.program;  // restart from the best
      current_energy = best_energy;
    }
    std::optional<Score> score;
    Program candidate;
    for (int attempt = 0; attempt < kNeighbourAttempts && !score; ++attempt) {
      candidate = annealer.neighbour(current);
      score = annealer.evaluate(candidate);
    }
    ++result.evaluations;
    if (score) {
      const Assessment assessment = annealer.assessment(*score);
      const double energy = energy_of(assessment, options.baseline);
      if (energy <= current_energy || annealer.uniform01() < std::exp(-(energy - current_energy) / temperature)) {
        current = candidate;
        current_energy = energy;
        current_score = score;
      }
      if (assessed_better(assessment, result.assessment)) {
        result.program = candidate;
        result.score = *score;
        result.assessment = assessment;
        best_energy = energy;
      }
    }
    if (progress) {
      SearchProgress p;
      p.evaluation = result.evaluations;
      p.evaluations = total;
      p.best_ratio = result.score.worst_ratio;
      p.current_ratio = current_score->worst_ratio;
      p.temperature = temperature;
      progress(p);
    }
  }
  if (polish > 0 && !result.interrupted) refine_best(annealer, all, progress, stop, result);
  result.sequence = *to_sequence(table, result.program, options.duration);
  return result;
}

}  // namespace sinscal::design
