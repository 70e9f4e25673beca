#include <catch2/catch.hpp>
#include <boost/math/distributions/chi_squared.hpp>
#include <memory>
#include <thread>
#include <vector>

#include "sinscal/io/misfit_text.hpp"
#include "calibration_scenario.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
// Everything within 3 sigma: the acceptance criterion for a consistent filter.
constexpr double kThreeSigma = 3.0;

Eigen::VectorXd parameter_sigma(const CalibrationResult& r) {
  return r.covariance.diagonal().tail(r.layout.parameter_size()).cwiseSqrt();
}

// Common misalignment of both triads, zeta_k = (eta_gyro,k + eta_accel,k) / 2 with eta the
// first-order misalignment angles (antisymmetric part of dC): its 1-sigma from the covariance.
Vector3 common_misalignment_sigma(const CalibrationResult& r) {
  const StateLayout& layout = r.layout;
  Vector3 sigma;
  for (int k = 0; k < 3; ++k) {
    const Eigen::VectorXd c = misalignment_functional(layout, MisalignmentCombination::common, k);
    sigma(k) = std::sqrt(c.dot(r.covariance * c));
  }
  return sigma;
}
}  // namespace

TEST_CASE("navigation-grade run: every parameter within 3 sigma, sigma within the targets",
          "[calibrator][slow]") {
  const TurntableSequence seq = multi_position_sequence(30.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 7);
  CalibrationConfig config;
  config.site = seq.site;
  const CalibrationResult result = calibrate_run(run, config);
  const Eigen::VectorXd err = parameter_error(result, run.truth);
  const Eigen::VectorXd sigma = parameter_sigma(result);
  for (int i = 0; i < err.size(); ++i) {
    INFO(result.layout.names()[static_cast<std::size_t>(i + NavIdx::size)] << " error/sigma " << err(i) / sigma(i));
    CHECK(std::abs(err(i)) < kThreeSigma * sigma(i));
  }
  // The required sigma (for the ~40 min 19-position run; this 10 min run already meets them).
  CHECK(result.sigma.gyro.bias.maxCoeff() < 0.005 * kDegPerHour);
  CHECK(result.sigma.accelerometer.bias.maxCoeff() < 3.0 * kMicroG);
  CHECK(result.sigma.gyro.scale_factor_error.maxCoeff() < 2.0 * kPpm);
  CHECK(result.sigma.accelerometer.scale_factor_error.maxCoeff() < 2.0 * kPpm);
  CHECK(result.sigma.gyro.installation.maxCoeff() < 1.0 * kArcsec);
  CHECK(result.sigma.accelerometer.installation.maxCoeff() < 1.0 * kArcsec);
  // Not estimated: diagonal of dC has sigma 0.
  CHECK(result.sigma.gyro.installation.diagonal().isZero());
  // Innovations consistent: attitude NIS per dof near 1 (white reference noise as modelled). The
  // mean NIS per dof of N 3-dof updates of a consistent filter is chi2(3N) / (3N): mean 1, sd
  // sqrt(2 / (3N)), 0.0095 for the 7319 updates here; a Kalman filter's innovations are white, so no
  // correlation widens it. Measured once over seeds 1-40 of this scenario (closed-loop EKF, two
  // passes): mean 0.997, sd 0.0088, as the theory says. Four sd: a false alarm for ~1 seed in 16 000.
  constexpr double kNisSigmas = 4.0;
  const PassSummary& last_pass = result.passes.back();
  REQUIRE(last_pass.attitude.updates > 1000);
  const double nis_mean_sd = std::sqrt(2.0 / (3.0 * static_cast<double>(last_pass.attitude.updates)));
  CHECK(std::abs(last_pass.attitude.nis_mean - 1.0) < kNisSigmas * nis_mean_sd);
  CHECK(result.converged);
  // Errors of ~30 ppm / 30 arcsec are deep in the linear range: the second pass confirms the
  // first (it moves no parameter by more than a few thousandths of a sigma).
  REQUIRE(result.passes.size() == 2);
  CHECK(result.passes.back().max_change_sigma < 0.01);
}

TEST_CASE("Monte Carlo over 30 seeds: mean NEES inside the chi-square 95 % band", "[calibrator][montecarlo][slow]") {
  const TurntableSequence seq = multi_position_sequence(10.0);
  CalibrationConfig config;
  config.site = seq.site;
  constexpr int kRuns = 30;  // at least 20 required; 30 narrows the band to +-11 %
  double nees_sum = 0.0;
  int dof = 0;
  for (int seed = 1; seed <= kRuns; ++seed) {
    const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), static_cast<std::uint64_t>(seed));
    const CalibrationResult result = calibrate_run(run, config);
    const Eigen::VectorXd err = parameter_error(result, run.truth);
    dof = result.layout.parameter_size();
    const Eigen::MatrixXd P = result.covariance.bottomRightCorner(dof, dof);
    nees_sum += err.dot(P.ldlt().solve(err));
  }
  const boost::math::chi_squared_distribution<double> chi2(kRuns * dof);
  const double lo = boost::math::quantile(chi2, 0.025) / kRuns;
  const double hi = boost::math::quantile(chi2, 0.975) / kRuns;
  const double mean_nees = nees_sum / kRuns;
  INFO("mean NEES " << mean_nees << " band [" << lo << ", " << hi << "] for " << dof << " states");
  CHECK(mean_nees > lo);
  CHECK(mean_nees < hi);
}

