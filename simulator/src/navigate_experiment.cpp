#include "sinscal/simulator/navigate_experiment.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sinscal/mechanization/static_error_model.hpp"
#include "sinscal/mechanization/strapdown.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

namespace {

using units::kPi;
// A ratio of intervals closer than this to a whole number counts as whole (decimal inputs).
constexpr double kWholeTolerance = 1e-9;

/// The sample grid of a run, validated.
struct RunGrid {
  double dt = 0.0;                       // mechanization step [s]
  long long steps = 0;                   // samples of the run
  long long steps_per_evaluation = 0;    // samples between two error evaluations
  long long evaluations_per_series = 0;  // evaluations between two series rows
  double duration = 0.0;                 // steps * dt [s]
  double evaluation_interval = 0.0;      // steps_per_evaluation * dt [s]
};

long long whole_ratio(double numerator, double denominator, const char* what) {
  const double ratio = numerator / denominator;
  const double rounded = std::round(ratio);
  if (!std::isfinite(ratio) || rounded < 1.0 || std::abs(ratio - rounded) > kWholeTolerance * std::max(1.0, ratio)) {
    throw std::invalid_argument(std::string("navigate: ") + what);
  }
  return static_cast<long long>(rounded);
}

RunGrid make_grid(const NavigateConfig& config) {
  if (!(config.rate_hz > 0.0) || !std::isfinite(config.rate_hz)) {
    throw std::invalid_argument("navigate: rate_hz must be positive");
  }
  if (!(config.duration > 0.0) || !std::isfinite(config.duration)) {
    throw std::invalid_argument("navigate: duration must be positive");
  }
  if (!(config.evaluation_interval > 0.0) || !(config.series_interval > 0.0)) {
    throw std::invalid_argument("navigate: evaluation and series intervals must be positive");
  }
  if (!(std::abs(config.site.latitude) < 0.5 * kPi)) {
    throw std::invalid_argument("navigate: latitude must be inside (-90, 90) deg");
  }
  RunGrid grid;
  grid.dt = 1.0 / config.rate_hz;
  grid.steps = std::llround(config.duration * config.rate_hz);
  if (grid.steps < 1) {
    throw std::invalid_argument("navigate: duration shorter than one sample");
  }
  grid.duration = static_cast<double>(grid.steps) * grid.dt;
  grid.steps_per_evaluation =
      whole_ratio(config.evaluation_interval, grid.dt, "evaluation_interval must be a whole number of samples");
  grid.evaluations_per_series = whole_ratio(config.series_interval, config.evaluation_interval,
                                            "series_interval must be a whole multiple of evaluation_interval");
  grid.evaluation_interval = static_cast<double>(grid.steps_per_evaluation) * grid.dt;
  return grid;
}

/// The Earth terms at the site, at rest.
EarthTerms site_earth(const NavigateConfig& config) { return earth_terms(config.gravity, config.site, Vector3::Zero()); }

double wrap_pi(double angle) { return std::remainder(angle, 2.0 * kPi); }

double horizontal_position_error(double dlatitude, double dlongitude, const EarthTerms& earth) {
  return std::hypot(dlatitude * earth.R_M_h, dlongitude * earth.R_N_h * earth.cos_lat);
}

/// Errors of a nonlinear solution; the truth is C_n_b = I, v = 0, the site position.
NavigationErrors nonlinear_errors(double t, const NavState& s, const NavigateConfig& config, const EarthTerms& earth) {
  const Matrix3 C_n_b = s.q_n_b.toRotationMatrix();
  NavigationErrors e;
  e.t = t;
  // Euler angles of C_n_b = R_z(yaw) R_x(pitch) R_y(roll): C(2,1) = sin(pitch),
  // C(2,0) = -cos(pitch) sin(roll), C(2,2) = cos(pitch) cos(roll), C(0,1) = -sin(yaw) cos(pitch),
  // C(1,1) = cos(yaw) cos(pitch) (PSINS m2att). The true angles are all zero.
  e.pitch = std::asin(std::clamp(C_n_b(2, 1), -1.0, 1.0));
  e.roll = std::atan2(-C_n_b(2, 0), C_n_b(2, 2));
  e.yaw = std::atan2(-C_n_b(0, 1), C_n_b(1, 1));
  e.v_east = s.v_n.x();
  e.v_north = s.v_n.y();
  e.latitude = s.position.latitude - config.site.latitude;
  e.longitude = wrap_pi(s.position.longitude - config.site.longitude);
  e.position = horizontal_position_error(e.latitude, e.longitude, earth);
  return e;
}

/// Errors of the linear model: Euler errors = -phi for the level, ENU-aligned truth.
NavigationErrors linear_errors(double t, const StaticErrorVector& x, const EarthTerms& earth) {
  using I = StaticErrorIdx;
  NavigationErrors e;
  e.t = t;
  e.pitch = -x(I::phi + 0);
  e.roll = -x(I::phi + 1);
  e.yaw = -x(I::phi + 2);
  e.v_east = x(I::dv + 0);
  e.v_north = x(I::dv + 1);
  e.latitude = x(I::latitude);
  e.longitude = x(I::longitude);
  e.position = horizontal_position_error(e.latitude, e.longitude, earth);
  return e;
}

/// Collects the peaks and the series of a run from its evaluations.
class RunRecorder {
 public:
  RunRecorder(const RunGrid& grid, NavigationRun& run) : grid_(grid), run_(run) {
    run_.series.clear();
    run_.series.reserve(static_cast<std::size_t>(grid.steps / grid.steps_per_evaluation / grid.evaluations_per_series) + 2);
    run_.peak = NavigationErrors{};
    run_.peak.t = grid.duration;
  }
  /// Evaluation number `index` (0 at t = 0); `last` for the end of the run.
  void add(long long index, const NavigationErrors& e, bool last) {
    NavigationErrors& p = run_.peak;
    p.pitch = std::max(p.pitch, std::abs(e.pitch));
    p.roll = std::max(p.roll, std::abs(e.roll));
    p.yaw = std::max(p.yaw, std::abs(e.yaw));
    p.v_east = std::max(p.v_east, std::abs(e.v_east));
    p.v_north = std::max(p.v_north, std::abs(e.v_north));
    p.latitude = std::max(p.latitude, std::abs(e.latitude));
    p.longitude = std::max(p.longitude, std::abs(e.longitude));
    p.position = std::max(p.position, e.position);
    if (index % grid_.evaluations_per_series == 0 || last) {
      run_.series.push_back(e);
    }
  }

