// Calibration without a reference attitude: static detection, coarse alignment, the
// zero velocity only at rest. What is observable comes back within 3 sigma; the common
// misalignment stays at its prior.
#include <catch2/catch.hpp>

#include "calibration_scenario.hpp"
#include "sinscal/filter/no_reference.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
constexpr double kThreeSigma = 3.0;
// Posterior/prior sigma of a direction: 1 = nothing learned. The common misalignment keeps much of
// its prior (only the attitude prior pins it); observable combinations shrink by orders of magnitude.
constexpr double kUnobservableRatio = 0.3;
constexpr double kObservableRatio = 0.1;  // io::kWeakRatio: below it a direction is "observable"

// The common (k = 0..2) and differential (k = 3..5) misalignment of the two triads as linear
// functionals of the state: zeta = (eta_g + eta_a) / 2, delta = eta_g - eta_a, eta = vee of the
// antisymmetric part of dC.
Eigen::VectorXd misalignment_functional(const StateLayout& layout, int k) {
  return sinscal::misalignment_functional(
      layout, k < 3 ? MisalignmentCombination::common : MisalignmentCombination::differential, k % 3);
}
}  // namespace

TEST_CASE("no reference attitude: 19 positions, observable terms within 3 sigma, the common misalignment stays at its prior",
          "[calibrator][no_reference]") {
  const TurntableSequence seq = multi_position_sequence(30.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 7);
  CalibrationConfig config;
  config.site = seq.site;
  VectorImuSource imu(run.imu);
  NoReferenceAlignment alignment;
  const CalibrationResult result = calibrate_without_reference(config, imu, &alignment);
  CHECK(alignment.rest.size() == 19);
  // The coarse attitude is within 3 sigma of the truth per axis.
  const Matrix3 C_true = seq.q_n_b0.toRotationMatrix();
  const Vector3 phi0 = -log_so3(alignment.q_n_b0.toRotationMatrix() * C_true.transpose());
  for (int i = 0; i < 3; ++i) CHECK(std::abs(phi0(i)) < kThreeSigma * alignment.attitude_sigma_n(i));
  // The linearised alignment error J dp (dp = initial estimate 0 - truth) predicts the actual one
  // up to the alignment noise.
  const AlignedAttitude aligned = align_at(config, alignment, config.initial.gyro, config.initial.accel);
  Eigen::Matrix<double, 2 * TriadParam::size, 1> dp;
  dp << -pack(run.truth.gyro), -pack(run.truth.accelerometer);
  const Vector3 predicted = aligned.J_att_param * dp;
  for (int i = 0; i < 3; ++i) {
    INFO("axis " << i << ": phi0 " << phi0(i) << ", J dp " << predicted(i) << ", noise sigma " << aligned.noise_sigma_n(i));
    CHECK(std::abs(phi0(i) - predicted(i)) < kThreeSigma * aligned.noise_sigma_n(i));
  }

  const Eigen::VectorXd err = parameter_error(result, run.truth);
  const Eigen::VectorXd sigma = result.covariance.diagonal().tail(result.layout.parameter_size()).cwiseSqrt();
  for (int i = 0; i < err.size(); ++i) {
    INFO(result.layout.names()[static_cast<std::size_t>(i + NavIdx::size)] << " error/sigma " << err(i) / sigma(i));
    CHECK(std::abs(err(i)) < kThreeSigma * sigma(i));
  }
  const CalibrationConfig used = no_reference_filter_config(config, alignment);
  const Eigen::MatrixXd P0 = prior_covariance(result.layout, used);
  for (int k = 0; k < 6; ++k) {
    const Eigen::VectorXd c = misalignment_functional(result.layout, k);
    const double ratio = std::sqrt(c.dot(result.covariance * c) / c.dot(P0 * c));
    INFO((k < 3 ? "common" : "differential") << " misalignment " << k % 3 << ": posterior/prior sigma " << ratio);
    if (k < 3) {
      CHECK(ratio > kUnobservableRatio);
    } else {
      CHECK(ratio < kObservableRatio);
    }
  }
  // Biases and scale factors: observable.
  for (const TriadStateBlock* block : {&result.layout.gyro(), &result.layout.accelerometer()}) {
    for (int c = 0; c < 6; ++c) {
      const int i = block->offset + c;
      INFO(result.layout.names()[static_cast<std::size_t>(i)]);
      CHECK(std::sqrt(result.covariance(i, i) / P0(i, i)) < kObservableRatio);
    }
  }
  // Velocity observations only at rest: the epochs in the 18 turns (9 s each at 10 Hz) are skipped.
  CHECK(result.passes.back().velocity.skipped_moving >= 18 * 9 * 10);
}

TEST_CASE("no reference attitude: data that do not start at rest are refused", "[calibrator][no_reference]") {
  TurntableSequence seq;
  seq.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  seq.steps = {TurntableStep::rotate(RotationAxis::z, RotationFrame::body, 90 * kDeg, 10 * kDeg), TurntableStep::dwell(5.0)};
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 3);
  CalibrationConfig config;
  config.site = seq.site;
  VectorImuSource imu(run.imu);
  CHECK_THROWS_WITH(calibrate_without_reference(config, imu),
                    Catch::Contains("the IMU data do not start at rest"));
}

TEST_CASE("no reference attitude: the self-alignment at rest observes the velocity only", "[calibrator][no_reference]") {
  const TurntableSequence seq = multi_position_sequence(30.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 7);
  CalibrationConfig config;
  config.site = seq.site;
  VectorImuSource imu(run.imu);
  const NoReferenceAlignment alignment = align_without_reference(config, imu);
  CalibrationConfig filter_config = no_reference_filter_config(config, alignment);
  CHECK(filter_config.observe == Observation::velocity);
  filter_config.observe = Observation::velocity_attitude;  // no attitude to observe
  CHECK_THROWS_WITH(calibrate(filter_config, imu, SelfAlignmentAtRest{alignment}),
                    Catch::Contains("without a reference attitude only the velocity is observed"));
}
