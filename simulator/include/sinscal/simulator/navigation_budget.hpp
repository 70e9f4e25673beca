// The navigation budget of a calibration (`sinscal navigate RESULT.json --budget`): what the
// remaining uncertainty of the estimated parameters does to free-inertial navigation.
//
// After compensating with the estimate p_hat, a parameter error dp = p_hat - p (the calibration's
// estimation error, dp ~ N(0, P) with P the result's covariance over the 24 SPEC parameters) leaves
// the sensor output error
//
//   e = x_b_hat - x_b = compensate(p_hat, x_meas) - compensate(p, x_meas) ~ J_comp_p(p_hat, x_meas) dp
//
// (triad_error_model.hpp compensation_jacobian), the same model for both triads. The IMU is at rest
// at the site, level, body axes East-North-Up (C_n_b = I, the experiment of navigate_experiment.hpp):
// x_b = omega_ie_n for the gyro, (0, 0, g) for the accelerometer. The static error model
// (static_error_model.hpp) x_dot = F x + B e, x(0) = 0 (true initial attitude, velocity and position),
// with e constant, is the augmented linear system z = (x, e), z_dot = A z, A = [[F, B], [0, 0]], so
//
//   P_z(t) = Phi(t) P_z(0) Phi(t)^T,   Phi(t) = exp(A t),   P_z(0) = blockdiag(0, J P J^T)
//
// (linear covariance propagation of a random constant; Maybeck 1979, Stochastic Models, Estimation
// and Control vol. 1, sect. 4.9; Gelb 1974, Applied Optimal Estimation, sect. 3.7; the matrix
// exponential by Pade approximation with scaling and squaring, Higham 2005, Eigen's MatrixFunctions).
//
// The Monte Carlo of the same quantity (navigation_budget_monte_carlo) is independent of both
// linearisations: it draws dp from P, forms the exact compensation error of each draw and integrates
// the static error model with Boost.Odeint.
//
// Reported 1-sigma figures are root-mean-square values of the horizontal errors:
// position sqrt(E[dE^2 + dN^2]) with dN = (R_M + h) dL, dE = (R_N + h) cos(L) dlon; velocity
// sqrt(E[dv_E^2 + dv_N^2]); heading sqrt(E[phi_U^2]) (heading = -yaw = phi_U to first order).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"
#include "sinscal/mechanization/turntable.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

/// The 24 SPEC parameters of an IMU: gyro (TriadParam order), then accelerometer.
struct ImuParamIdx {
  static constexpr int gyro = 0;
  static constexpr int accelerometer = TriadParam::size;
  static constexpr int size = 2 * TriadParam::size;
};
using ImuParamMatrix = Eigen::Matrix<double, ImuParamIdx::size, ImuParamIdx::size>;

struct NavigationBudgetConfig {
  Geodetic site{45.75 * units::kPi / 180.0, 0.0, 0.0};  // [rad, rad, m]
  GravityModel gravity;                                  // normal gravity or a surveyed value
  double duration = 48.0 * 3600.0;                       // [s]
  double output_interval = 60.0;                         // spacing of the series [s] (and the end)
};

/// 1-sigma (root-mean-square) navigation errors at one time, SI.
struct NavigationSigma {
  double t = 0.0;               // [s]
  double position_east = 0.0;   // [m]
  double position_north = 0.0;  // [m]
  double position = 0.0;        // horizontal, sqrt(east^2 + north^2) [m]
  double velocity_east = 0.0;   // [m/s]
  double velocity_north = 0.0;  // [m/s]
  double velocity = 0.0;        // horizontal [m/s]
  double tilt_east = 0.0;       // phi_E [rad]
  double tilt_north = 0.0;      // phi_N [rad]
  double heading = 0.0;         // phi_U [rad]
};

/// J_e_p: the compensated output errors at rest (gyro 3, accelerometer 3) with respect to the
/// 24 parameter errors, at the estimate (block diagonal: each triad its own compensation_jacobian).
Eigen::Matrix<double, 6, ImuParamIdx::size> static_sensor_error_jacobian(const NavigationBudgetConfig& config,
                                                                         const ImuParameters& estimate);