 private:
  const RunGrid& grid_;
  NavigationRun& run_;
};

}  // namespace

double figure_value(const NavigationErrors& errors, NavigationFigure figure) {
  switch (figure) {
    case NavigationFigure::pitch: return errors.pitch;
    case NavigationFigure::roll: return errors.roll;
    case NavigationFigure::yaw: return errors.yaw;
    case NavigationFigure::v_east: return errors.v_east;
    case NavigationFigure::v_north: return errors.v_north;
    case NavigationFigure::latitude: return errors.latitude;
    case NavigationFigure::longitude: return errors.longitude;
    case NavigationFigure::position: return errors.position;
  }
  return 0.0;
}

Matrix3 compensation_error_matrix(const Matrix3& dC, const Matrix3& dC_model) {
  // (I + dC_model)(I + dC)^-1 - I = (dC_model - dC)(I + dC)^-1; computed as the transpose of a
  // solve, E^T = (I + dC)^-T (dC_model - dC)^T, without forming an inverse.
  const Matrix3 C = Matrix3::Identity() + dC;
  const Matrix3 difference = dC_model - dC;
  const Matrix3 E_transposed = C.transpose().partialPivLu().solve(difference.transpose());
  return E_transposed.transpose();
}

CompensationErrors compensation_errors(const Matrix3& dC_gyro, const Matrix3& dC_accelerometer,
                                       InstallationModel model) {
  CompensationErrors errors;
  errors.gyro = compensation_error_matrix(dC_gyro, installation_model_matrix(dC_gyro, model));
  errors.accelerometer =
      compensation_error_matrix(dC_accelerometer, installation_model_matrix(dC_accelerometer, model));
  return errors;
}

