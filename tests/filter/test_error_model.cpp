// The linearised error model (error_dynamics + TransitionAccumulator) against the nonlinear
// strapdown mechanization: two solutions, one compensated with the true parameters and started
// at the true state, one with perturbed parameters and initial state. Their difference after a
// rotation must equal Phi * dx0 to first order (the discretisation errors of the mechanization
// are common to both and cancel).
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

// A stationary IMU turning about a body axis: C_n_b(t) = C0 exp(theta(t) [u x]).
struct RotationScenario {
  Matrix3 C0;
  Vector3 u_b;
  double rate;      // [rad/s]
  double t_rotate;  // rotation lasts [0, t_rotate], then dwell
  EarthTerms earth;

  double theta(double t) const { return rate * std::min(t, t_rotate); }
  Matrix3 C_n_b(double t) const { return C0 * exp_so3(theta(t) * u_b); }
  Vector3 omega_ib_b(double t) const {
    const Vector3 omega_nb_b = (t < t_rotate ? rate : 0.0) * u_b;
    return omega_nb_b + C_n_b(t).transpose() * earth.omega_ie_n;
  }
  Vector3 f_ib_b(double t) const { return C_n_b(t).transpose() * (-earth.g_n); }
};

// Increments by Simpson's rule: accuracy is irrelevant here, both solutions use the same data.
void increments(const RotationScenario& s, double t0, double dt, Vector3& dtheta, Vector3& dv) {
  dtheta = (s.omega_ib_b(t0) + 4.0 * s.omega_ib_b(t0 + dt / 2) + s.omega_ib_b(t0 + dt)) * dt / 6.0;
  dv = (s.f_ib_b(t0) + 4.0 * s.f_ib_b(t0 + dt / 2) + s.f_ib_b(t0 + dt)) * dt / 6.0;
}

TriadErrors random_triad(std::mt19937_64& rng, double bias, double scale, double installation) {
  std::normal_distribution<double> n(0.0, 1.0);
  TriadErrors e;
  e.bias = Vector3(n(rng), n(rng), n(rng)) * bias;
  e.scale_factor_error = Vector3(n(rng), n(rng), n(rng)) * scale;
  for (const auto& [i, j] : kInstallationEntries) e.installation(i, j) = n(rng) * installation;
  return e;
}
}  // namespace

TEST_CASE("transition matrix matches the nonlinear mechanization through a rotation", "[error_model]") {
  const InstallationModel model = GENERATE(InstallationModel::full, InstallationModel::lower_triangular,
                                           InstallationModel::misalignment);
  const StateLayout layout(model);
  const Geodetic site{45.75 * kDeg, 126.63 * kDeg, 150.0};
  RotationScenario scenario;
  scenario.C0 = exp_so3(Vector3(0.3, -0.2, 1.1));
  scenario.u_b = Vector3(1.0, 0.0, 0.0);
  scenario.rate = 10.0 * kDeg;
  scenario.t_rotate = 9.0;
  scenario.earth = earth_terms(GravityModel{}, site, Vector3::Zero());

  std::mt19937_64 rng(2024);
  // True errors of a tactical-grade IMU; the estimate differs by a small dx (linear regime).
  const TriadErrors gyro_true = random_triad(rng, 1.0 * kDeg / 3600, 1e-3, 1e-3);
  const TriadErrors accel_true = random_triad(rng, 1e-2, 1e-3, 1e-3);
  std::normal_distribution<double> n(0.0, 1.0);
  // Perturbation in state coordinates, sized so second-order terms stay ~1e-6 of first order.
  constexpr double kPerturbation = 1e-6;
  Eigen::VectorXd dx0(layout.size());
  for (int i = 0; i < layout.size(); ++i) dx0(i) = n(rng) * kPerturbation;
  dx0.segment<3>(NavIdx::dv) *= 1e-1;  // [m/s]
  const auto perturbed = [&](const TriadErrors& truth, const TriadStateBlock& block) {
    TriadParamVector p = pack(truth);
    p += block.J_param_state * dx0.segment(block.offset, block.size);
    return unpack(p);
  };
  const TriadErrors gyro_est = perturbed(gyro_true, layout.gyro());
  const TriadErrors accel_est = perturbed(accel_true, layout.accelerometer());

  StrapdownConfig config;
  config.position_mode = PositionMode::fixed;
  NavState truth0;
  truth0.q_n_b = Quaternion(scenario.C0);
  truth0.position = site;
  NavState est0 = truth0;
  // C_est = (I - [phi x]) C_true = exp(-phi) C_true to first order.
  est0.q_n_b = Quaternion(exp_so3(-dx0.segment<3>(NavIdx::att)) * scenario.C0);
  est0.v_n = dx0.segment<3>(NavIdx::dv);
  Strapdown sd_true(config, truth0);
  Strapdown sd_est(config, est0);
  TransitionAccumulator transition(layout.parameter_size());

  const double dt = 0.01;
  const int steps = 1200;  // 9 s rotation + 3 s dwell
  for (int k = 0; k < steps; ++k) {
    const double t0 = k * dt;
    Vector3 dtheta_true;
    Vector3 dv_true;
    increments(scenario, t0, dt, dtheta_true, dv_true);
    const Vector3 dtheta_meas = measure_increment(gyro_true, dtheta_true, dt);
    const Vector3 dv_meas = measure_increment(accel_true, dv_true, dt);
    const Matrix3 C_prev = sd_est.state().q_n_b.toRotationMatrix();
    const Vector3 dtheta_est = compensate_increment(gyro_est, dtheta_meas, dt);
    sd_true.step(compensate_increment(gyro_true, dtheta_meas, dt), compensate_increment(accel_true, dv_meas, dt), dt);
    sd_est.step(dtheta_est, compensate_increment(accel_est, dv_meas, dt), dt);
    ErrorModelPoint point;
    point.C_n_b = C_prev * exp_so3(0.5 * dtheta_est);
    point.f_ib_n = sd_est.f_ib_n();
    point.v_n = sd_est.state().v_n;
    point.earth = sd_est.earth();
    point.dtheta_meas = dtheta_meas;
    point.dv_meas = dv_meas;
    point.dt = dt;
    transition.add_step(error_dynamics(layout, point, gyro_est, accel_est), dt);
  }
  const Matrix3 C_true = sd_true.state().q_n_b.toRotationMatrix();
  const Matrix3 C_est = sd_est.state().q_n_b.toRotationMatrix();
  const Vector3 phi_nonlinear = log_so3(C_true * C_est.transpose());
  const Vector3 dv_nonlinear = sd_est.state().v_n - sd_true.state().v_n;
  const Vector6 nav_linear =
      transition.A() * dx0.head<6>() + transition.B() * dx0.tail(layout.parameter_size());
  INFO("model " << io::installation_model_name(model));
  INFO("phi nonlinear " << phi_nonlinear.transpose() << " linear " << nav_linear.head<3>().transpose());
  INFO("dv  nonlinear " << dv_nonlinear.transpose() << " linear " << nav_linear.tail<3>().transpose());
  // The errors grow to ~1e-5 rad / ~1e-4 m/s; first-order agreement to 1e-3 relative leaves room
  // for the second-order terms (~dx^2/dx = 1e-6) and the step-midpoint approximation of F (the
  // attitude turns 1.7e-3 rad per step; its O(dt^2) effect accumulates to ~1e-4 relative).
  constexpr double kRelativeTolerance = 1e-3;
  CHECK((phi_nonlinear - nav_linear.head<3>()).norm() < kRelativeTolerance * phi_nonlinear.norm());
  CHECK((dv_nonlinear - nav_linear.tail<3>()).norm() < kRelativeTolerance * dv_nonlinear.norm());
}