TEST_CASE("velocity only: the common misalignment cannot beat the initial-attitude prior", "[calibrator][coupling][slow]") {
  const TurntableSequence seq = multi_position_sequence(20.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 11);
  CalibrationConfig config;
  config.site = seq.site;
  // The data cannot tell a common rotation of both triads from an attitude error, so what is
  // known of it comes from the prior: the initial attitude (10 arcsec) and the installation prior.
  SECTION("velocity, full model: stays at the prior") {
    config.observe = Observation::velocity;
    const CalibrationResult result = calibrate_run(run, config);
    const Vector3 s = common_misalignment_sigma(result);
    INFO("common misalignment sigma [arcsec] " << (s / kArcsec).transpose());
    constexpr double kNoFalseConfidence = 0.9;  // at least 90 % of the initial-attitude prior
    CHECK(s.minCoeff() > kNoFalseConfidence * config.prior.attitude_sigma);
  }
  SECTION("velocity + attitude, full model: converges") {
    const CalibrationResult result = calibrate_run(run, config);
    const Vector3 s = common_misalignment_sigma(result);
    INFO("common misalignment sigma [arcsec] " << (s / kArcsec).transpose());
    constexpr double kConverged = 0.1;  // an order of magnitude below the prior
    CHECK(s.maxCoeff() < kConverged * config.prior.attitude_sigma);
  }
  SECTION("velocity, lower-triangular model: everything converges") {
    config.observe = Observation::velocity;
    config.model = InstallationModel::lower_triangular;
    const CalibrationResult result = calibrate_run(run, config);
    const Eigen::MatrixXd P0 = prior_covariance(result.layout, config);
    const Eigen::VectorXd ratio = parameter_sigma(result).cwiseQuotient(P0.diagonal().tail(result.layout.parameter_size()).cwiseSqrt());
    INFO("largest posterior/prior sigma ratio " << ratio.maxCoeff());
    // With velocity only the gyro biases are seen through the tilt they build up: this 7-minute
    // run brings them to ~15 % of the 0.1 deg/h prior, every other parameter below 1 %.
    constexpr double kConvergedRatio = 0.25;
    CHECK(ratio.maxCoeff() < kConvergedRatio);
    // The truth's upper installation entries are not in the model: the gate rejects far more than
    // 1 - gate_probability of the innovations, so the result is not converged and says why.
    REQUIRE(result.misfit);
    const std::string explanation = io::not_converged_explanation(*result.misfit);
    INFO(explanation);
    CHECK_FALSE(result.converged);
    CHECK_THAT(explanation, Catch::Contains("--model full"));
  }
}

TEST_CASE("tactical grade with 1e-2 rad installation errors converges thanks to the passes", "[calibrator][tactical][slow]") {
  const TurntableSequence seq = multi_position_sequence(30.0);
  ImuSpec spec;
  const auto triad = [](double bias, double scale, double installation) {
    TriadErrorSpec t;
    t.sigma.bias = Vector3::Constant(bias);
    t.sigma.scale_factor_error = Vector3::Constant(scale);
    for (const auto& [i, j] : kInstallationEntries) t.sigma.installation(i, j) = installation;
    return t;
  };
  spec.gyro = triad(1.0 * kDegPerHour, 1e-3, 1e-2);
  spec.accelerometer = triad(1e-3 * 9.80665, 1e-3, 1e-2);
  spec.gyro_noise.white_noise_density = 0.05 * kDeg / 60.0;   // 0.05 deg/sqrt(h)
  spec.accelerometer_noise.white_noise_density = 50 * kMicroG;  // 50 ug/sqrt(Hz)
  spec.reference_attitude_noise = 5 * kArcsec;
  const SimulatedRun run = simulate_run(seq, spec, 5);
  CalibrationConfig config;
  config.site = seq.site;
  config.noise.gyro_arw = Vector3::Constant(0.05 * kDeg / 60.0);
  config.noise.accel_vrw = Vector3::Constant(50 * kMicroG);
  config.noise.attitude_observation = 5 * kArcsec;
  config.noise.velocity_observation = 1e-3;
  config.prior.attitude_sigma = 30 * kArcsec;
  config.prior.gyro = TriadSigma{5.0 * kDegPerHour, 5e-3, 3e-2};
  config.prior.accel = TriadSigma{5e-3 * 9.80665, 5e-3, 3e-2};
  const CalibrationResult result = calibrate_run(run, config);
  const Eigen::VectorXd err = parameter_error(result, run.truth);
  const Eigen::VectorXd sigma = parameter_sigma(result);
  for (int i = 0; i < err.size(); ++i) {
    INFO(result.layout.names()[static_cast<std::size_t>(i + NavIdx::size)] << " error/sigma " << err(i) / sigma(i));
    CHECK(std::abs(err(i)) < kThreeSigma * sigma(i));
  }
  INFO("passes " << result.passes.size());
  CHECK(result.converged);
  CHECK(result.passes.size() >= 2);  // the first pass alone is not enough at 1e-2 rad
  CHECK(result.passes.front().nonlinearity_sigma > config.passes.convergence);
}

