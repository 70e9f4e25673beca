// The program <-> sequence maps of the search and the search's contract (budget, reproducibility,
// never worse than its start, interruptible).
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "sinscal/design/search.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/runs/table_json.hpp"

using namespace sinscal;
using namespace sinscal::design;

namespace {

std::string data_path(const std::string& name) { return std::string(SINSCAL_SOURCE_DIR) + "/data/" + name; }

Table shipped_table(const std::string& name, const TurntableSequence& baseline) {
  Table table = runs::load_table(data_path("tables/" + name)).table;
  table.site = baseline.site;
  table.gravity = baseline.gravity;
  table.rate_hz = baseline.rate_hz;
  return table;
}

CalibrationConfig config_at(const TurntableSequence& sequence, Observation observe) {
  CalibrationConfig config;
  config.site = sequence.site;
  config.observe = observe;
  return config;
}

}  // namespace

TEST_CASE("the program of imupos19 gives imupos19 back on the three-axis table") {
  const TurntableSequence baseline = io::load_sequence(data_path("sequences/imupos19.json"));
  const Table table = shipped_table("three_axis.json", baseline);
  const std::optional<Program> program = program_of(table, baseline);
  REQUIRE(program);
  CHECK(program->steps.size() == 18);
  const double duration = TurntableTrajectory(baseline).duration();
  const std::optional<TurntableSequence> again = to_sequence(table, *program, duration);
  REQUIRE(again);
  REQUIRE(again->steps.size() == baseline.steps.size());
  for (std::size_t i = 0; i < baseline.steps.size(); ++i) {
    INFO("step " << i);
    const TurntableStep& a = baseline.steps[i];
    const TurntableStep& b = again->steps[i];
    CHECK(a.kind == b.kind);
    CHECK(a.duration == b.duration);
    CHECK(a.axis == b.axis);
    CHECK(a.frame == b.frame);
    CHECK(a.angle == Approx(b.angle).epsilon(1e-15));
    CHECK(a.rate == Approx(b.rate).epsilon(1e-15));
  }
  // The two-axis table cannot turn about body y: no program.
  CHECK_FALSE(program_of(shipped_table("two_axis.json", baseline), baseline));
}

TEST_CASE("a program's sequence keeps the budget, the shortest dwell and whole samples") {
  const TurntableSequence baseline = io::load_sequence(data_path("sequences/imupos19.json"));
  Table table = shipped_table("two_axis.json", baseline);
  table.max_rate = 7.0 * 3.14159265358979323846 / 180.0;  // 90 deg / 7 deg/s + 7 / 5 s is not whole samples
  Program program;
  program.first_dwell_weight = 3.0;
  for (int k = 0; k < 6; ++k) program.steps.push_back(ProgramStep{k % 2, k % 3 == 0 ? 2 : -1, 0.5 + k});
  const double budget = 917.3;
  const std::optional<TurntableSequence> sequence = to_sequence(table, program, budget);
  REQUIRE(sequence);
  const TurntableTrajectory trajectory(*sequence);  // throws unless every step lasts whole samples
  CHECK(trajectory.duration() <= budget);
  CHECK(trajectory.duration() > budget - 1.0);  // only the fraction of a second is left over
  for (const TurntableStep& step : sequence->steps) {
    if (step.kind == TurntableStep::Kind::dwell) {
      CHECK(step.duration >= table.min_dwell);
    } else {
      CHECK(step.rate <= table.max_rate);
      CHECK(*step.accel <= *table.max_accel);
    }
  }
  // Too many steps for the budget: no sequence.
  CHECK_FALSE(to_sequence(table, program, 6 * 30.0));
}

TEST_CASE("a step's cruise rate is the table's maximum halved rate_halvings times, and program_of reads it back") {
  const TurntableSequence baseline = io::load_sequence(data_path("sequences/imupos19.json"));
  const Table table = shipped_table("three_axis.json", baseline);
  Program program;
  for (int h = 0; h <= 2; ++h) program.steps.push_back(ProgramStep{h, 1, 1.0, h});
  const std::optional<TurntableSequence> sequence = to_sequence(table, program, 600.0);
  REQUIRE(sequence);
  const TurntableTrajectory trajectory(*sequence);  // throws unless every step lasts whole samples
  for (int h = 0; h <= 2; ++h) {
    INFO("rate_halvings " << h);
    const TurntableStep& rotation = sequence->steps[static_cast<std::size_t>(2 * h + 1)];
    CHECK(rotation.rate == Approx(table.max_rate / (1 << h)).epsilon(1e-12));
  }
  const std::optional<Program> back = program_of(table, *sequence);
  REQUIRE(back);
  REQUIRE(back->steps.size() == 3);
  for (int h = 0; h <= 2; ++h) CHECK(back->steps[static_cast<std::size_t>(h)].rate_halvings == h);
}

