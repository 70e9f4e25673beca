// TransitionAccumulator (moments of F_np over an interval, F_nn constant but for its
// specific-force block) against the step-by-step second-order product it replaces
// (StepwiseTransitionAccumulator, the reference), and both against the exact exponential of a
// constant F.
#include <catch2/catch.hpp>
#include <random>

#include "sinscal/io/option_names.hpp"
#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/strapdown.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kPi;
using sinscal::units::kDeg;

// exp(F T) of the full (6 + n) x (6 + n) F = [[F_nn, F_np], [0, 0]] by scaling and squaring of a
// Taylor series to order 20 (truncation below 1e-30 after scaling |F T| below 1/8).
Eigen::MatrixXd exact_transition(const ErrorDynamics& F, double T) {
  const Eigen::Index np = F.F_np.cols();
  const Eigen::Index n = NavIdx::size + np;
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, n);
  X.topLeftCorner(6, 6) = F.F_nn * T;
  X.topRightCorner(6, np) = F.F_np * T;
  int squarings = 0;
  while (X.lpNorm<Eigen::Infinity>() * static_cast<double>(n) > 0.125) {
    X *= 0.5;
    ++squarings;
  }
  Eigen::MatrixXd E = Eigen::MatrixXd::Identity(n, n);
  for (int k = 20; k >= 1; --k) {
    E = Eigen::MatrixXd::Identity(n, n) + (X / static_cast<double>(k)) * E;
  }
  for (int s = 0; s < squarings; ++s) E = E * E;
  return E;
}