namespace {
// A calibration with every history record (estimate and sigma of every state at 1 Hz).
struct RecordedCalibration {
  CalibrationResult result;
  std::vector<HistoryRecord> history;
};

RecordedCalibration calibrate_recorded(const SimulatedRun& run, const CalibrationConfig& config) {
  VectorImuSource imu(run.imu);
  VectorReferenceSource reference(run.reference);
  RecordedCalibration out;
  out.result = calibrate(config, imu, reference, [&](const HistoryRecord& r) { out.history.push_back(r); });
  return out;
}

bool same_history(const std::vector<HistoryRecord>& a, const std::vector<HistoryRecord>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].pass != b[k].pass || a[k].t != b[k].t || a[k].estimate != b[k].estimate || a[k].sigma != b[k].sigma) {
      return false;
    }
  }
  return true;
}
}  // namespace

TEST_CASE("calibration is deterministic: the same bits in another thread, after another calibration, from a copy",
          "[calibrator]") {
  // What could make a single-threaded calibration depend on more than its inputs: state kept
  // between calls (statics, caches), per-thread state (thread-locals, the floating-point
  // environment), addresses or uninitialised memory. The second run differs in all of them: an
  // unrelated calibration (another seed, velocity only) runs first, then the same calibration in a
  // new thread from a deep copy of the data. Every history record and the result must have the same
  // bits; a run of another seed must not (the comparison can fail).
  const TurntableSequence seq = multi_position_sequence(5.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 3);
  CalibrationConfig config;
  config.site = seq.site;
  const RecordedCalibration a = calibrate_recorded(run, config);
  REQUIRE(a.history.size() > 100);

  CalibrationConfig velocity_only = config;
  velocity_only.observe = Observation::velocity;
  calibrate_recorded(simulate_run(seq, navigation_grade_spec(), 4), velocity_only);  // in between, as above

  RecordedCalibration b;
  std::thread worker([&] {
    const auto copy = std::make_unique<SimulatedRun>(run);
    b = calibrate_recorded(*copy, config);
  });
  worker.join();
  CHECK(a.result.covariance == b.result.covariance);
  CHECK(a.result.state_estimate == b.result.state_estimate);
  CHECK(a.result.passes.size() == b.result.passes.size());
  CHECK(same_history(a.history, b.history));

  const RecordedCalibration another_seed = calibrate_recorded(simulate_run(seq, navigation_grade_spec(), 4), config);
  CHECK(another_seed.result.state_estimate != a.result.state_estimate);
  CHECK_FALSE(same_history(another_seed.history, a.history));
}

TEST_CASE("unusable data are reported, not calibrated", "[calibrator]") {
  const TurntableSequence seq = multi_position_sequence(5.0);
  SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 3);
  CalibrationConfig config;
  config.site = seq.site;
  SECTION("non-increasing time") {
    run.imu[100].t = run.imu[99].t;
    CHECK_THROWS_AS(calibrate_run(run, config), std::invalid_argument);
  }
  SECTION("reference ends before the IMU data") {
    run.reference.resize(run.reference.size() / 2);
    CHECK_THROWS_AS(calibrate_run(run, config), std::invalid_argument);
  }
  SECTION("no data") {
    run.imu.clear();
    CHECK_THROWS_AS(calibrate_run(run, config), std::invalid_argument);
  }
}

TEST_CASE("honest convergence: innovations that do not fit are not converged, whatever the gate", "[calibrator]") {
  // The navigation-grade run with the attitude observation noise told 2.5 times too small: NIS per
  // dof ~ 6 (issue 27 measured 5.94 on a real session with the gate off, reported "converged").
  const TurntableSequence seq = multi_position_sequence(10.0);
  const SimulatedRun run = simulate_run(seq, navigation_grade_spec(), 3);
  CalibrationConfig config;
  config.site = seq.site;
  config.noise.attitude_observation /= 2.5;
  for (const double gate : {0.0, 0.99999}) {
    config.gate.probability = gate;
    const CalibrationResult result = calibrate_run(run, config);
    INFO("gate probability " << gate << ": attitude NIS per dof " << result.passes.back().attitude.nis_mean);
    CHECK_FALSE(result.converged);
    if (gate == 0.0) {
      // with the gate on, the rejections are named first (when over 1e-3 of the innovations)
      CHECK(result.passes.back().attitude.nis_mean > 3.0);
      REQUIRE(result.misfit);
      CHECK(io::not_converged_explanation(*result.misfit).find("do not fit the covariance") != std::string::npos);
    }
  }
}