TEST_CASE("the search is reproducible, never worse than its start and interruptible") {
  const TurntableSequence baseline = io::load_sequence(data_path("sequences/short.json"));
  const Table table = shipped_table("two_axis.json", baseline);
  const ScoringModel model = scoring_model(config_at(baseline, Observation::velocity_attitude));
  SearchOptions options;
  options.duration = 600.0;
  options.evaluations = 40;
  options.seed = 11;
  const SearchResult a = search_program(table, model, Targets{}, options);
  const SearchResult b = search_program(table, model, Targets{}, options);
  CHECK(a.evaluations == 40);
  CHECK(a.score.worst_ratio == b.score.worst_ratio);
  CHECK(a.program.steps.size() == b.program.steps.size());

  // Started from a's program, the search can only keep or improve it.
  options.start = a.program;
  options.seed = 12;
  const SearchResult c = search_program(table, model, Targets{}, options);
  CHECK_FALSE(assessed_better(a.assessment, c.assessment));  // the objective's order (objective.hpp)

  // The best sequence is what was scored.
  const Score rescored = score_trajectory(model, TurntableTrajectory(c.sequence), Targets{});
  // The search scores with the cached scorer, a rearrangement of predict_covariance's recursion
  // (round-off: test_scorer.cpp's kCachedTolerance).
  constexpr double kRescoreTolerance = 1e-8;
  CHECK(std::abs(rescored.worst_ratio / c.score.worst_ratio - 1.0) < kRescoreTolerance);

  const std::atomic<bool> stop{true};
  const SearchResult stopped = search_program(table, model, Targets{}, options, nullptr, &stop);
  CHECK(stopped.interrupted);
  CHECK(stopped.evaluations == 1);
}

TEST_CASE("with attitude observations the gyro bias is held at the angle-random-walk floor") {
  // Each filter epoch observes the attitude, so the attitude increments measure C_n_b b with the
  // gyro's white noise: sigma_b >= ARW / sqrt(T) per axis, whatever the program (the bound of a
  // perfectly known attitude). No program can make the largest ratio smaller at the same duration
  // when the gyro bias is the largest. imupos19 sits within this fraction of the bound (measured
  // 2.4 %: the reference's 2 arcsec noise blurs the attitude over its time constant
  // sigma_a / (ARW sqrt(rate)) = 11 s, and the turns share the information with the scale factors
  // and installation).
  constexpr double kFloorTolerance = 0.03;
  const TurntableSequence baseline = io::load_sequence(data_path("sequences/imupos19.json"));
  const TurntableTrajectory trajectory(baseline);
  const CalibrationConfig config = config_at(baseline, Observation::velocity_attitude);
  const ScoringModel model = scoring_model(config);
  const Score score = score_trajectory(model, trajectory, Targets{});
  for (int i = 0; i < 3; ++i) {
    const double floor = config.noise.gyro_arw(i) / std::sqrt(trajectory.duration());
    const double sigma = score.sigma(model.layout.gyro().offset + TriadParam::bias + i);
    INFO("axis " << i << ": sigma " << sigma << " rad/s, floor " << floor);
    CHECK(sigma >= floor);
    CHECK(sigma / floor - 1.0 < kFloorTolerance);
  }
  CHECK(score.worst_state >= model.layout.gyro().offset);
  CHECK(score.worst_state < model.layout.gyro().offset + 3);
}

TEST_CASE("the group floors: the gyro bias of imupos19 sits at its floor, nothing is below one") {
  const TurntableSequence baseline = io::load_sequence(data_path("sequences/imupos19.json"));
  const TurntableTrajectory trajectory(baseline);
  for (const Observation observe : {Observation::velocity_attitude, Observation::velocity}) {
    const ScoringModel model = scoring_model(config_at(baseline, observe));
    const Score score = score_trajectory(model, trajectory, Targets{});
    const std::vector<GroupRatio> groups = group_ratios(model, score, score.duration);
    REQUIRE(groups.size() == 6);
    for (const GroupRatio& g : groups) {
      INFO(to_string(g.group) << ": ratio " << g.ratio << ", floor " << g.floor);
      CHECK(g.ratio >= g.floor);
      CHECK((g.floor > 0.0) == (g.group == TargetGroup::gyro_bias || g.group == TargetGroup::accelerometer_bias));
    }
    // With attitude observations the gyro bias is within kFloorBand of ARW / sqrt(T) (2.4 %, the
    // case above); velocity-only it is 34 % above its floor (measured), not at it.
    CHECK(groups[0].at_floor() == (observe == Observation::velocity_attitude));
    if (observe == Observation::velocity) {
      // The level-attitude bound (objective.hpp), by hand: ARW 0.001 deg/sqrt(h) = 2.909e-7 rad/sqrt(s),
      // T = 2442 s, W T = 0.17807, prior 0.1 deg/h, target 0.005 deg/h:
      // sqrt(3 / (T (2 + W T + (W T)^2 / 3) / ARW^2 + 3 / prior^2)) / target = 0.28427.
      constexpr double kLevelFloor = 0.28427;
      constexpr double kHandRoundOff = 1e-4;  // the five digits above
      CHECK(groups[0].cause == FloorCause::angle_random_walk_level);
      CHECK(groups[0].floor == Approx(kLevelFloor).epsilon(kHandRoundOff));
    } else {
      CHECK(groups[0].cause == FloorCause::angle_random_walk);
    }
  }
}

