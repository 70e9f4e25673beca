// The observability of a sequence run as the program reference (ObservabilityOptions::
// program_angle_sigma, issue 30): the zero velocity inside the dwells and each commanded motion as
// an attitude change. Body-axis turns observe the common misalignment that the zero velocity alone
// leaves in the null space (imupos19: rank n - 3 without, n with the program); turns about
// navigation axes only leave it there (commanded_transition.hpp, observes_common_misalignment).
#include <catch2/catch.hpp>
#include <cmath>
#include <optional>
#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/observability/observability.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kArcsec;
using sinscal::units::kDeg;

// Required: the numerical null space equals the analytic coupling subspace to 1e-3 rad (as
// test_observability.cpp).
constexpr double kCouplingAngleTolerance = 1e-3;  // [rad]
// io::kWeakRatio: a direction whose predicted over prior sigma is below it is observable.
constexpr double kObservableRatio = 0.1;

std::string sequence_path(const std::string& name) {
  return std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/" + name;
}

ObservabilityReport analyse(const TurntableTrajectory& trajectory, std::optional<double> program_sigma) {
  CalibrationConfig config;
  config.site = trajectory.sequence().site;
  config.gravity = trajectory.sequence().gravity;
  config.observe = Observation::velocity;
  ObservabilityOptions options;
  options.program_angle_sigma = program_sigma;
  options.pwcs = false;
  return analyse_observability(trajectory, config, options);
}

// Predicted over prior sigma of the common misalignment about axis k.
double common_ratio(const ObservabilityReport& r, int k) {
  const Eigen::VectorXd c = misalignment_functional(r.layout, MisalignmentCombination::common, k);
  const Eigen::VectorXd& s = r.covariance.prior_sigma;
  const double prior = std::sqrt(c.dot(s.cwiseAbs2().asDiagonal() * c));
  return std::sqrt(c.dot(r.covariance.covariance * c)) / prior;
}
}  // namespace

TEST_CASE("observability of imupos19 as the program reference: the common misalignment observed",
          "[observability][program]") {
  const TurntableTrajectory trajectory = io::load_trajectory(sequence_path("imupos19.json"));
  const ObservabilityReport without = analyse(trajectory, std::nullopt);
  const ObservabilityReport program = analyse(trajectory, 2.0 * kArcsec);
  const int n = program.layout.size();
  REQUIRE(n == 30);
  CHECK(without.information.rank == n - 3);
  CHECK(program.information.rank == n);
  for (int k = 0; k < 3; ++k) {
    INFO("common misalignment " << k << ": predicted/prior sigma without " << common_ratio(without, k)
                                << ", with the program " << common_ratio(program, k));
    CHECK(common_ratio(program, k) < kObservableRatio);
    // Without the program only the attitude prior (10 arcsec of the installations' 300) bounds it
    // (measured 0.067); the program's turns take it more than tenfold below that (measured 0.0027).
    CHECK(common_ratio(program, k) < kObservableRatio * common_ratio(without, k));
  }
}

TEST_CASE("observability of a program of navigation-axis turns: the common misalignment stays in the null space",
          "[observability][program]") {
  TurntableSequence seq;
  seq.site = Geodetic{49.6 * kDeg, 11.0 * kDeg, 280.0};
  seq.rate_hz = 100.0;
  const double rate = 30.0 * kDeg;
  seq.steps.push_back(TurntableStep::dwell(30.0));
  for (const RotationAxis axis : {RotationAxis::x, RotationAxis::y, RotationAxis::z, RotationAxis::x,
                                  RotationAxis::y, RotationAxis::z}) {
    seq.steps.push_back(TurntableStep::rotate(axis, RotationFrame::navigation, 90.0 * kDeg, rate));
    seq.steps.push_back(TurntableStep::dwell(30.0));
  }
  seq.steps.push_back(TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, -360.0 * kDeg, rate));
  seq.steps.push_back(TurntableStep::dwell(30.0));
  const TurntableTrajectory trajectory(seq);
  const ObservabilityReport without = analyse(trajectory, std::nullopt);
  const ObservabilityReport program = analyse(trajectory, 2.0 * kArcsec);
  const int n = program.layout.size();
  CHECK(without.information.rank == n - 3);
  CHECK(program.information.rank == n - 3);
  REQUIRE(program.information.coupling_angles_normalised.size() == 3);
  CHECK(program.information.coupling_angles_normalised.maxCoeff() < kCouplingAngleTolerance);
}
