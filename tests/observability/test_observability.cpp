#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "sinscal/io/option_names.hpp"
#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/vector_sources.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/observability/observability.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kPi;
using sinscal::units::kDeg;

// Required: the numerical null space equals the analytic coupling subspace to 1e-3 rad
// (measured on imupos19: below 2e-5 rad in both coordinates).
constexpr double kCouplingAngleTolerance = 1e-3;  // [rad]
// The rank decision must be clear-cut: the smallest kept singular value of the square-root
// information at least 100 times the threshold's neighbours (measured gaps 1e5 and more).
constexpr double kMinimumGap = 1e2;
// The predicted sigma agree with calibrate's final sigma within 1 % (the analysis is calibrate's
// replay along the nominal trajectory).
constexpr double kSigmaAgreement = 0.01;
// Velocity only, noise-free, both linearised at the truth, short.json's instant turns: the states of
// the unobservable common-misalignment subspace (attitude_error[0..1], the installation entries, sigma
// ~ prior) and gyro.bias[1] differ by up to 1.98e-2 (measured). The residuals that move calibrate's
// linearisation point are the mechanization's one-plus-previous sculling term at each instant start
// and stop (strapdown.hpp, test_strapdown_turntable.cpp): it reads the rate jump as a rate ramp and
// adds (1/12) g omega dt^2 = 4.3e-5 m/s horizontal velocity error (measured with the truth
// compensation, open loop) for the whole of every 30 deg/s turn, 0.43 of the zero-velocity
// observation's 1e-4 m/s; calibrate's pass 1 moves by 0.41 sigma (gyro.scale_factor_error[2] ends
// 0.42 sigma, 0.23 ppm, off the truth), and the sigma of near-null directions follow the linearisation
// point. The shift and the disagreement scale with the floor: at 400 Hz (dt^2 / 16) 0.026 sigma and
// 1.1e-3; calibrate with every residual zeroed agrees to 5.5e-4. Real tables turn with finite
// angular acceleration: the ramped check below is held to kSigmaAgreement.
constexpr double kVelocityOnlySigmaAgreement = 0.025;
// A direction lies in a null space when its component outside it is below this (normalised
// coordinates, unit vector): the null basis is accurate to ~threshold / sigma_r ~ 1e-7.
constexpr double kInNullSpace = 1e-6;

std::string sequence_path(const std::string& name) {
  return std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/" + name;
}

CalibrationConfig config_for(const TurntableSequence& sequence, InstallationModel model, Observation observe) {
  CalibrationConfig config;
  config.site = sequence.site;
  config.gravity = sequence.gravity;
  config.model = model;
  config.observe = observe;
  return config;
}

}  // namespace

namespace {
struct SimulatedRun {
  std::vector<ImuSample> imu;
  std::vector<ReferenceSample> reference;
  ImuParameters truth;
};

// short.json through the simulator with the shipped navigation-grade example as the true errors and
// the noise the default config assumes (ARW, VRW, reference attitude).
SimulatedRun simulate(const TurntableTrajectory& trajectory, bool noise) {
  ImuSpec spec;
  const ImuParameters example =
      io::load_imu_parameters(std::string(SINSCAL_SOURCE_DIR) + "/data/params/navigation_grade_example.json");
  spec.gyro.fixed = example.gyro;
  spec.accelerometer.fixed = example.accelerometer;
  const CalibrationConfig defaults;
  spec.gyro_noise.white_noise_density = defaults.noise.gyro_arw(0);
  spec.accelerometer_noise.white_noise_density = defaults.noise.accel_vrw(0);
  spec.reference_attitude_noise = defaults.noise.attitude_observation;
  SimulationOptions options;
  options.seed = 6;
  options.noise = noise;
  const TurntableSimulator simulator(trajectory, draw_parameters(spec, options.seed), spec, options);
  SimulatedRun run;
  run.truth = simulator.truth();
  run.imu.reserve(trajectory.sample_count());
  simulator.run([&](const ImuSample& s) { run.imu.push_back(s); },
                [&](const ReferenceSample& s) { run.reference.push_back(s); });
  return run;
}

// Runs calibrate() and the covariance analysis with the same config; returns the largest
// |predicted / calibrate - 1| over all states (each state checked).
double compare_with_calibrate(const TurntableTrajectory& trajectory, const SimulatedRun& run,
                              const CalibrationConfig& config, double tolerance) {
  VectorImuSource imu_source(run.imu);
  VectorReferenceSource reference_source(run.reference);
  const CalibrationResult result = calibrate(config, imu_source, reference_source);
  ObservabilityOptions options;
  options.pwcs = false;
  const ObservabilityReport report = analyse_observability(trajectory, config, options);
  const Eigen::VectorXd actual = result.covariance.diagonal().cwiseSqrt();
  const Eigen::VectorXd& predicted = report.covariance.predicted_sigma;
  REQUIRE(actual.size() == predicted.size());
  double worst = 0.0;
  for (Eigen::Index i = 0; i < actual.size(); ++i) {
    const double ratio = predicted(i) / actual(i);
    INFO(io::observation_name(config.observe) << " " << report.layout.names()[static_cast<std::size_t>(i)] << ": predicted "
                                   << predicted(i) << ", calibrate " << actual(i) << ", ratio " << ratio);
    CHECK(std::abs(ratio - 1.0) < tolerance);
    worst = std::max(worst, std::abs(ratio - 1.0));
  }
  return worst;
}
}  // namespace