TEST_CASE("the objective's order: no group worse than the baseline first, a floor does not end it") {
  const auto group = [](TargetGroup g, double ratio, double floor = 0.0) {
    GroupRatio r;
    r.group = g;
    r.ratio = ratio;
    r.floor = floor;
    return r;
  };
  const std::vector<GroupRatio> base{group(TargetGroup::gyro_bias, 0.249, 0.243),
                                     group(TargetGroup::gyro_scale_factor, 0.187)};
  // At the floor and better in the other group: better; the floor's own 0.2 % does not decide.
  const Assessment a = assess({group(TargetGroup::gyro_bias, 0.2485, 0.243), group(TargetGroup::gyro_scale_factor, 0.15)},
                              base);
  // Slightly better at the floor but worse than the baseline in the other group: infeasible.
  const Assessment b = assess({group(TargetGroup::gyro_bias, 0.244, 0.243), group(TargetGroup::gyro_scale_factor, 0.19)},
                              base);
  const Assessment same = assess(base, base);
  CHECK(a.within_baseline());
  CHECK_FALSE(b.within_baseline());
  CHECK(b.excess == Approx(0.19 / 0.187 - 1.0));
  CHECK(assessed_better(a, same));
  CHECK(assessed_better(same, b));
  CHECK(assessed_better(a, b));
  CHECK_FALSE(assessed_better(same, same));
  CHECK(a.minimax == Approx(0.243 * (1.0 + kFloorBand)));
  CHECK(a.geometric_mean == Approx(std::sqrt(0.2485 * 0.15)));
}

TEST_CASE("a search with a baseline never returns a program worse than it in any group") {
  const TurntableSequence baseline = io::load_sequence(data_path("sequences/short.json"));
  const Table table = shipped_table("two_axis.json", baseline);
  const ScoringModel model = scoring_model(config_at(baseline, Observation::velocity_attitude));
  const TurntableTrajectory trajectory(baseline);
  const Score base = score_trajectory(model, trajectory, Targets{});
  SearchOptions options;
  options.duration = trajectory.duration();
  options.evaluations = 30;
  options.seed = 3;
  options.baseline = group_ratios(model, base, base.duration);
  // The two-axis table cannot run the baseline: the search starts from the greedy construction and
  // its best is the one of the least excess over the baseline when none is within it.
  const SearchResult r = search_program(table, model, Targets{}, options);
  const std::vector<GroupRatio> found = group_ratios(model, r.score, r.score.duration);
  const Assessment assessed = assess(found, options.baseline);
  CHECK(assessed.excess == Approx(r.assessment.excess));
  // Started from a program within the baseline (the best found, scored as the baseline), the result
  // stays within it.
  options.start = r.program;
  options.baseline = found;
  options.seed = 4;
  const SearchResult again = search_program(table, model, Targets{}, options);
  CHECK(again.assessment.within_baseline());
  for (std::size_t k = 0; k < found.size(); ++k) {
    CHECK(again.assessment.groups[k].ratio <= found[k].ratio * (1.0 + kRatioTie));
  }
}

TEST_CASE("the local refinement lowers imupos19's largest ratio velocity-only and keeps every group within it") {
  // refine_share 1: no annealing, the coordinate descent (search.hpp) from imupos19's own program,
  // which the search with the default share runs on the annealing's best. Measured: 0.3801 -> 0.3495
  // in 150 candidates (the dwells re-timed, some turns reversed or slowed); this checks 5 %.
  constexpr double kImprovementWanted = 0.95;
  const TurntableSequence baseline = io::load_sequence(data_path("sequences/imupos19.json"));
  const Table table = shipped_table("three_axis.json", baseline);
  const ScoringModel model = scoring_model(config_at(baseline, Observation::velocity));
  const TurntableTrajectory trajectory(baseline);
  const Score base = score_trajectory(model, trajectory, Targets{});
  SearchOptions options;
  options.duration = trajectory.duration();
  options.evaluations = 150;
  options.refine_share = 1.0;
  options.start = program_of(table, baseline);
  options.baseline = group_ratios(model, base, base.duration);
  const SearchResult r = search_program(table, model, Targets{}, options);
  WARN("refined from imupos19: largest ratio " << base.worst_ratio << " -> " << r.score.worst_ratio << " in "
                                               << r.evaluations << " candidates");
  CHECK(r.evaluations <= options.evaluations);
  CHECK_FALSE(r.interrupted);
  CHECK(r.assessment.within_baseline());
  CHECK(r.score.worst_ratio < kImprovementWanted * base.worst_ratio);
  for (std::size_t k = 0; k < r.assessment.groups.size(); ++k) {
    CHECK(r.assessment.groups[k].ratio <= options.baseline[k].ratio * (1.0 + kRatioTie));
  }
  // What the search returns is what it scored (the cached scorer's round-off, test_scorer.cpp).
  constexpr double kRescoreTolerance = 1e-8;
  const Score rescored = score_trajectory(model, TurntableTrajectory(r.sequence), Targets{});
  CHECK(std::abs(rescored.worst_ratio / r.score.worst_ratio - 1.0) < kRescoreTolerance);
}
