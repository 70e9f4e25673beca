// Runs without a reference attitude: is the sigma honest? Monte Carlo over seeds on a
// short 19-position run (the rotations of data/sequences/short.json: 30 deg/s, 10 s dwells, 30 s
// alignment dwell), the common misalignment of both triads unobservable.
//
// Cause of the former 1.3x optimism (docs/reference_formats.md): the attitude corrections fed back
// into C_n_b turn the model's null direction (C_n_b delta, 0, common installation delta) while the
// covariance stayed put; the filter then gained information along the unobservable direction.
// SelfAlignmentAtRest::rotate_covariance_with_correction turns the covariance with the corrections.
#include <boost/math/distributions/chi_squared.hpp>
#include <catch2/catch.hpp>
#include <random>

#include "calibration_scenario.hpp"
#include "sinscal/filter/no_reference.hpp"
#include "sinscal/filter/replay.hpp"
#include "sinscal/mechanization/so3.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {
constexpr int kSeeds = 32;  // Monte Carlo size (~0.1 s per run in Release)
// Two-sided probability of the chi-square bands below (RMS error/sigma over 32 seeds: [0.69, 1.33];
// mean NEES per dof over 32 x 24: [0.87, 1.14]): fixed seeds make the test deterministic, and a
// consistent filter lands inside with odds 99:1. The band alone separates 1.3x only marginally; the
// sharp check of the cause is the second test (the sigma of the unobservable direction).
constexpr double kBandProbability = 0.99;
constexpr double kThreeSigma = 3.0;
// Without a reference the common misalignment learns nothing from the data: posterior/prior sigma
// stays near 1 (measured 0.72-0.97 with the rotation, 0.32-0.73 without it on seeds 1-8). Below
// this the filter claims information it cannot have.
constexpr double kMinUnobservableRatio = 0.6;

// The 19 positions of data/sequences/short.json.
TurntableSequence short_sequence() {
  TurntableSequence seq;
  seq.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  seq.rate_hz = 100.0;
  seq.q_n_b0 = Quaternion(0.5, -0.5, -0.5, -0.5);
  const double rate = 30.0 * kDeg;
  const RotationAxis X = RotationAxis::x;
  const RotationAxis Y = RotationAxis::y;
  const RotationAxis Z = RotationAxis::z;
  const std::vector<std::pair<RotationAxis, double>> rotations = {
      {Y, 90}, {Y, 90}, {Y, 90}, {Y, -90}, {Y, -90}, {Y, -90}, {Z, 90}, {X, 90}, {X, 90},
      {X, 90}, {X, -90}, {X, -90}, {X, -90}, {Z, 90}, {Z, 90}, {Z, -90}, {Z, -90}, {Z, -90}};
  seq.steps.push_back(TurntableStep::dwell(30.0));
  for (const auto& [axis, angle] : rotations) {
    seq.steps.push_back(TurntableStep::rotate(axis, RotationFrame::body, angle * kDeg, rate));
    seq.steps.push_back(TurntableStep::dwell(10.0));
  }
  return seq;
}

struct RunStatistics {
  Vector3 error = Vector3::Zero();  // common misalignment, estimate - truth [rad]
  Vector3 sigma = Vector3::Zero();  // its posterior 1-sigma [rad]
  Vector3 prior = Vector3::Zero();  // its prior 1-sigma [rad]
  double nees = 0.0;                // over all parameter states
  int dof = 0;
};

RunStatistics run_once(const TurntableSequence& seq, const ImuSpec& spec, std::uint64_t seed, bool matched_prior,
                       bool rotate) {
  const SimulatedRun run = simulate_run(seq, spec, seed);
  CalibrationConfig config;
  config.site = seq.site;
  if (matched_prior) {
    // The prior the truth is drawn from (navigation_grade_spec): error/sigma is then N(0, 1).
    config.prior.gyro = TriadSigma{0.01 * kDegPerHour, 30 * kPpm, 30 * kArcsec};
    config.prior.accel = TriadSigma{50 * kMicroG, 30 * kPpm, 30 * kArcsec};
  }
  VectorImuSource imu(run.imu);
  const NoReferenceAlignment aligned = align_without_reference(config, imu);
  const CalibrationConfig filter_config = no_reference_filter_config(config, aligned);
  SelfAlignmentAtRest attitude{aligned};
  attitude.rotate_covariance_with_correction = rotate;
  ImuSourceFrom filter_imu(imu, aligned.alignment_interval.t_end);
  filter_imu.rewind();
  const CalibrationResult result = calibrate(filter_config, filter_imu, attitude);

  const int np = result.layout.parameter_size();
  const Eigen::VectorXd err = parameter_error(result, run.truth);
  const Eigen::MatrixXd P = result.covariance.bottomRightCorner(np, np);
  const Eigen::MatrixXd P0 = prior_covariance(result.layout, filter_config).bottomRightCorner(np, np);
  RunStatistics stats;
  for (int k = 0; k < 3; ++k) {
    const Eigen::VectorXd c =
        misalignment_functional(result.layout, MisalignmentCombination::common, k).tail(np);
    stats.error(k) = c.dot(err);
    stats.sigma(k) = std::sqrt(c.dot(P * c));
    stats.prior(k) = std::sqrt(c.dot(P0 * c));
  }
  stats.nees = err.dot(P.ldlt().solve(err));
  stats.dof = np;
  return stats;
}