TEST_CASE("predicted sigma agree with the final sigma of calibrate on simulated data", "[observability][calibrate]") {
  const TurntableTrajectory trajectory(io::load_sequence(sequence_path("short.json")));
  // The default config (velocity + attitude, full model, linearised at zero errors) on a noisy run
  // with the example's errors: measured agreement 5e-4.
  const SimulatedRun noisy = simulate(trajectory, true);
  const TurntableSequence& sequence = trajectory.sequence();
  CHECK(compare_with_calibrate(trajectory, noisy,
                               config_for(sequence, InstallationModel::full, Observation::velocity_attitude),
                               kSigmaAgreement) < kSigmaAgreement);
}

TEST_CASE("velocity only, the predicted sigma agree with calibrate at the same linearisation point",
          "[observability][calibrate]") {
  // With velocity only, calibrate's final sigma depend on the data: the scale-factor sigma move by
  // +-30 % from one noise seed to the next (docs/observability.md), because the unobservable
  // coupling direction has second-order scale-factor components ~ dC zeta and the estimate wanders
  // along it. The recursion itself is checked on noise-free runs with both linearised at the truth
  // (the config's initial estimate = truth).
  const TurntableSequence instant = io::load_sequence(sequence_path("short.json"));
  const auto truth_config = [](const TurntableSequence& sequence, const SimulatedRun& run) {
    CalibrationConfig config = config_for(sequence, InstallationModel::full, Observation::velocity);
    config.initial.gyro = run.truth.gyro;
    config.initial.accel = run.truth.accelerometer;
    return config;
  };
  {
    // The same turns with 20 deg/s^2 ramps: the sculling floor is 1.4e-7 m/s per ramp end, calibrate
    // moves by 3e-4 sigma; measured agreement 4.8e-4.
    TurntableSequence ramped = instant;
    for (TurntableStep& step : ramped.steps) {
      if (step.kind == TurntableStep::Kind::rotate) step.accel = 20.0 * kDeg;
    }
    const TurntableTrajectory trajectory(ramped);
    const SimulatedRun clean = simulate(trajectory, false);
    const CalibrationConfig config = truth_config(ramped, clean);
    CHECK(compare_with_calibrate(trajectory, clean, config, kSigmaAgreement) < kSigmaAgreement);
  }
  const TurntableTrajectory trajectory(instant);
  const SimulatedRun clean = simulate(trajectory, false);
  CalibrationConfig config = truth_config(instant, clean);
  // Instant turns: the sculling floor moves calibrate's linearisation point (kVelocityOnlySigmaAgreement).
  CHECK(compare_with_calibrate(trajectory, clean, config, kVelocityOnlySigmaAgreement) < kVelocityOnlySigmaAgreement);
  // With the reference attitude every state is observable: the same noise-free run agrees to 1 %.
  config.observe = Observation::velocity_attitude;
  CHECK(compare_with_calibrate(trajectory, clean, config, kSigmaAgreement) < kSigmaAgreement);
}

namespace {
ObservabilityReport analyse(const TurntableTrajectory& trajectory, InstallationModel model, Observation observe,
                            bool covariance = false) {
  ObservabilityOptions options;
  options.covariance_analysis = covariance;
  return analyse_observability(trajectory, config_for(trajectory.sequence(), model, observe), options);
}

// The component of a direction (normalised coordinates) outside a null space with orthonormal basis N.
double outside(const Eigen::MatrixXd& N, const Eigen::VectorXd& direction) {
  const Eigen::VectorXd d = direction.normalized();
  return (d - N * (N.transpose() * d)).norm();
}
}  // namespace