/// Linear covariance propagation. `covariance` is over the 24 parameters (symmetric, positive
/// semi-definite; zero rows for parameters not estimated). Times 0, output_interval, ..., duration.
/// Throws std::invalid_argument for a bad configuration or a covariance that is not finite.
std::vector<NavigationSigma> navigation_budget(const NavigationBudgetConfig& config, const ImuParameters& estimate,
                                               const ImuParamMatrix& covariance);

/// Monte Carlo of the same figures: `draws` parameter errors from N(0, covariance) (a symmetric
/// square root by eigendecomposition, NormalSampler with `seed`), each one's exact compensation
/// error, the static error model integrated with Boost.Odeint; root-mean-square over the draws.
std::vector<NavigationSigma> navigation_budget_monte_carlo(const NavigationBudgetConfig& config,
                                                           const ImuParameters& estimate,
                                                           const ImuParamMatrix& covariance, int draws,
                                                           std::uint64_t seed);

/// Along a trajectory (`navigate RESULT.json --budget --trajectory SEQ.json`): the body follows the
/// turntable sequence's exact kinematics (turntable.hpp: at the table centre, at the sequence's
/// site, Earth-fixed), then rests in its final attitude up to config.duration. The sensor errors
/// in n are then time-varying, u(t) = blockdiag(C_n_b(t), C_n_b(t)) J_e_p(t) dp with J_e_p(t) the
/// compensation Jacobians at the trajectory's omega_ib_b(t), f_ib_b(t); the navigation error is
/// x(t) = M(t) dp with the sensitivity M' = F M + B blockdiag(C_n_b, C_n_b) J_e_p(t), M(0) = 0, and
/// P_x(t) = M(t) P M(t)^T (the random-constant propagation above, Maybeck 1979 sect. 4.9, with a
/// time-varying input matrix). Over an interval where the input is constant (a dwell, the rest after
/// the trajectory) one exact step exp([[F, B], [0, 0]] h) (Van Loan 1978, IEEE TAC 23(3)); while the
/// table turns, steps of at most kTrajectoryRotationStep with the input at mid-step (midpoint rule,
/// error O(h^2)). The site of the trajectory replaces config.site and config.gravity.
inline constexpr double kTrajectoryRotationStep = 0.01;  // [s]

std::vector<NavigationSigma> navigation_budget_along(const NavigationBudgetConfig& config,
                                                     const TurntableTrajectory& trajectory,
                                                     const ImuParameters& estimate, const ImuParamMatrix& covariance);

/// Monte Carlo of navigation_budget_along: `draws` parameter errors as in navigation_budget_monte_carlo,
/// each draw's exact compensation error along the trajectory rotated into n with the exact C_n_b(t),
/// the static error model x' = F x + u(t) integrated with Boost.Odeint's controlled Runge-Kutta-
/// Dormand-Prince 5(4) between the kinks of the input (segment ends, ramp ends, output times).
std::vector<NavigationSigma> navigation_budget_along_monte_carlo(const NavigationBudgetConfig& config,
                                                                 const TurntableTrajectory& trajectory,
                                                                 const ImuParameters& estimate,
                                                                 const ImuParamMatrix& covariance, int draws,
                                                                 std::uint64_t seed);

/// The budget's error model is linear in the attitude error (Titterton & Weston 2004 section 12.3):
/// the products of attitude errors it drops are phi times the terms it keeps, 1.7 % at 1 deg.
inline constexpr double kSmallAngleBudgetLimit = 1.0 * units::kPi / 180.0;  // [rad]

/// The first time of `budget` at which an attitude sigma (tilt or heading) exceeds `limit`: from then
/// on the figures are an order of magnitude only. Empty if it never does.
std::optional<double> small_angle_range_end(const std::vector<NavigationSigma>& budget,
                                            double limit = kSmallAngleBudgetLimit);

}  // namespace sinscal
