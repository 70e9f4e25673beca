// The observability analysis with the optional model terms (imu_extra_states.hpp, docs/formats.md
// "Optional model terms"): the gyro scale-factor asymmetry needs rotations in both directions.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/term_names.hpp"
#include "sinscal/observability/observability.hpp"

using namespace sinscal;

namespace {
// Participation (share of a state's normalised prior in the unobservable subspace) from which the
// CLI reports a state "unobservable" (cmd_observability.cpp kUnobservableParticipation).
constexpr double kUnobservableParticipation = 0.99;
// An observable state takes no visible part in the null space (as test_observability_terms.cpp).
constexpr double kObservableParticipation = 1e-6;

std::string sequence_path(const std::string& name) {
  return std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/" + name;
}

ObservabilityReport analyse(const TurntableSequence& sequence, const std::string& terms) {
  CalibrationConfig config;
  config.site = sequence.site;
  config.gravity = sequence.gravity;
  config.observe = Observation::velocity_attitude;
  config.extra_terms = io::parse_imu_extra_terms(terms);
  ObservabilityOptions options;
  options.pwcs = false;
  return analyse_observability(TurntableTrajectory(sequence), config, options);
}

void check_group(const ObservabilityReport& r, const char* group_name, bool observable) {
  const StateGroup* group = r.layout.find_group(group_name);
  REQUIRE(group != nullptr);
  for (int k = 0; k < group->size; ++k) {
    const double participation = r.information.participation(group->offset + k);
    INFO(group->names[static_cast<std::size_t>(k)] << " participation " << participation << ", rank " << r.information.rank
                                                  << " of " << r.layout.size());
    if (observable) {
      CHECK(participation < kObservableParticipation);
    } else {
      CHECK(participation >= kUnobservableParticipation);
    }
  }
}
}  // namespace

TEST_CASE("gyro scale-factor asymmetry: observable with both directions of rotation, not with one",
          "[observability][terms][nonlinear]") {
  // short.json turns each axis by +90 and -90 deg: the asymmetry is observable beside the scale factor.
  const TurntableSequence both = io::load_sequence(sequence_path("short.json"));
  const ObservabilityReport r_both = analyse(both, "scale-factor-asymmetry");
  CHECK(r_both.information.rank == r_both.layout.size());
  check_group(r_both, kScaleFactorAsymmetryGroup, true);

  // The same positions reached turning each axis in one direction only (-90 deg = +270 deg): every
  // rotation rate has one sign, a |u| = a u is the scale factor again.
  TurntableSequence one = both;
  for (TurntableStep& step : one.steps) {
    if (step.kind == TurntableStep::Kind::rotate && step.angle < 0.0) step.angle += 2.0 * units::kPi;
  }
  const ObservabilityReport r_one = analyse(one, "scale-factor-asymmetry");
  CHECK(r_one.information.rank < r_one.layout.size());
  check_group(r_one, kScaleFactorAsymmetryGroup, false);
}

TEST_CASE("the optional model terms on a 19-position program with ramps and two rates: full rank",
          "[observability][terms][nonlinear]") {
  // imupos19_ramped's rotations at alternately three times and once its 10 deg/s (4.5 s and 9.5 s
  // with the 20 deg/s^2 ramps: whole samples): the rate-dependent scale
  // factor needs two rates, the cubic and cross-coupling terms the tilts swept during the rotations.
  TurntableSequence sequence = io::load_sequence(sequence_path("imupos19_ramped.json"));
  int n = 0;
  for (TurntableStep& step : sequence.steps) {
    if (step.kind == TurntableStep::Kind::rotate && (n++ % 2 == 0)) step.rate *= 3.0;
  }
  const ObservabilityReport r = analyse(sequence, "nonlinear");
  CHECK(r.information.rank == r.layout.size());
  for (const char* group : {kScaleFactorAsymmetryGroup, kRateScaleFactorGroup, kCubicScaleFactorGroup, kCrossCouplingGroup}) {
    check_group(r, group, true);
  }
}