TEST_CASE("misalignment layout maps eta to an antisymmetric dC", "[error_model]") {
  const StateLayout layout(InstallationModel::misalignment);
  Eigen::VectorXd eta(layout.gyro().size);
  eta << 0, 0, 0, 0, 0, 0, 1e-4, 2e-4, 3e-4;
  const TriadErrors e = unpack(layout.gyro().J_param_state * eta);
  CHECK((e.installation - skew(Vector3(1e-4, 2e-4, 3e-4))).norm() < 1e-20);
  CHECK(layout.size() == 24);
  CHECK(StateLayout(InstallationModel::full).size() == 30);
  CHECK(StateLayout(InstallationModel::lower_triangular).size() == 24);
  CHECK(StateLayout(InstallationModel::full).names()[6 + 6] == "gyro.installation[0][1]");
  CHECK(StateLayout(InstallationModel::full).names()[29] == "accelerometer.installation[2][1]");
}

TEST_CASE("the rotated compensation Jacobian equals factor C_n_b J, isotropic noise does not depend on C_n_b",
          "[error_model]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  // Products and sums of O(1) terms in a different order: round-off of a few ulp.
  constexpr double kRoundOff = 1e-14;
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix3 C_n_b = exp_so3(Vector3(g(rng), g(rng), g(rng)));
    const TriadErrors e = random_triad(rng, 1e-3, 1e-3, 1e-3);
    const Vector3 dx(g(rng), g(rng), g(rng));
    const double dt = 0.01;
    const double factor = -1.0 / dt;
    const TriadJacobian expected = factor * (C_n_b * compensation_jacobian(e, dx, dt));
    const TriadJacobian rotated = rotated_compensation_jacobian(C_n_b, e, dx, dt, factor);
    CHECK((rotated - expected).cwiseAbs().maxCoeff() < kRoundOff * expected.cwiseAbs().maxCoeff());

    NavProcessNoise isotropic;
    isotropic.gyro_arw = Vector3::Constant(2e-6);
    isotropic.accel_vrw = Vector3::Constant(5e-5);
    CHECK(is_isotropic(isotropic));
    const Matrix6 Q_rotated = nav_process_noise(C_n_b, isotropic);
    const Matrix6 Q_body = nav_process_noise(Matrix3::Identity(), isotropic);
    CHECK((Q_rotated - Q_body).cwiseAbs().maxCoeff() < kRoundOff * Q_body.cwiseAbs().maxCoeff());
    NavProcessNoise anisotropic = isotropic;
    anisotropic.accel_vrw.z() *= 2.0;
    CHECK_FALSE(is_isotropic(anisotropic));
  }
}
