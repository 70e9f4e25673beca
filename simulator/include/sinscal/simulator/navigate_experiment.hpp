// The navigation experiment of the simplified installation models (`sinscal navigate`).
//
// For each model of docs/formats.md section 3 the residual installation error is the only error of an otherwise
// perfect IMU. A triad compensated with dC_model while its true installation matrix is dC outputs
//
//   x_b_hat = (I + dC_model) (I + dC)^-1 x_b = (I + E) x_b,   E = (dC_model - dC) (I + dC)^-1
//
// (docs/formats.md section 2 with k = 0, bias = 0), i.e. an error E x_b ~ -(dC - dC_model) x_b. E is exactly zero
// for `full`. The IMU is at rest at the site, level, body axes along East-North-Up (C_n_b = I), so
//   omega_ib_b = omega_ie_n,   f_ib_b = -g_n = (0, 0, g).
// Static navigation from the true initial attitude, zero velocity and the true position, height
// held (fixed-height vertical channel), computed two independent ways:
//   (1) nonlinear: sinscal::Strapdown at `rate_hz` fed with the corrupted ideal increments
//       (1 + E) x_b dt, exact for a body at rest;
//   (2) linear: the static error model (static_error_model.hpp) driven by eps_n = E_g omega_ie_n,
//       nabla_n = E_a f_n, integrated with Boost.Odeint.
//
// Reported errors are estimate minus truth. Euler angles of C_n_b = R_z(yaw) R_x(pitch) R_y(roll)
// (ENU navigation frame, right-forward-up body; yaw positive counter-clockwise about Up, i.e.
// heading = -yaw). For the level, ENU-aligned truth the linear model's Euler errors are -phi:
// pitch = -phi_E, roll = -phi_N, yaw = -phi_U.
#pragma once

#include <array>
#include <vector>

#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

struct NavigateConfig {
  Geodetic site{45.75 * units::kPi / 180.0, 0.0, 0.0};  // [rad, rad, m]: 45.75 deg N, h = 0
  double duration = 48.0 * 3600.0;                       // [s], rounded to whole samples of the mechanization
  double rate_hz = 100.0;                                // nonlinear mechanization rate [Hz]
  double evaluation_interval = 1.0;                      // errors (and peaks) evaluated every [s]
  double series_interval = 60.0;                         // time-series spacing [s], a multiple of the above
  GravityModel gravity;                                  // normal gravity or a surveyed value
};

/// Navigation errors at one time, estimate minus truth (SI).
struct NavigationErrors {
  double t = 0.0;          // [s]
  double pitch = 0.0;      // [rad]
  double roll = 0.0;       // [rad]
  double yaw = 0.0;        // [rad]
  double v_east = 0.0;     // [m/s]
  double v_north = 0.0;    // [m/s]
  double latitude = 0.0;   // [rad]
  double longitude = 0.0;  // [rad]
  double position = 0.0;   // horizontal position error [m] (always >= 0)
};

/// The figures of a run in a fixed order (for tables and comparisons).
enum class NavigationFigure { pitch, roll, yaw, v_east, v_north, latitude, longitude, position };
inline constexpr std::array<NavigationFigure, 8> kNavigationFigures = {
    NavigationFigure::pitch,   NavigationFigure::roll,     NavigationFigure::yaw,       NavigationFigure::v_east,
    NavigationFigure::v_north, NavigationFigure::latitude, NavigationFigure::longitude, NavigationFigure::position};
double figure_value(const NavigationErrors& errors, NavigationFigure figure);

/// One run: the largest absolute value of each figure, and the time series.
struct NavigationRun {
  NavigationErrors peak;                 // |.| maxima over the evaluation grid (peak.t = duration)
  std::vector<NavigationErrors> series;  // t = 0, series_interval, ..., and the end of the run
};

/// The sensor errors of the experiment: x_hat = (I + E) x for each triad.
struct CompensationErrors {
  Matrix3 gyro = Matrix3::Zero();           // E_g [-]
  Matrix3 accelerometer = Matrix3::Zero();  // E_a [-]
};

/// E = (I + dC_model)(I + dC)^-1 - I = (dC_model - dC)(I + dC)^-1 (exactly zero when equal).
Matrix3 compensation_error_matrix(const Matrix3& dC, const Matrix3& dC_model);

/// E of both triads when compensating with `model` (dC_model from installation_model_matrix).
CompensationErrors compensation_errors(const Matrix3& dC_gyro, const Matrix3& dC_accelerometer,
                                       InstallationModel model);

/// (1) Nonlinear mechanization. Throws std::invalid_argument for a bad configuration.
NavigationRun navigate_nonlinear(const NavigateConfig& config, const CompensationErrors& errors);

/// (2) Linearised static error model with Odeint, on the same evaluation grid.
NavigationRun navigate_linear(const NavigateConfig& config, const CompensationErrors& errors);

/// Both runs of one model.
struct NavigateModelResult {
  InstallationModel model = InstallationModel::full;
  CompensationErrors errors;
  NavigationRun nonlinear;
  NavigationRun linear;
};

/// The whole experiment: the three models of kInstallationModels, both ways.
std::vector<NavigateModelResult> run_navigate_experiment(const NavigateConfig& config, const Matrix3& dC_gyro,
                                                         const Matrix3& dC_accelerometer);

/// |a - b| / max(|a|, |b|), or 0 if both are below `floor` (numerically zero figures).
double relative_difference(double a, double b, double floor);

}  // namespace sinscal