// [lo, hi] of sqrt(chi2_dof / dof) with two-sided probability kBandProbability.
std::pair<double, double> rms_band(double dof) {
  const boost::math::chi_squared_distribution<double> chi2(dof);
  const double tail = 0.5 * (1.0 - kBandProbability);
  return {std::sqrt(boost::math::quantile(chi2, tail) / dof), std::sqrt(boost::math::quantile(chi2, 1.0 - tail) / dof)};
}
}  // namespace

TEST_CASE("no reference, Monte Carlo with the truth drawn from the prior: error/sigma of the common misalignment and NEES consistent",
          "[calibrator][no_reference][monte_carlo][slow]") {
  const TurntableSequence seq = short_sequence();
  const ImuSpec spec = navigation_grade_spec();
  Vector3 sum_squares = Vector3::Zero();
  double nees_sum = 0.0;
  int dof = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const RunStatistics s = run_once(seq, spec, static_cast<std::uint64_t>(seed), true, true);
    sum_squares += s.error.cwiseQuotient(s.sigma).cwiseAbs2();
    nees_sum += s.nees;
    dof = s.dof;
  }
  const auto [lo, hi] = rms_band(kSeeds);
  for (int k = 0; k < 3; ++k) {
    const double rms = std::sqrt(sum_squares(k) / kSeeds);
    INFO("common misalignment " << k << ": RMS error/sigma " << rms << " over " << kSeeds << " seeds, band [" << lo
                                << ", " << hi << "]");
    CHECK(rms > lo);
    CHECK(rms < hi);
  }
  // Mean NEES / dof: (sum of kSeeds chi2_dof) / (kSeeds dof) ~ chi2_{kSeeds dof} / (kSeeds dof).
  const auto [nees_lo, nees_hi] = rms_band(static_cast<double>(kSeeds * dof));
  const double nees_per_dof = nees_sum / (kSeeds * dof);
  INFO("mean NEES " << nees_sum / kSeeds << " of " << dof << " dof; band per dof [" << nees_lo * nees_lo << ", "
                    << nees_hi * nees_hi << "]");
  CHECK(nees_per_dof > nees_lo * nees_lo);
  CHECK(nees_per_dof < nees_hi * nees_hi);
}

TEST_CASE("no reference, default prior: the common misalignment keeps its prior sigma only with the covariance turned with the corrections",
          "[calibrator][no_reference]") {
  const TurntableSequence seq = short_sequence();
  const ImuSpec spec = navigation_grade_spec();
  double smallest_ratio_without = 1.0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const RunStatistics with = run_once(seq, spec, seed, false, true);
    const RunStatistics without = run_once(seq, spec, seed, false, false);
    for (int k = 0; k < 3; ++k) {
      INFO("seed " << seed << ", common misalignment " << k << ": prior " << with.prior(k) / kArcsec
                   << " arcsec, posterior " << with.sigma(k) / kArcsec << " (unrotated " << without.sigma(k) / kArcsec
                   << "), error " << with.error(k) / kArcsec << " arcsec");
      CHECK(with.sigma(k) > kMinUnobservableRatio * with.prior(k));
      CHECK(std::abs(with.error(k)) < kThreeSigma * with.sigma(k));
      smallest_ratio_without = std::min(smallest_ratio_without, without.sigma(k) / without.prior(k));
    }
  }
  // The cause: without the rotation the filter claims information along the unobservable direction.
  CHECK(smallest_ratio_without < kMinUnobservableRatio);
}