TEST_CASE("imupos19, full model, velocity only: rank n - 3, the null space is the common-misalignment coupling",
          "[observability][imupos19]") {
  const TurntableTrajectory trajectory = io::load_trajectory(sequence_path("imupos19.json"));
  const ObservabilityReport r = analyse(trajectory, InstallationModel::full, Observation::velocity, true);
  const int n = r.layout.size();
  REQUIRE(n == 30);
  REQUIRE(r.coupling_representable);
  const SubspaceAnalysis& info = r.information;
  CHECK(info.rank == n - 3);
  CHECK(info.decision.gap > kMinimumGap);
  REQUIRE(info.coupling_angles_normalised.size() == 3);
  CHECK(info.coupling_angles_normalised.maxCoeff() < kCouplingAngleTolerance);
  CHECK(info.coupling_angles_si.maxCoeff() < kCouplingAngleTolerance);
  CHECK(info.matches_coupling);
  REQUIRE(info.aligned_to_coupling);
  // Column k is the analytic direction of zeta = e_k (unit vectors, SI).
  for (int k = 0; k < 3; ++k) {
    INFO("zeta = e_" << k);
    CHECK((info.unobservable.col(k) - r.coupling_directions.col(k)).norm() < kCouplingAngleTolerance);
  }
  // The states involved: attitude and installation only (participation of everything else ~ 0).
  for (int i = 0; i < n; ++i) {
    const std::string& name = r.layout.names()[static_cast<std::size_t>(i)];
    const bool involved = name.rfind("attitude_error", 0) == 0 || name.find("installation") != std::string::npos;
    INFO(name << " participation " << info.participation(i));
    if (!involved) CHECK(info.participation(i) < kInNullSpace);
  }

  // PWCS: every dwell has the classic static rank 9 and satisfies N(O_j) in N(F_j); the SOM, which
  // leaves out the rotations, sees the coupling as observable (the rotations move its attitude
  // part: phi = C_n_b(t) zeta); the dwells with their transitions from t0 give the rank of I.
  CHECK(r.pwcs.segments.size() == 19);
  for (const SegmentObservability& s : r.pwcs.segments) {
    INFO("step " << s.step_index);
    CHECK(s.rank == 9);
    CHECK(s.condition_holds);
  }
  CHECK(r.pwcs.condition_holds);
  CHECK(r.pwcs.som.rank == n);
  CHECK(r.pwcs.tom.rank == n - 3);
  CHECK(r.pwcs.tom.coupling_angles_normalised.maxCoeff() < kCouplingAngleTolerance);
  CHECK(r.pwcs.tom.coupling_angles_si.maxCoeff() < kCouplingAngleTolerance);

  // Covariance analysis: the coupling directions keep (about) their prior, everything else learns.
  const CovarianceAnalysis& c = r.covariance;
  for (int i = 0; i < n; ++i) {
    const std::string& name = r.layout.names()[static_cast<std::size_t>(i)];
    if (name.find("bias") != std::string::npos || name.find("scale_factor") != std::string::npos) {
      INFO(name);
      CHECK(c.degree_of_observability(i) > 10.0);
    }
  }
}

TEST_CASE("imupos19 with attitude observations, or the lower-triangular model: full rank",
          "[observability][imupos19]") {
  const TurntableTrajectory trajectory = io::load_trajectory(sequence_path("imupos19.json"));
  SECTION("full model, velocity + attitude") {
    const ObservabilityReport r = analyse(trajectory, InstallationModel::full, Observation::velocity_attitude);
    CHECK(r.information.rank == 30);
    CHECK(r.information.unobservable.cols() == 0);
    CHECK(r.pwcs.som.rank == 30);
    CHECK(r.pwcs.tom.rank == 30);
    for (const SegmentObservability& s : r.pwcs.segments) CHECK(s.rank == 12);
  }
  SECTION("lower-triangular model, velocity only") {
    const ObservabilityReport r = analyse(trajectory, InstallationModel::lower_triangular, Observation::velocity);
    CHECK(r.layout.size() == 24);
    CHECK_FALSE(r.coupling_representable);
    CHECK(r.information.rank == 24);
    CHECK(r.pwcs.tom.rank == 24);
  }
  SECTION("misalignment model, velocity only: rank n - 3, the coupling zeta itself") {
    const ObservabilityReport r = analyse(trajectory, InstallationModel::misalignment, Observation::velocity);
    CHECK(r.layout.size() == 24);
    CHECK(r.information.rank == 21);
    CHECK(r.information.decision.gap > kMinimumGap);
    CHECK(r.information.matches_coupling);
    CHECK(r.information.coupling_angles_normalised.maxCoeff() < kCouplingAngleTolerance);
    CHECK(r.information.coupling_angles_si.maxCoeff() < kCouplingAngleTolerance);
  }
}

