#include "sinscal/simulator/navigation_budget.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include "sinscal/mechanization/static_error_model.hpp"
#include "sinscal/simulator/random.hpp"

namespace sinscal {

namespace {

using SensorErrorVector = Eigen::Matrix<double, 6, 1>;  // gyro error (3) [rad/s], accelerometer error (3) [m/s^2]

/// The augmented state (x, e) of the random-constant propagation.
struct AugmentedIdx {
  static constexpr int x = 0;
  static constexpr int e = StaticErrorIdx::size;
  static constexpr int size = StaticErrorIdx::size + 6;
};
using AugmentedMatrix = Eigen::Matrix<double, AugmentedIdx::size, AugmentedIdx::size>;

EarthTerms site_earth(const NavigationBudgetConfig& config) {
  return earth_terms(config.gravity, config.site, Vector3::Zero());
}

/// The true rate and specific force of the IMU at rest, level, body axes ENU (C_n_b = I).
struct RestInputs {
  Vector3 omega_ib_b;  // [rad/s]
  Vector3 f_ib_b;      // [m/s^2]
};
RestInputs rest_inputs(const EarthTerms& earth) { return {earth.omega_ie_n, -earth.g_n}; }

void check_config(const NavigationBudgetConfig& config) {
  if (!(config.duration >= 0.0) || !std::isfinite(config.duration)) {
    throw std::invalid_argument("navigation budget: the duration must be finite and non-negative");
  }
  if (!(config.output_interval > 0.0) || !std::isfinite(config.output_interval)) {
    throw std::invalid_argument("navigation budget: the output interval must be positive");
  }
  if (!(std::abs(config.site.latitude) < 0.5 * units::kPi)) {
    throw std::invalid_argument("navigation budget: the latitude must be inside (-90, 90) deg");
  }
}

void check_covariance(const ImuParamMatrix& covariance) {
  if (!covariance.allFinite()) throw std::invalid_argument("navigation budget: the covariance is not finite");
}

/// The output times: 0, interval, ..., and the end of the run if it is not a whole multiple.
std::vector<double> output_times(const NavigationBudgetConfig& config) {
  std::vector<double> times;
  const long long steps = static_cast<long long>(std::floor(config.duration / config.output_interval + 1e-9));
  for (long long k = 0; k <= steps; ++k) times.push_back(static_cast<double>(k) * config.output_interval);
  if (times.back() < config.duration * (1.0 - 1e-12)) times.push_back(config.duration);
  return times;
}

/// B = d u / d e of the static error model: its input vector for unit sensor errors (so the
/// budget uses the model's own sign convention).
Eigen::Matrix<double, StaticErrorIdx::size, 6> input_matrix(const StaticErrorSite& site) {
  Eigen::Matrix<double, StaticErrorIdx::size, 6> B;
  for (int j = 0; j < 6; ++j) {
    StaticErrorInputs inputs;
    if (j < 3) {
      inputs.gyro_error_n(j) = 1.0;
    } else {
      inputs.accel_error_n(j - 3) = 1.0;
    }
    B.col(j) = StaticErrorModel(site, inputs).u();
  }
  return B;
}

/// The figures of a covariance of the static error state.
NavigationSigma sigma_of(double t, const StaticErrorMatrix& P, const EarthTerms& earth) {
  using I = StaticErrorIdx;
  const double north_per_rad = earth.R_M_h;                // dN = (R_M + h) dL
  const double east_per_rad = earth.R_N_h * earth.cos_lat;  // dE = (R_N + h) cos L dlon
  NavigationSigma s;
  s.t = t;
  s.position_north = north_per_rad * std::sqrt(std::max(P(I::latitude, I::latitude), 0.0));
  s.position_east = east_per_rad * std::sqrt(std::max(P(I::longitude, I::longitude), 0.0));
  s.position = std::hypot(s.position_east, s.position_north);
  s.velocity_east = std::sqrt(std::max(P(I::dv + 0, I::dv + 0), 0.0));
  s.velocity_north = std::sqrt(std::max(P(I::dv + 1, I::dv + 1), 0.0));
  s.velocity = std::hypot(s.velocity_east, s.velocity_north);
  s.tilt_east = std::sqrt(std::max(P(I::phi + 0, I::phi + 0), 0.0));
  s.tilt_north = std::sqrt(std::max(P(I::phi + 1, I::phi + 1), 0.0));
  s.heading = std::sqrt(std::max(P(I::phi + 2, I::phi + 2), 0.0));
  return s;
}

}  // namespace

Eigen::Matrix<double, 6, ImuParamIdx::size> static_sensor_error_jacobian(const NavigationBudgetConfig& config,
                                                                         const ImuParameters& estimate) {
  const RestInputs rest = rest_inputs(site_earth(config));
  Eigen::Matrix<double, 6, ImuParamIdx::size> J = Eigen::Matrix<double, 6, ImuParamIdx::size>::Zero();
  // The sensor output the estimate explains as the truth; the Jacobian of compensate() there
  // (dt = 1: rates), triad_error_model.hpp.
  J.block<3, TriadParam::size>(0, ImuParamIdx::gyro) =
      compensation_jacobian(estimate.gyro, measure(estimate.gyro, rest.omega_ib_b), 1.0);
  J.block<3, TriadParam::size>(3, ImuParamIdx::accelerometer) =
      compensation_jacobian(estimate.accelerometer, measure(estimate.accelerometer, rest.f_ib_b), 1.0);
  return J;
}

std::vector<NavigationSigma> navigation_budget(const NavigationBudgetConfig& config, const ImuParameters& estimate,
                                               const ImuParamMatrix& covariance) {
  check_config(config);
  check_covariance(covariance);
  const EarthTerms earth = site_earth(config);
  const StaticErrorSite site = static_error_site(earth, config.site.latitude);
  const StaticErrorModel model(site, StaticErrorInputs{});

  AugmentedMatrix A = AugmentedMatrix::Zero();
  A.block<StaticErrorIdx::size, StaticErrorIdx::size>(AugmentedIdx::x, AugmentedIdx::x) = model.F();
  A.block<StaticErrorIdx::size, 6>(AugmentedIdx::x, AugmentedIdx::e) = input_matrix(site);

  const Eigen::Matrix<double, 6, ImuParamIdx::size> J_e_p = static_sensor_error_jacobian(config, estimate);
  const ImuParamMatrix P_p = 0.5 * (covariance + covariance.transpose());
  AugmentedMatrix P0 = AugmentedMatrix::Zero();
  P0.block<6, 6>(AugmentedIdx::e, AugmentedIdx::e) = J_e_p * P_p * J_e_p.transpose();

  std::vector<NavigationSigma> budget;
  for (const double t : output_times(config)) {
    const AugmentedMatrix A_t = A * t;
    const AugmentedMatrix Phi = A_t.exp();
    AugmentedMatrix P = Phi * P0 * Phi.transpose();
    P = 0.5 * (P + P.transpose());
    const StaticErrorMatrix P_x = P.block<StaticErrorIdx::size, StaticErrorIdx::size>(AugmentedIdx::x, AugmentedIdx::x);
    budget.push_back(sigma_of(t, P_x, earth));
  }
  return budget;
}

std::vector<NavigationSigma> navigation_budget_monte_carlo(const NavigationBudgetConfig& config,
                                                           const ImuParameters& estimate,
                                                           const ImuParamMatrix& covariance, int draws,
                                                           std::uint64_t seed) {
  check_config(config);
  check_covariance(covariance);
  if (draws < 2) throw std::invalid_argument("navigation budget: at least 2 Monte Carlo draws");
  const EarthTerms earth = site_earth(config);
  const StaticErrorSite site = static_error_site(earth, config.site.latitude);
  const RestInputs rest = rest_inputs(earth);
  const std::vector<double> times = output_times(config);

  // A square root S S^T = P of a positive semi-definite covariance: S = V sqrt(max(D, 0)) V^T.
  const Eigen::SelfAdjointEigenSolver<ImuParamMatrix> eigen(0.5 * (covariance + covariance.transpose()));
  const Eigen::Matrix<double, ImuParamIdx::size, 1> sqrt_d = eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const ImuParamMatrix S = eigen.eigenvectors() * sqrt_d.asDiagonal() * eigen.eigenvectors().transpose();

  // Sums of the squared errors per output time.
  std::vector<StaticErrorMatrix> second_moment(times.size(), StaticErrorMatrix::Zero());
  NormalSampler normal(seed);
  const TriadParamVector p_gyro = pack(estimate.gyro);
  const TriadParamVector p_accel = pack(estimate.accelerometer);
  for (int draw = 0; draw < draws; ++draw) {
    Eigen::Matrix<double, ImuParamIdx::size, 1> z;
    for (int i = 0; i < ImuParamIdx::size; ++i) z(i) = normal();
    const Eigen::Matrix<double, ImuParamIdx::size, 1> dp = S * z;
    // The true parameters of this draw: p = p_hat - dp; the sensor outputs them, the estimate compensates.
    const TriadErrors gyro_true = unpack(p_gyro - dp.segment<TriadParam::size>(ImuParamIdx::gyro));
    const TriadErrors accel_true = unpack(p_accel - dp.segment<TriadParam::size>(ImuParamIdx::accelerometer));
    StaticErrorInputs inputs;
    inputs.gyro_error_n = compensate(estimate.gyro, measure(gyro_true, rest.omega_ib_b)) - rest.omega_ib_b;
    inputs.accel_error_n = compensate(estimate.accelerometer, measure(accel_true, rest.f_ib_b)) - rest.f_ib_b;
    const StaticErrorModel model(site, inputs);
    std::size_t k = 0;
    integrate_static_errors(model, StaticErrorVector::Zero(), config.duration, config.output_interval,
                            [&](double, const StaticErrorVector& x) {
                              if (k < second_moment.size()) second_moment[k] += x * x.transpose();
                              ++k;
                            });
    if (k != times.size()) {
      throw std::logic_error("navigation budget: " + std::to_string(k) + " integrator outputs, expected " +
                             std::to_string(times.size()));
    }
  }
  std::vector<NavigationSigma> budget;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const StaticErrorMatrix P = second_moment[k] / static_cast<double>(draws);
    budget.push_back(sigma_of(times[k], P, earth));
  }
  return budget;
}

}  // namespace sinscal