TEST_CASE("no reference: the alignment Jacobian (central differences of the TRIAD) against the analytic level and heading rows",
          "[calibrator][no_reference]") {
  // Noise-free data compensated with the true errors: the TRIAD returns the true attitude, and the
  // first-order alignment errors are (C_est = (I - [phi x]) C_true, dp = estimate - truth; f primary,
  // f x omega secondary, Shuster & Oh 1981; Groves 2013 eqs. 5.102-5.103):
  //   level from an accelerometer bias:  phi_E = (C_n_b db_a)_N / g,  phi_N = -(C_n_b db_a)_E / g
  //   heading from a gyro bias:          phi_U = (C_n_b db_g)_E / (Omega cos L)
  //   level from a gyro bias:            0 (the level comes from f alone)
  // The IMU has biases only: with scale factor or installation errors the bias is compensated through
  // (I + dC)^-1 diag(1 + k)^-1 and the rows change by |dC| + |k| (measured 2e-4 relative for the
  // navigation-grade draws). Relative tolerance: the central differences' truncation (h / |x|)^2 ~
  // 1e-10 and round-off ~1e-10 of the differenced log_so3; 1e-6 leaves room.
  constexpr double kRelative = 1e-6;
  const TurntableSequence seq = short_sequence();
  ImuSpec spec = navigation_grade_spec();
  for (TriadErrorSpec* triad : {&spec.gyro, &spec.accelerometer}) {
    triad->sigma.scale_factor_error.setZero();
    triad->sigma.installation.setZero();
  }
  const SimulatedRun run = simulate_run(seq, spec, 3, false);
  CalibrationConfig config;
  config.site = seq.site;
  config.initial.gyro = run.truth.gyro;
  config.initial.accel = run.truth.accelerometer;
  VectorImuSource imu(run.imu);
  const NoReferenceAlignment alignment = align_without_reference(config, imu);
  const AlignedAttitude aligned = align_at(config, alignment, run.truth.gyro, run.truth.accelerometer);
  const Matrix3 C = aligned.q_n_b.toRotationMatrix();
  const EarthTerms earth = earth_terms(config.gravity, config.site, Vector3::Zero());
  const double g = earth.g_n.norm();
  const double omega_h = wgs84::kEarthRate * earth.cos_lat;
  constexpr int kGyroBias = TriadParam::bias;
  constexpr int kAccelBias = TriadParam::size + TriadParam::bias;
  const Eigen::Matrix<double, 1, 3> level_e = C.row(1) / g;
  const Eigen::Matrix<double, 1, 3> level_n = -C.row(0) / g;
  const Eigen::Matrix<double, 1, 3> heading = C.row(0) / omega_h;
  const auto close = [&](const Eigen::Matrix<double, 1, 3>& numeric, const Eigen::Matrix<double, 1, 3>& analytic) {
    INFO("numeric " << numeric << ", analytic " << analytic);
    CHECK((numeric - analytic).norm() < kRelative * analytic.norm());
  };
  close(aligned.J_att_param.block<1, 3>(0, kAccelBias), level_e);
  close(aligned.J_att_param.block<1, 3>(1, kAccelBias), level_n);
  close(aligned.J_att_param.block<1, 3>(2, kGyroBias), heading);
  CHECK(aligned.J_att_param.block<2, 3>(0, kGyroBias).norm() < kRelative * heading.norm());
}

