// Numerical health of the calibration filter over long and corrupted runs (docs/trust.md).
//
// (a) A 48-hour static run keeps the covariance finite, symmetric and positive definite, with
//     every sigma positive and never above its prior, the innovations consistent.
//     Rates: the IMU at 2 Hz and the filter at 1 Hz (the defaults are 100 Hz data and a 10 Hz
//     filter). The data are generated on the fly (memory does not grow), and what stresses the
//     covariance is the number of filter epochs (172 800 predict + 2 updates each, with Joseph
//     form and symmetrisation) and the long time over which the observable directions shrink
//     while the unobservable ones of a single static position stay at the prior (a condition
//     number of P far beyond any turntable run), not the sample rate: a static body turns only at
//     the Earth rate, 3.6e-5 rad per 0.5 s sample, where the mechanization is exact to second order.
//     At the default rates the same run costs ~40x more (about a minute here, far longer under the
//     sanitizers).
// (b) A corrupted run (a huge jump in the data in the middle of the run) is gated, with the
//     rejections counted in the result, or stopped with an error; the result never holds a
//     diverged covariance or estimate.
#include <catch2/catch.hpp>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/kalman.hpp"
#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {

using sinscal::units::kPi;
using sinscal::units::kDeg;
using sinscal::units::kArcsec;
using sinscal::units::kDegPerHour;
using sinscal::units::kMicroG;
using sinscal::units::kPpm;
constexpr double kHour = 3600.0;

// Rates of the long run (see the file comment).
constexpr double kStaticImuRateHz = 2.0;
constexpr double kStaticFilterRateHz = 1.0;
constexpr double kStaticDuration = 48.0 * kHour;

// |P - P^T| relative to max |P|: the filter symmetrises P after every step, so only the round-off
// of one symmetrisation (a few ulp) may remain.
constexpr double kSymmetryTolerance = 1e-14;
// A sigma may not exceed its prior: the parameters are random constants (no process noise), so
// their variance can only shrink; the factor allows the round-off of 172 800 Joseph updates.
constexpr double kPriorGrowthTolerance = 1.0 + 1e-9;
// Consistency of the innovations: E[NIS / dof] = 1 for a filter whose noise model matches the
// data. Attitude: the simulated reference noise is the filter's 2 arcsec, so the mean of 172 800
// updates must be 1 to within its sampling error (~0.003) plus the model mismatch of a 2 Hz
// mechanization; +-10 % leaves room for that and fails an overconfident (>> 1) or a
// stalled (<< 1) filter. Velocity: the filter's zero-velocity noise (1e-4 m/s, table
// micro-motion) is not in the synthetic data, so the NIS is below 1; it must not be above.
constexpr double kAttitudeNisLow = 0.9;
constexpr double kAttitudeNisHigh = 1.1;
constexpr double kVelocityNisHigh = 1.0;
// The total sensor error at the rest input is observable (gyro: the attitude drift against the
// reference; accelerometer: velocity and tilt): after 48 h its sigma must have dropped far below
// the prior bias sigma (the run did filter something; expected ~1e-3 of it: ARW / sqrt(48 h)).
constexpr double kObservableSigmaFraction = 0.01;
// The same for a 1-hour run: that sigma falls as ARW / sqrt(T), so 48 h / 1 h gives sqrt(48) times more.
const double kObservableSigmaFractionOneHour = kObservableSigmaFraction * std::sqrt(48.0);
constexpr double kThreeSigma = 3.0;

/// Exact increments of a body at rest on the Earth at `site` with attitude q_n_b, through the
/// SPEC sensor model of `truth`, plus white noise: omega_ib_b = C_b_n omega_ie_n and
/// f_ib_b = -C_b_n g_n are constant in b, so dtheta = omega_ib_b dt and dv = f_ib_b dt exactly.
/// Generated on the fly; rewind() restarts the noise stream (every pass sees the same data).
class StaticImuSource : public ImuSource {
 public:
  StaticImuSource(const Geodetic& site, const Quaternion& q_n_b, const ImuParameters& truth, double rate_hz,
                  double duration, double gyro_arw, double accel_vrw, std::uint64_t seed)
      : truth_(truth),
        dt_(1.0 / rate_hz),
        rate_hz_(rate_hz),
        count_(static_cast<std::size_t>(std::llround(duration * rate_hz))),
        gyro_sigma_(gyro_arw * std::sqrt(dt_)),
        accel_sigma_(accel_vrw * std::sqrt(dt_)),
        seed_(seed),
        rng_(seed) {
    const EarthTerms earth = earth_terms(GravityModel{}, site, Vector3::Zero());
    const Matrix3 C_b_n = q_n_b.toRotationMatrix().transpose();
    omega_ib_b_ = C_b_n * earth.omega_ie_n;
    f_ib_b_ = -(C_b_n * earth.g_n);
  }