TEST_CASE("a single long dwell: the classic unobservable states of static alignment", "[observability][static]") {
  TurntableSequence sequence = io::load_sequence(sequence_path("imupos19.json"));
  sequence.q_n_b0 = Quaternion::Identity();  // body = ENU: gyro x east, y north, z up
  sequence.steps = {TurntableStep::dwell(600.0)};
  const TurntableTrajectory trajectory(sequence);
  const EarthTerms& earth = trajectory.earth();
  const double omega_N = earth.omega_ie_n(1);
  const double omega_U = earth.omega_ie_n(2);
  const double g = earth.g_n.norm();

  const ObservabilityReport r = analyse(trajectory, InstallationModel::full, Observation::velocity);
  const StateLayout& layout = r.layout;
  const auto index = [&](const std::string& name) {
    const auto it = std::find(layout.names().begin(), layout.names().end(), name);
    REQUIRE(it != layout.names().end());
    return static_cast<int>(it - layout.names().begin());
  };
  // 30 states, 9 observable combinations: dv (3), the horizontal specific-force errors with the
  // tilts (2), the vertical one (1), the horizontal tilt rates (2) and the up-rate via the Earth rate (1).
  CHECK(r.information.rank == 9);
  CHECK(r.information.decision.gap > kMinimumGap);
  CHECK(r.pwcs.som.rank == 9);
  const Eigen::MatrixXd& N = r.information.null_normalised;
  const Eigen::VectorXd inverse_scale = r.scale.cwiseInverse();

  // Heading error with the east gyro bias: phi_U = 1 drifts the east tilt at omega_N, cancelled by
  // gyro.bias[0] = omega_N (the compensated rate error is -bias).
  Eigen::VectorXd heading = Eigen::VectorXd::Zero(layout.size());
  heading(index("attitude_error[2]")) = 1.0;
  heading(index("gyro.bias[0]")) = omega_N;
  CHECK(outside(N, inverse_scale.cwiseProduct(heading)) < kInNullSpace);

  // East tilt with the north accelerometer bias (g phi_E cancelled by accelerometer.bias[1] = g),
  // its Earth-rate drift cancelled by gyro biases.
  Eigen::VectorXd tilt = Eigen::VectorXd::Zero(layout.size());
  tilt(index("attitude_error[0]")) = 1.0;
  tilt(index("accelerometer.bias[1]")) = g;
  tilt(index("gyro.bias[1]")) = omega_U;
  tilt(index("gyro.bias[2]")) = -omega_N;
  CHECK(outside(N, inverse_scale.cwiseProduct(tilt)) < kInNullSpace);

  // The heading error alone is unobservable to within its participation; so is every gyro scale
  // factor (a constant rate error like a bias) and the common-misalignment coupling.
  CHECK(r.information.participation(index("attitude_error[2]")) > 0.99);
  CHECK(r.information.participation(index("gyro.scale_factor_error[0]")) > 0.99);
  CHECK(r.information.coupling_angles_normalised.maxCoeff() < kCouplingAngleTolerance);

  // An attitude reference adds the three attitude errors.
  const ObservabilityReport ra = analyse(trajectory, InstallationModel::full, Observation::velocity_attitude);
  CHECK(ra.information.rank == 12);
  CHECK(outside(ra.information.null_normalised, inverse_scale.cwiseProduct(heading)) > 0.5);
}

TEST_CASE("observability rejects unusable settings", "[observability]") {
  const TurntableTrajectory trajectory(io::load_sequence(sequence_path("short.json")));
  CalibrationConfig config = config_for(trajectory.sequence(), InstallationModel::full, Observation::velocity);
  config.filter_rate_hz = 200.0;  // above the 100 Hz IMU rate
  CHECK_THROWS_AS(analyse_observability(trajectory, config), std::invalid_argument);
  config.filter_rate_hz = 0.0;
  CHECK_THROWS_AS(analyse_observability(trajectory, config), std::invalid_argument);
  config.filter_rate_hz = 10.0;
  config.prior.gyro.bias = 0.0;  // a state with no prior cannot be normalised
  CHECK_THROWS_AS(analyse_observability(trajectory, config), std::invalid_argument);
}