TEST_CASE("no reference: the attitude reset Jacobian maps the error before a correction onto the error after it",
          "[calibrator][no_reference]") {
  // Independent truth: the rotations themselves. C_true = exp([(phi_hat + e) x]) C_est, the correction
  // C_new = exp([phi_hat x]) C_est; the error after it is log(C_true C_new^T), to O(|e|^2).
  // e = 1e-6 rad: the neglected second order is |e| / 2 ~ 5e-7 relative and log_so3's round-off
  // near the identity ~1e-10 relative; 1e-5 leaves room and is far below the |phi_hat| / 2 (>= 5e-3
  // here) by which a rotation by the whole correction misses.
  constexpr double kRelative = 1e-5;
  constexpr double kError = 1e-6;  // [rad]
  constexpr double kWellAbove = 100.0;
  constexpr double kMissFraction = 0.5;
  const Matrix3 C_est = exp_so3(Vector3(0.3, -1.1, 2.0));
  for (const Vector3& phi_hat : {Vector3(1e-2, 0.0, 0.0), Vector3(-3e-3, 2e-2, 8e-3), Vector3(0.2, -0.4, 0.3)}) {
    for (const Vector3& direction : {Vector3(1.0, 0.0, 0.0), Vector3(0.0, 0.0, 1.0), Vector3(0.6, -0.48, 0.64)}) {
      const Vector3 e = kError * direction;
      const Matrix3 C_true = exp_so3(phi_hat + e) * C_est;
      const Matrix3 C_new = exp_so3(phi_hat) * C_est;
      const Vector3 after = log_so3(C_true * C_new.transpose());
      const Vector3 mapped = attitude_reset_jacobian(phi_hat) * e;
      const Vector3 turned = exp_so3(phi_hat) * e;  // the whole correction's rotation
      INFO("phi_hat " << phi_hat.transpose() << ", e " << e.transpose() << ": after " << after.transpose()
                      << ", J_l e " << mapped.transpose() << ", exp(phi_hat) e " << turned.transpose());
      CHECK((mapped - after).norm() < kRelative * e.norm());
      // The whole rotation misses by |phi_hat x e| / 2 to first order (checked where that is well
      // above the tolerance; half of it separates the miss from the neglected orders).
      const double miss = 0.5 * phi_hat.cross(e).norm();
      if (miss > kWellAbove * kRelative * e.norm()) CHECK((turned - after).norm() > kMissFraction * miss);
    }
  }
}

TEST_CASE("no reference: the observability-constrained reset maps the common-misalignment null direction onto the new one",
          "[calibrator][no_reference]") {
  // Independent truth: the analytic null direction (common_misalignment_directions) at the attitude
  // before and after the correction. Round-off of 3 x n products of O(1) entries: 1e-12 leaves room.
  constexpr double kRoundOff = 1e-12;
  // The unconstrained reset misses by |[phi_hat x]|_F / 2 = |phi_hat| / sqrt(2) (first order); a
  // quarter of |phi_hat| separates a miss from a hit.
  constexpr double kMissBelow = 0.25;
  const Matrix3 C_n_b = exp_so3(Vector3(0.3, -1.1, 2.0));
  const Vector3 phi_hat(-3e-3, 2e-2, 8e-3);
  const StateLayout full(InstallationModel::full);
  const Eigen::MatrixXd G_att =
      observability_constrained_reset(common_misalignment_directions(full, Matrix3::Identity()), C_n_b, phi_hat);
  const Eigen::MatrixXd N = common_misalignment_directions(full, C_n_b).directions;
  const Eigen::MatrixXd N_after = common_misalignment_directions(full, exp_so3(phi_hat) * C_n_b).directions;
  CHECK((G_att * N - N_after.middleRows<3>(NavIdx::att)).norm() < kRoundOff);
  // The unconstrained reset misses it.
  const Matrix3 G = attitude_reset_jacobian(phi_hat);
  CHECK((G * N.middleRows<3>(NavIdx::att) - N_after.middleRows<3>(NavIdx::att)).norm() > kMissBelow * phi_hat.norm());
  // A layout without that direction (the accelerometer triad lower-triangular) keeps G.
  const StateLayout lower(InstallationModel::gyro_full_accel_lower);
  const Eigen::MatrixXd G_lower =
      observability_constrained_reset(common_misalignment_directions(lower, Matrix3::Identity()), C_n_b, phi_hat);
  CHECK((G_lower.middleCols<3>(NavIdx::att) - G).norm() < kRoundOff);
  CHECK(G_lower.rightCols(lower.size() - NavIdx::size).norm() == 0.0);
}