  /// Adds `jump` to the dtheta and dv of sample `index` (1-based): a corrupted record (several calls
  /// corrupt several samples).
  void corrupt(std::size_t index, const Vector3& dtheta_jump, const Vector3& dv_jump) {
    corruptions_.push_back(Corruption{index, dtheta_jump, dv_jump});
  }

  bool next(ImuSample& s) override {
    if (k_ >= count_) return false;
    ++k_;
    s.t = static_cast<double>(k_) / rate_hz_;
    s.dtheta = measure_increment(truth_.gyro, omega_ib_b_ * dt_, dt_) + gyro_sigma_ * noise();
    s.dv = measure_increment(truth_.accelerometer, f_ib_b_ * dt_, dt_) + accel_sigma_ * noise();
    for (const Corruption& c : corruptions_) {
      if (k_ == c.index) {
        s.dtheta += c.dtheta_jump;
        s.dv += c.dv_jump;
      }
    }
    return true;
  }
  void rewind() override {
    k_ = 0;
    rng_.seed(seed_);
    normal_.reset();
  }

 private:
  Vector3 noise() { return Vector3(normal_(rng_), normal_(rng_), normal_(rng_)); }

  ImuParameters truth_;
  double dt_;
  double rate_hz_;
  std::size_t count_;
  double gyro_sigma_;   // [rad] per sample
  double accel_sigma_;  // [m/s] per sample
  std::uint64_t seed_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
  Vector3 omega_ib_b_;
  Vector3 f_ib_b_;
  std::size_t k_ = 0;
  struct Corruption {
    std::size_t index;  // 1-based sample
    Vector3 dtheta_jump;
    Vector3 dv_jump;
  };
  std::vector<Corruption> corruptions_;
};

/// The turntable's reference attitude of the resting body, with white noise of `sigma` per axis.
class StaticReferenceSource : public ReferenceSource {
 public:
  StaticReferenceSource(const Quaternion& q_n_b, double rate_hz, double duration, double sigma, std::uint64_t seed)
      : q_n_b_(q_n_b),
        rate_hz_(rate_hz),
        count_(static_cast<std::size_t>(std::llround(duration * rate_hz))),
        sigma_(sigma),
        seed_(seed),
        rng_(seed) {}
  bool next(ReferenceSample& s) override {
    if (k_ >= count_) return false;
    ++k_;
    s.t = static_cast<double>(k_) / rate_hz_;
    const Vector3 error(normal_(rng_), normal_(rng_), normal_(rng_));
    s.q_n_b = (q_n_b_ * Quaternion(exp_so3(sigma_ * error))).normalized();
    return true;
  }
  void rewind() override {
    k_ = 0;
    rng_.seed(seed_);
    normal_.reset();
  }

 private:
  Quaternion q_n_b_;
  double rate_hz_;
  std::size_t count_;
  double sigma_;
  std::uint64_t seed_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
  std::size_t k_ = 0;
};

ImuParameters navigation_grade_truth() {
  ImuParameters p;
  p.gyro.bias = Vector3(0.01, -0.012, 0.008) * kDegPerHour;
  p.gyro.scale_factor_error = Vector3(20, -30, 15) * kPpm;
  p.gyro.installation << 0, -12, 18, 15, 0, -20, -10, 25, 0;
  p.gyro.installation *= kArcsec;
  p.accelerometer.bias = Vector3(50, -40, 60) * kMicroG;
  p.accelerometer.scale_factor_error = Vector3(40, -25, 30) * kPpm;
  p.accelerometer.installation << 0, 20, -15, -18, 0, 12, 22, -16, 0;
  p.accelerometer.installation *= kArcsec;
  return p;
}