// Largest |difference| of each column of B relative to that column's largest entry (the columns
// of B differ by orders of magnitude: biases, scale factors, installation entries).
double worst_column_error(const NavParamMatrix& B, const NavParamMatrix& B_ref) {
  double worst = 0.0;
  for (Eigen::Index c = 0; c < B.cols(); ++c) {
    const double scale = B_ref.col(c).cwiseAbs().maxCoeff();
    if (scale == 0.0) {
      worst = std::max(worst, B.col(c).cwiseAbs().maxCoeff());
      continue;
    }
    worst = std::max(worst, (B.col(c) - B_ref.col(c)).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

// Largest |difference| of A - I relative to the largest entry of A - I (the g T block).
double relative_error_A(const Matrix6& A, const Matrix6& A_ref) {
  const double scale = (A_ref - Matrix6::Identity()).cwiseAbs().maxCoeff();
  return (A - A_ref).cwiseAbs().maxCoeff() / scale;
}

TriadErrors random_triad(std::mt19937_64& rng, double bias, double scale, double installation) {
  std::normal_distribution<double> g(0.0, 1.0);
  TriadErrors e;
  e.bias = Vector3(g(rng), g(rng), g(rng)) * bias;
  e.scale_factor_error = Vector3(g(rng), g(rng), g(rng)) * scale;
  for (const auto& [i, j] : kInstallationEntries) e.installation(i, j) = g(rng) * installation;
  return e;
}

// Turntable: dwell, 90 deg about body y at 10 deg/s, dwell, 90 deg about body x at 30 deg/s,
// dwell (C_n_b(t) = C0 exp(theta_1 e_y) exp(theta_2 e_x)); IMU at the rotation centre.
struct TableScenario {
  Matrix3 C0 = exp_so3(Vector3(0.3, -0.2, 1.1));
  EarthTerms earth;

  static double ramp(double t, double t0, double rate, double angle) {
    return rate * std::clamp(t - t0, 0.0, angle / rate);
  }
  double theta1(double t) const { return ramp(t, 2.0, 10.0 * kDeg, 90.0 * kDeg); }
  double theta2(double t) const { return ramp(t, 13.0, 30.0 * kDeg, 90.0 * kDeg); }
  Matrix3 C_n_b(double t) const {
    return C0 * exp_so3(theta1(t) * Vector3::UnitY()) * exp_so3(theta2(t) * Vector3::UnitX());
  }
  Vector3 omega_ib_b(double t) const {
    const double rate1 = (t > 2.0 && t < 11.0) ? 10.0 * kDeg : 0.0;
    const double rate2 = (t > 13.0 && t < 16.0) ? 30.0 * kDeg : 0.0;
    const Matrix3 C_2 = exp_so3(theta2(t) * Vector3::UnitX());
    const Vector3 omega_nb_b = C_2.transpose() * (rate1 * Vector3::UnitY()) + rate2 * Vector3::UnitX();
    return omega_nb_b + C_n_b(t).transpose() * earth.omega_ie_n;
  }
  Vector3 f_ib_b(double t) const { return C_n_b(t).transpose() * (-earth.g_n); }
};
}  // namespace

TEST_CASE("moments transition equals the step-by-step product through rotations and dwells",
          "[error_model][transition]") {
  const InstallationModel model = GENERATE(InstallationModel::full, InstallationModel::lower_triangular,
                                           InstallationModel::misalignment);
  // Filter intervals of 10 samples (the calibrator's 10 Hz) and of 100 samples (1 Hz: four
  // segments of at most 0.25 s each).
  const int interval_steps = GENERATE(10, 100);
  const StateLayout layout(model);
  const int np = layout.parameter_size();
  const Geodetic site{45.75 * kDeg, 126.63 * kDeg, 150.0};
  TableScenario scenario;
  scenario.earth = earth_terms(GravityModel{}, site, Vector3::Zero());

  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  // A tactical-grade IMU with an estimate far from the truth (the first pass of a calibration)
  // and white noise of 100 ug/sqrt(Hz) and 0.1 deg/sqrt(h): the specific force seen by the
  // error model varies by ~1e-2 m/s^2 from sample to sample.
  const TriadErrors gyro_true = random_triad(rng, 1.0 * kDeg / 3600, 1e-3, 1e-3);
  const TriadErrors accel_true = random_triad(rng, 1e-2, 1e-3, 1e-3);
  const TriadErrors gyro_est;
  const TriadErrors accel_est;
  const double dt = 0.01;
  const double accel_noise = 100.0 * 9.80665e-6 * std::sqrt(dt);  // [m/s] per increment
  const double gyro_noise = 0.1 * kDeg / 60.0 * std::sqrt(dt);     // [rad] per increment

  StrapdownConfig config;
  config.position_mode = PositionMode::fixed;
  NavState nav0;
  nav0.q_n_b = Quaternion(scenario.C0);
  nav0.position = site;
  Strapdown strapdown(config, nav0);
  TransitionAccumulator moments(np);
  StepwiseTransitionAccumulator stepwise(np);

  double worst_A = 0.0;
  double worst_B = 0.0;
  const int steps = 1800;  // 2 s dwell, 9 s turn, 2 s dwell, 3 s turn, 2 s dwell
  for (int k = 0; k < steps; ++k) {
    const double t0 = k * dt;
    // Simpson's rule increments plus noise (the accuracy of the data is irrelevant here).
    Vector3 dtheta = (scenario.omega_ib_b(t0) + 4.0 * scenario.omega_ib_b(t0 + dt / 2) + scenario.omega_ib_b(t0 + dt)) * dt / 6.0;
    Vector3 dv = (scenario.f_ib_b(t0) + 4.0 * scenario.f_ib_b(t0 + dt / 2) + scenario.f_ib_b(t0 + dt)) * dt / 6.0;
    dtheta = measure_increment(gyro_true, dtheta, dt) + gyro_noise * Vector3(g(rng), g(rng), g(rng));
    dv = measure_increment(accel_true, dv, dt) + accel_noise * Vector3(g(rng), g(rng), g(rng));
    const Matrix3 C_prev = strapdown.state().q_n_b.toRotationMatrix();
    const Vector3 dtheta_b = compensate_increment(gyro_est, dtheta, dt);
    strapdown.step(dtheta_b, compensate_increment(accel_est, dv, dt), dt);
    ErrorModelPoint point;
    point.C_n_b = C_prev * exp_so3(0.5 * dtheta_b);
    point.f_ib_n = strapdown.f_ib_n();
    point.v_n = strapdown.state().v_n;
    point.earth = strapdown.earth();
    point.dtheta_meas = dtheta;
    point.dv_meas = dv;
    point.dt = dt;
    const ErrorDynamics F = error_dynamics(layout, point, gyro_est, accel_est);
    moments.add_step(F, dt);
    stepwise.add_step(F, dt);
    if ((k + 1) % interval_steps == 0) {
      CHECK(moments.elapsed() == Approx(stepwise.elapsed()).epsilon(1e-15));
      worst_A = std::max(worst_A, relative_error_A(moments.A(), stepwise.A()));
      worst_B = std::max(worst_B, worst_column_error(moments.B(), stepwise.B()));
      moments.reset();
      stepwise.reset();
    }
  }
  INFO("model " << io::installation_model_name(model) << ", " << interval_steps << " steps per interval");
  INFO("worst relative difference: A " << worst_A << ", B " << worst_B);
  // Both are second-order schemes of the same data (F at the step midpoints) and differ by their
  // truncation: the step-by-step product errs by ~2.6e-8 relative against exp(F T) for a
  // constant F (next test), the moments by ~6e-9 (midpoint rule in the second-order term); the
  // mean F_nn in the second-order terms adds |df| |omega_ie| T^2 / 2 ~ 4e-9 at 0.25 s with the
  // ~1e-2 m/s^2 sample-to-sample variation of the specific force here.
  constexpr double kSchemeTolerance = 1e-7;
  CHECK(worst_A < kSchemeTolerance);
  CHECK(worst_B < kSchemeTolerance);
}

TEST_CASE("moments transition of a constant F equals exp(F T), a varying F falls back to segments",
          "[error_model][transition]") {
  const StateLayout layout(InstallationModel::full);
  const int np = layout.parameter_size();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  // A turntable-like F: Earth rate, transport terms, g in the specific-force block, O(1) F_np.
  const EarthTerms earth = earth_terms(GravityModel{}, Geodetic{0.8, 2.2, 150.0}, Vector3::Zero());
  ErrorModelPoint point;
  point.C_n_b = exp_so3(Vector3(0.4, 0.1, -0.7));
  point.f_ib_n = -earth.g_n;
  point.earth = earth;
  point.dt = 0.01;
  point.dtheta_meas = point.C_n_b.transpose() * earth.omega_ie_n * point.dt;
  point.dv_meas = point.C_n_b.transpose() * earth.g_n * (-point.dt);
  const ErrorDynamics F = error_dynamics(layout, point, TriadErrors{}, TriadErrors{});

  SECTION("constant F over one filter interval") {
    const int steps = 10;
    TransitionAccumulator moments(np);
    StepwiseTransitionAccumulator stepwise(np);
    for (int k = 0; k < steps; ++k) {
      moments.add_step(F, point.dt);
      stepwise.add_step(F, point.dt);
    }
    const Eigen::MatrixXd Phi = exact_transition(F, steps * point.dt);
    const Matrix6 A_exact = Phi.topLeftCorner(6, 6);
    const NavParamMatrix B_exact = Phi.topRightCorner(6, np);
    // The moments integrate exp(F_nn tau) F_np by the midpoint rule in time: the (F_nn tau)^2 / 2
    // term (|f| |omega_ie| T / 3 ~ 2.4e-6 of the g-coupled entries) is off by dt^2 / (4 T^2)
    // = 2.5e-3 of itself, 6e-9 relative; the first omitted power is ~1e-12 relative.
    constexpr double kMomentsTruncation = 2e-8;
    CHECK(relative_error_A(moments.A(), A_exact) < kMomentsTruncation);
    CHECK(worst_column_error(moments.B(), B_exact) < kMomentsTruncation);
    // The step-by-step product errs by (F dt)^3 / 6 per step and by I + F dt / 2 against
    // exp(F dt / 2) in B_k: four times the midpoint-rule error above, ~2.6e-8.
    constexpr double kStepwiseTruncation = 1e-7;
    CHECK(relative_error_A(stepwise.A(), A_exact) < kStepwiseTruncation);
    CHECK(worst_column_error(stepwise.B(), B_exact) < kStepwiseTruncation);
  }

  SECTION("a velocity that changes every step (a moving vehicle): one segment per step") {
    TransitionAccumulator moments(np);
    StepwiseTransitionAccumulator stepwise(np);
    for (int k = 0; k < 100; ++k) {
      ErrorModelPoint p = point;
      p.v_n = Vector3(10.0 + 0.1 * k, -3.0, 0.05 * g(rng));
      p.earth = earth_terms(GravityModel{}, Geodetic{0.8, 2.2, 150.0}, p.v_n);
      p.f_ib_n = -earth.g_n + Vector3(0.3 * g(rng), 0.3 * g(rng), 0.3 * g(rng));
      const ErrorDynamics F_k = error_dynamics(layout, p, TriadErrors{}, TriadErrors{});
      moments.add_step(F_k, p.dt);
      stepwise.add_step(F_k, p.dt);
    }
    // Per step both are second-order steps: they differ by F_nn^2 dt^2 / 8 in B_k (the midpoint
    // exp(F dt / 2) against I + F dt / 2): |f| |omega| dt^2 / 8 relative, ~1e-9.
    constexpr double kPerStepSchemes = 1e-7;
    CHECK(relative_error_A(moments.A(), stepwise.A()) < kPerStepSchemes);
    CHECK(worst_column_error(moments.B(), stepwise.B()) < kPerStepSchemes);
  }

  SECTION("A and B may be read mid-interval and accumulation continues") {
    TransitionAccumulator split(np);
    TransitionAccumulator whole(np);
    for (int k = 0; k < 10; ++k) {
      split.add_step(F, point.dt);
      whole.add_step(F, point.dt);
      if (k == 4) (void)split.A();  // closes the first segment
    }
    // Two segments of 5 steps and one of 10 of the same constant F: both exp(F T) up to the
    // midpoint-rule error of the moments (6e-9 relative, see above).
    constexpr double kSegmentsAgree = 2e-8;
    CHECK(relative_error_A(split.A(), whole.A()) < kSegmentsAgree);
    CHECK(worst_column_error(split.B(), whole.B()) < kSegmentsAgree);
  }
}