NavigationRun navigate_nonlinear(const NavigateConfig& config, const CompensationErrors& errors) {
  const RunGrid grid = make_grid(config);
  const EarthTerms earth = site_earth(config);

  // Ideal increments of a body at rest, level and aligned with ENU (constant rates, so exact), then
  // the compensated sensor output (I + E) x_b.
  const Vector3 dtheta_true = earth.omega_ie_n * grid.dt;
  const Vector3 dv_true = -earth.g_n * grid.dt;
  const Vector3 dtheta = dtheta_true + errors.gyro * dtheta_true;
  const Vector3 dv = dv_true + errors.accelerometer * dv_true;

  StrapdownConfig mechanization;
  mechanization.gravity = config.gravity;
  mechanization.position_mode = PositionMode::integrate;
  mechanization.vertical = VerticalChannel::fixed_height;
  mechanization.coning_sculling = true;
  NavState initial;
  initial.position = config.site;
  Strapdown ins(mechanization, initial);

  NavigationRun run;
  RunRecorder recorder(grid, run);
  recorder.add(0, nonlinear_errors(0.0, ins.state(), config, earth), false);
  long long evaluation = 0;
  long long until_evaluation = grid.steps_per_evaluation;
  for (long long k = 1; k <= grid.steps; ++k) {
    ins.step(dtheta, dv, grid.dt);
    const bool last = k == grid.steps;
    if (--until_evaluation == 0 || last) {
      until_evaluation = grid.steps_per_evaluation;
      ++evaluation;
      recorder.add(evaluation, nonlinear_errors(static_cast<double>(k) * grid.dt, ins.state(), config, earth), last);
    }
  }
  return run;
}

NavigationRun navigate_linear(const NavigateConfig& config, const CompensationErrors& errors) {
  const RunGrid grid = make_grid(config);
  const EarthTerms earth = site_earth(config);
  // Sensor errors in n (C_n_b = I): eps_n = E_g omega_ib_b, nabla_n = E_a f_ib_b.
  StaticErrorInputs inputs;
  inputs.gyro_error_n = errors.gyro * earth.omega_ie_n;
  inputs.accel_error_n = errors.accelerometer * (-earth.g_n);
  const StaticErrorModel model(static_error_site(earth, config.site.latitude), inputs);

  NavigationRun run;
  RunRecorder recorder(grid, run);
  long long evaluation = 0;
  integrate_static_errors(model, StaticErrorVector::Zero(), grid.duration, grid.evaluation_interval,
                          [&](double t, const StaticErrorVector& x) {
                            const bool last = t >= grid.duration;
                            recorder.add(evaluation, linear_errors(t, x, earth), last);
                            ++evaluation;
                          });
  return run;
}

std::vector<NavigateModelResult> run_navigate_experiment(const NavigateConfig& config, const Matrix3& dC_gyro,
                                                         const Matrix3& dC_accelerometer) {
  std::vector<NavigateModelResult> results;
  for (const InstallationModel model : kInstallationModels) {
    NavigateModelResult result;
    result.model = model;
    result.errors = compensation_errors(dC_gyro, dC_accelerometer, model);
    result.nonlinear = navigate_nonlinear(config, result.errors);
    result.linear = navigate_linear(config, result.errors);
    results.push_back(std::move(result));
  }
  return results;
}

double relative_difference(double a, double b, double floor) {
  const double scale = std::max(std::abs(a), std::abs(b));
  if (scale < floor) {
    return 0.0;
  }
  return std::abs(a - b) / scale;
}

}  // namespace sinscal