struct StaticRun {
  Geodetic site{45.75 * kDeg, 126.63 * kDeg, 150.0};
  // A tilted, turned rest position (not level, not north-aligned): every axis sees gravity and
  // the Earth rate.
  Quaternion q_n_b = Quaternion(exp_so3(Vector3(0.3, -0.2, 1.1))).normalized();
  ImuParameters truth = navigation_grade_truth();
  CalibrationConfig config;

  StaticRun() {
    config.site = site;
    config.filter_rate_hz = kStaticFilterRateHz;
    config.passes.max = 1;
    config.history_interval = kHour;
  }
  StaticImuSource imu(double duration) const {
    return StaticImuSource(site, q_n_b, truth, kStaticImuRateHz, duration, config.noise.gyro_arw.x(),
                           config.noise.accel_vrw.x(), 1);
  }
  StaticReferenceSource reference(double duration) const {
    return StaticReferenceSource(q_n_b, kStaticImuRateHz, duration, config.noise.attitude_observation, 2);
  }
};

/// Finite, symmetric, positive definite (the filter's own check and an independent eigenvalue
/// check of the correlation matrix, which is free of the states' very different units).
void check_healthy_covariance(const Eigen::MatrixXd& P) {
  REQUIRE(P.allFinite());
  const double scale = P.cwiseAbs().maxCoeff();
  CHECK((P - P.transpose()).cwiseAbs().maxCoeff() <= kSymmetryTolerance * scale);
  ErrorStateKalman kf(static_cast<int>(P.rows()));
  kf.set_covariance(P);
  const FilterHealth health = kf.health();
  CHECK(health.finite);
  CHECK(health.positive_definite);
  const Eigen::VectorXd inverse_sigma = P.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd correlation = inverse_sigma.asDiagonal() * P * inverse_sigma.asDiagonal();
  CHECK(correlation.llt().info() == Eigen::Success);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(correlation, Eigen::EigenvaluesOnly);
  INFO("smallest eigenvalue of the correlation matrix " << eigen.eigenvalues().minCoeff());
  CHECK(eigen.eigenvalues().minCoeff() > 0.0);
}

/// Every sigma positive, finite, and not above its prior (navigation states: not above the prior
/// either, as both are observed at every epoch of a static run).
/// `offset`: the state index of sigma(0).
void check_sigma(const Eigen::VectorXd& sigma, const Eigen::VectorXd& prior_sigma, const StateLayout& layout,
                 double t, Eigen::Index offset = 0) {
  for (Eigen::Index i = 0; i < sigma.size(); ++i) {
    INFO("t = " << t << " s, " << layout.names()[static_cast<std::size_t>(offset + i)] << ": sigma " << sigma(i)
                << ", prior " << prior_sigma(i));
    CHECK(std::isfinite(sigma(i)));
    CHECK(sigma(i) > 0.0);
    CHECK(sigma(i) <= kPriorGrowthTolerance * prior_sigma(i));
  }
}

/// The statically observable part of the estimate: the total sensor error at the rest input,
/// e = compensate(estimate, measure(truth, x_b)) - x_b (3 combinations per triad of bias, scale
/// factor and installation), within 3 sigma of zero, sigma from the covariance through the
/// compensation Jacobian, and that sigma below `sigma_fraction` of the prior bias sigma.
void check_observable_errors(const StaticRun& run, const CalibrationResult& result,
                             double sigma_fraction = kObservableSigmaFraction) {
  const StateLayout& layout = result.layout;
  const auto check_observable = [&](const char* sensor, const TriadErrors& truth, const TriadErrors& estimate,
                                    const TriadStateBlock& block, const Vector3& x_b, double prior_bias_sigma) {
    const Vector3 x_meas = measure(truth, x_b);
    const Vector3 residual = compensate(estimate, x_meas) - x_b;
    const TriadJacobian J_comp_param = compensation_jacobian(estimate, x_meas, 1.0);
    const Eigen::MatrixXd J_comp_state = J_comp_param * block.J_param_state;
    const Eigen::MatrixXd P_block = result.covariance.block(block.offset, block.offset, block.size, block.size);
    const Matrix3 P_residual = J_comp_state * P_block * J_comp_state.transpose();
    for (int i = 0; i < 3; ++i) {
      INFO(sensor << " total error at rest, axis " << i << ": " << residual(i) << ", sigma "
                  << std::sqrt(P_residual(i, i)));
      CHECK(std::abs(residual(i)) <= kThreeSigma * std::sqrt(P_residual(i, i)));
      CHECK(std::sqrt(P_residual(i, i)) < sigma_fraction * prior_bias_sigma);
    }
  };
  const EarthTerms earth = earth_terms(GravityModel{}, run.site, Vector3::Zero());
  const Matrix3 C_b_n = run.q_n_b.toRotationMatrix().transpose();
  check_observable("gyro", run.truth.gyro, result.estimate.gyro, layout.gyro(), C_b_n * earth.omega_ie_n,
                   run.config.prior.gyro.bias);
  check_observable("accelerometer", run.truth.accelerometer, result.estimate.accelerometer, layout.accelerometer(),
                   -(C_b_n * earth.g_n), run.config.prior.accel.bias);
}

}  // namespace