TEST_CASE("no reference: the constrained reset at the estimates maps the exact body rotation before the feedback onto the one after",
          "[calibrator][no_reference]") {
  // Independent truth: the exact rotation's null direction (common_misalignment_directions at the sensor
  // errors, from body_rotation_derivative) before and after a feedback of the attitude and of the
  // installation errors of a tactical hand session (1e-2 rad). Round-off of n x n products: 1e-12.
  constexpr double kRoundOff = 1e-12;
  // The additive direction dC + [zeta x] misses the exact one by ~|dC| (1e-2 here); a tenth of that
  // separates a miss from a hit.
  constexpr double kMissBelow = 1e-3;
  const Matrix3 C_n_b = exp_so3(Vector3(0.3, -1.1, 2.0));
  const Vector3 phi_hat(-3e-3, 2e-2, 8e-3);
  const StateLayout full(InstallationModel::full);
  TriadErrors gyro;
  gyro.scale_factor_error = Vector3(3e-4, -2e-4, 1e-4);
  gyro.installation << 0.0, -1.8e-2, 3.7e-3, -1.65e-2, 0.0, 1.6e-3, -8.3e-3, -9.6e-3, 0.0;
  TriadErrors accel;
  accel.scale_factor_error = Vector3(-4.6e-4, -1.4e-3, 1e-5);
  accel.installation << 0.0, -1.1e-2, 1.6e-2, -1.9e-2, 0.0, 2.5e-3, -4.7e-3, 1.3e-2, 0.0;
  TriadErrors gyro_after = gyro;
  gyro_after.installation(0, 1) += 2e-3;
  gyro_after.installation(2, 0) -= 1e-3;
  TriadErrors accel_after = accel;
  accel_after.scale_factor_error(1) += 5e-4;
  const CouplingSubspace before = common_misalignment_directions(full, C_n_b, ImuParameters{gyro, accel});
  const CouplingSubspace after =
      common_misalignment_directions(full, exp_so3(phi_hat) * C_n_b, ImuParameters{gyro_after, accel_after});
  const Eigen::MatrixXd G = observability_constrained_reset(before, after, phi_hat);
  CHECK((G * before.directions - after.directions).norm() < kRoundOff);
  // The additive reset (attitude rows only, the additive direction) leaves the exact direction's slip.
  const Eigen::MatrixXd G_att =
      observability_constrained_reset(common_misalignment_directions(full, Matrix3::Identity()), C_n_b, phi_hat);
  Eigen::MatrixXd G_additive = Eigen::MatrixXd::Identity(full.size(), full.size());
  G_additive.middleRows<3>(NavIdx::att) = G_att;
  CHECK((G_additive * before.directions - after.directions).norm() > kMissBelow);
  // Outside the attitude rows and the triads' rows G is the identity (the velocity is not reset).
  CHECK((G.middleRows<3>(NavIdx::dv) - Eigen::MatrixXd::Identity(full.size(), full.size()).middleRows<3>(NavIdx::dv))
            .norm() < kRoundOff);
}

TEST_CASE("no reference: the structured constrained reset of the covariance equals G P G^T",
          "[calibrator][no_reference]") {
  // Independent truth: the dense product with G from observability_constrained_reset(before, after, phi).
  // Round-off of n x n products of entries of order 1, relative to |P|: 1e-12.
  constexpr double kRoundOff = 1e-12;
  const Matrix3 C_n_b = exp_so3(Vector3(-0.7, 0.4, 1.3));
  const Vector3 phi_hat(4e-3, -1.5e-2, 2e-2);
  TriadErrors gyro;
  gyro.scale_factor_error = Vector3(3e-4, -2e-4, 1e-4);
  gyro.installation << 0.0, -1.8e-2, 3.7e-3, -1.65e-2, 0.0, 1.6e-3, -8.3e-3, -9.6e-3, 0.0;
  TriadErrors accel;
  accel.installation << 0.0, -1.1e-2, 1.6e-2, -1.9e-2, 0.0, 2.5e-3, -4.7e-3, 1.3e-2, 0.0;
  TriadErrors gyro_after = gyro;
  gyro_after.installation(1, 2) += 3e-3;
  for (const InstallationModel model : {InstallationModel::full, InstallationModel::gyro_full_accel_lower}) {
    const StateLayout layout(model);
    const int n = layout.size();
    std::mt19937 random(7);
    std::normal_distribution<double> normal;
    Eigen::MatrixXd A(n, n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) A(i, j) = normal(random);
    }
    const Eigen::MatrixXd P = A * A.transpose() + Eigen::MatrixXd::Identity(n, n);
    const CouplingSubspace before = common_misalignment_directions(layout, C_n_b, ImuParameters{gyro, accel});
    const CouplingSubspace after =
        common_misalignment_directions(layout, exp_so3(phi_hat) * C_n_b, ImuParameters{gyro_after, accel});
    CHECK(before.representable == (model == InstallationModel::full));
    const Eigen::MatrixXd G = observability_constrained_reset(before, after, phi_hat);
    const Eigen::MatrixXd dense = G * P * G.transpose();
    CHECK((constrained_reset_covariance(before, after, phi_hat, P) - dense).norm() < kRoundOff * dense.norm());
  }
}
