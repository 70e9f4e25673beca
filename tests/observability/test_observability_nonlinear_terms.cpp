// The observability analysis with the optional model terms (imu_extra_states.hpp, docs/formats.md
// "Optional model terms"): the gyro scale-factor asymmetry needs rotations in both directions.
#include <catch2/catch.hpp>
#include <algorithm>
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
// calibrate's report calls a state unobservable above this posterior / prior sigma
// (io::kUnobservableRatio, 0.5); learned, for these tests, below a hundredth of the prior.
constexpr double kUnobservableRatio = 0.5;
constexpr double kLearnedRatio = 0.01;
// With one direction the gyro scale factor's sigma is of the order of the asymmetry's prior (the
// two are one parameter during the rotations): at least this share of it (measured 0.93).
constexpr double kConfoundedShare = 0.5;
// The weakest direction's information with one direction against both (measured 8e-5).
constexpr double kWeakInformation = 1e-3;

std::string sequence_path(const std::string& name) {
  return std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/" + name;
}

ObservabilityReport analyse(const TurntableSequence& sequence, const std::string& terms, bool covariance = false) {
  CalibrationConfig config;
  config.site = sequence.site;
  config.gravity = sequence.gravity;
  config.observe = Observation::velocity_attitude;
  config.extra_terms = io::parse_imu_extra_terms(terms);
  ObservabilityOptions options;
  options.pwcs = false;
  options.covariance_analysis = covariance;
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
int index_of(const StateLayout& layout, const std::string& name) {
  const auto it = std::find(layout.names().begin(), layout.names().end(), name);
  REQUIRE(it != layout.names().end());
  return static_cast<int>(it - layout.names().begin());
}

// posterior / prior sigma from the covariance analysis of the states name[0], name[1], name[2].
void check_learned(const ObservabilityReport& r, const std::string& name, bool learned) {
  for (int k = 0; k < 3; ++k) {
    const std::string state = name + "[" + std::to_string(k) + "]";
    const int i = index_of(r.layout, state);
    const double ratio = r.covariance.predicted_sigma(i) / r.covariance.prior_sigma(i);
    INFO(state << " predicted / prior sigma " << ratio);
    if (learned) {
      CHECK(ratio < kLearnedRatio);
    } else {
      CHECK(ratio > kUnobservableRatio);
    }
  }
}
}  // namespace

TEST_CASE("gyro scale-factor asymmetry: observable with both directions of rotation, not with one",
          "[observability][terms][nonlinear]") {
  // short.json turns each axis by +90 and -90 deg: the asymmetry is observable beside the scale factor.
  const TurntableSequence both = io::load_sequence(sequence_path("short.json"));
  const ObservabilityReport r_both = analyse(both, "scale-factor-asymmetry", true);
  CHECK(r_both.information.rank == r_both.layout.size());
  check_group(r_both, kScaleFactorAsymmetryGroup, true);
  // Measured: prior / predicted 270 for the asymmetry, 970 for the gyro scale factors.
  check_learned(r_both, kScaleFactorAsymmetryGroup, true);
  check_learned(r_both, "gyro.scale_factor_error", true);

  // The same positions reached turning each axis in one direction only (-90 deg = +270 deg): every
  // rotation rate has one sign, a |u| = a u is the scale factor again. Only the Earth rate at rest
  // (15 deg/h, of either sign in the dwells) tells a from k: 1e-4 of the rotations' information
  // (smallest singular value 0.9 against 1e4), and the covariance learns nothing of them (measured
  // prior / predicted 1.07 for the asymmetry and 3.2 for the gyro scale factors: 93 ppm, against
  // 0.31 ppm with both directions).
  TurntableSequence one = both;
  for (TurntableStep& step : one.steps) {
    if (step.kind == TurntableStep::Kind::rotate && step.angle < 0.0) step.angle += 2.0 * units::kPi;
  }
  const ObservabilityReport r_one = analyse(one, "scale-factor-asymmetry", true);
  check_learned(r_one, kScaleFactorAsymmetryGroup, false);
  for (int k = 0; k < 3; ++k) {
    // The scale factor shares the asymmetry's fate: its sigma grows to the asymmetry's prior.
    const int i = index_of(r_one.layout, "gyro.scale_factor_error[" + std::to_string(k) + "]");
    CHECK(r_one.covariance.predicted_sigma(i) > kConfoundedShare * ImuExtraSigma{}.scale_factor_asymmetry);
  }
  CHECK(r_one.information.singular_values.minCoeff() < kWeakInformation * r_both.information.singular_values.minCoeff());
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