TEST_CASE("a 48-hour static run keeps the covariance healthy and the sigmas sane", "[calibrator][trust][health][slow]") {
  const StaticRun run;
  StaticImuSource imu = run.imu(kStaticDuration);
  StaticReferenceSource reference = run.reference(kStaticDuration);
  const StateLayout layout(run.config.model);
  const Eigen::VectorXd prior_sigma = prior_covariance(layout, run.config).diagonal().cwiseSqrt();

  std::size_t records = 0;
  const CalibrationResult result = calibrate(run.config, imu, reference, [&](const HistoryRecord& h) {
    ++records;
    check_sigma(h.sigma, prior_sigma, layout, h.t);
  });
  // One record an hour, plus the first and the last.
  CHECK(records >= 48);
  REQUIRE(result.passes.size() == 1);
  const PassSummary& pass = result.passes.front();
  constexpr std::size_t kEpochs = static_cast<std::size_t>(kStaticDuration * kStaticFilterRateHz);
  CHECK(pass.velocity.updates + pass.velocity.rejected + 1 >= kEpochs);
  CHECK(result.t_end - result.t_start == Approx(kStaticDuration).margin(1.0));

  check_healthy_covariance(result.covariance);
  check_sigma(result.covariance.diagonal().cwiseSqrt(), prior_sigma, layout, result.t_end);

  INFO("NIS per dof: velocity " << pass.velocity.nis_mean << ", attitude " << pass.attitude.nis_mean
                                << "; rejected " << pass.velocity.rejected << " / " << pass.attitude.rejected);
  CHECK(pass.attitude.nis_mean > kAttitudeNisLow);
  CHECK(pass.attitude.nis_mean < kAttitudeNisHigh);
  CHECK(pass.velocity.nis_mean > 0.0);
  CHECK(pass.velocity.nis_mean < kVelocityNisHigh);

  // No estimate diverged where the run determines it: at one rest position only the total
  // sensor error at the rest input, e = compensate(estimate, measure(truth, x_b)) - x_b, is
  // observable (3 combinations per triad of bias, scale factor and installation); it must be
  // within 3 sigma of zero, sigma from the covariance through the compensation Jacobian, and
  // that sigma must have dropped far below the prior bias sigma (the run did estimate it: the
  // gyro's through the attitude drift against the reference, the accelerometer's through the
  // velocity and the tilt).
  // The other 9 combinations per triad are unobservable at rest and are NOT checked: over 48 h
  // the closed-loop EKF gains spurious information on them (the linearisation point wanders with
  // the noise-driven estimate; without noise it does not) and its accelerometer estimates end up
  // several sigma off along gravity (docs/trust.md, "Numerical health").
  check_observable_errors(run, result);
}

TEST_CASE("a huge jump in the data reinitialises the navigation states, a short spike is gated, never a diverged result",
          "[calibrator][trust][health]") {
  // One hour at rest; at half time the data are corrupted far beyond any sensor range. The outcome
  // each input must have follows from the filter's documented rule (calibrator.hpp): after
  // max_consecutive_rejections gated observations in a row the next would be forced through; if
  // its NIS per dof exceeds kMaxForcedNisPerDof (1e4) the navigation states are reinitialised from
  // the reference instead (CalibrationResult::navigation_resets) and the parameters keep what the
  // data before and after the jump say.
  // - A jump (one corrupted sample) stays in the integrated velocity or attitude for the rest of
  //   the run: every later observation is gated until the lock-out, with a residual of the whole
  //   jump against sigma of ~1e-4 m/s (zero velocity) or 2 arcsec (reference attitude): NIS per dof
  //   of ~(1000 m/s / 1e-4 m/s)^2 / 3, ~(1 rad / 2 arcsec)^2 / 3 and ~(600 arcsec / 2 arcsec)^2 / 3
  //   = 3e4, all above 1e4, so each must reinitialise, within the lock-out after the jump.
  // - A spike (a horizontal velocity of 1 m/s added at one sample and removed two samples later) is
  //   seen by exactly one filter epoch (1 Hz filter, 2 Hz data): that velocity observation is gated
  //   (1e4 sigma), the next ones see the rest again (the 1 m position offset and a transport rate of
  //   1.6e-7 rad/s for 1 s are far below the noise), nothing is forced or reset.
  // Either way the result must be written with every check of a healthy result passing.
  constexpr double kDuration = kHour;
  const StaticRun run;
  StaticReferenceSource reference = run.reference(kDuration);
  StaticImuSource imu = run.imu(kDuration);
  const std::size_t middle = static_cast<std::size_t>(kDuration * kStaticImuRateHz / 2);
  const double t_jump = static_cast<double>(middle) / kStaticImuRateHz;
  const StateLayout layout(run.config.model);
  const Eigen::VectorXd prior_sigma = prior_covariance(layout, run.config).diagonal().cwiseSqrt();
  // The lock-out: max_consecutive_rejections gated epochs, then the one that resets (+1 for the
  // epoch boundary).
  const double lockout = (run.config.gate.max_consecutive_rejections + 2) / run.config.filter_rate_hz;

  bool expect_reset = true;
  SECTION("a velocity jump of 1000 m/s") { imu.corrupt(middle, Vector3::Zero(), Vector3(1000.0, -500.0, 250.0)); }
  SECTION("an attitude jump of 1 rad") { imu.corrupt(middle, Vector3(1.0, 0.0, 0.0), Vector3::Zero()); }
  SECTION("an attitude jump of 10 arcmin") { imu.corrupt(middle, Vector3(0.0, 600.0 * kArcsec, 0.0), Vector3::Zero()); }
  SECTION("a velocity spike of 1 m/s east for two samples") {
    // n is East-North-Up: the east direction in body axes, so the spike has no vertical part.
    const Vector3 east_b = run.q_n_b.conjugate() * Vector3(1.0, 0.0, 0.0);
    imu.corrupt(middle, Vector3::Zero(), east_b);
    imu.corrupt(middle + 2, Vector3::Zero(), -east_b);
    expect_reset = false;
  }

  CalibrationResult result;
  std::string stopped;
  try {
    result = calibrate(run.config, imu, reference);
  } catch (const FilterDivergence& e) {
    stopped = e.what();
  }
  INFO("stopped: " << stopped);
  REQUIRE(stopped.empty());
  const PassSummary& pass = result.passes.back();
  INFO("rejected " << pass.velocity.rejected << " velocity / " << pass.attitude.rejected << " attitude updates");
  if (expect_reset) {
    REQUIRE(result.navigation_resets.size() == 1);
    const NavigationReset& reset = result.navigation_resets.front();
    CHECK(reset.pass == static_cast<int>(result.passes.size()));
    CHECK(reset.nis_per_dof > kMaxForcedNisPerDof);
    CHECK(reset.t > t_jump);
    CHECK(reset.t <= t_jump + lockout);
  } else {
    CHECK(result.navigation_resets.empty());
    CHECK(pass.velocity.rejected >= 1);
  }
  CHECK(pass.velocity.forced + pass.attitude.forced == 0);
  check_healthy_covariance(result.covariance);
  check_sigma(result.covariance.diagonal().tail(layout.parameter_size()).cwiseSqrt(),
              prior_sigma.tail(layout.parameter_size()), layout, result.t_end, NavIdx::size);
  check_observable_errors(run, result, kObservableSigmaFractionOneHour);
}
