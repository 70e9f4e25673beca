#include "sinscal/simulator/navigation_budget.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include <boost/numeric/odeint.hpp>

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

// A square root S S^T = P of a positive semi-definite covariance, S = V sqrt(max(D, 0)) V^T (the
// Monte Carlo draws dp = S z, z standard normal).
ImuParamMatrix covariance_square_root(const ImuParamMatrix& covariance) {
  const Eigen::SelfAdjointEigenSolver<ImuParamMatrix> eigen(0.5 * (covariance + covariance.transpose()));
  const Eigen::Matrix<double, ImuParamIdx::size, 1> sqrt_d = eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eigen.eigenvectors() * sqrt_d.asDiagonal() * eigen.eigenvectors().transpose();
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

  const ImuParamMatrix S = covariance_square_root(covariance);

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

// ---------------------------------------------------------------------------------------------
// Along a trajectory.

namespace {

using SensitivityMatrix = Eigen::Matrix<double, StaticErrorIdx::size, ImuParamIdx::size>;  // dx / dp
using InputSensitivity = Eigen::Matrix<double, 6, ImuParamIdx::size>;                      // du_e / dp in n
using InputMatrix = Eigen::Matrix<double, StaticErrorIdx::size, 6>;

constexpr double kTimeTolerance = 1e-9;  // [s]: cuts of the time line closer than this are one

/// An interval of the time line on which the input is smooth: inside one segment of the
/// trajectory (between its ramp ends) or in the rest after its end, between output times.
struct TimelinePiece {
  double t_begin = 0.0;
  double t_end = 0.0;
  std::optional<std::size_t> segment;  // the trajectory's segment; empty: at rest after its end
  bool rotating = false;
};

std::vector<TimelinePiece> timeline(const TurntableTrajectory& trajectory, const std::vector<double>& times) {
  const double end = times.back();
  std::vector<double> cuts = times;
  const std::vector<TurntableSegment>& segments = trajectory.segments();
  for (std::size_t i = 0; i < segments.size(); ++i) {
    cuts.push_back(segments[i].t_start);
    cuts.push_back(segments[i].t_end);
    for (const double tau : trajectory.breakpoints(i)) cuts.push_back(segments[i].t_start + tau);
  }
  std::sort(cuts.begin(), cuts.end());
  std::vector<TimelinePiece> pieces;
  double begin = 0.0;
  for (const double cut : cuts) {
    if (cut > end + kTimeTolerance) break;
    if (cut - begin <= kTimeTolerance) continue;
    TimelinePiece piece{begin, cut, std::nullopt, false};
    const double mid = 0.5 * (begin + cut);
    if (mid < trajectory.duration()) {
      piece.segment = trajectory.segment_index(mid);
      piece.rotating = segments[*piece.segment].rotating;
    }
    pieces.push_back(piece);
    begin = cut;
  }
  return pieces;
}

/// The body at rest in attitude q (after the trajectory's end).
TurntableKinematics rest_kinematics(const TurntableTrajectory& trajectory, const Quaternion& q_n_b) {
  TurntableKinematics k;
  k.q_n_b = q_n_b;
  k.C_n_b = q_n_b.toRotationMatrix();
  k.omega_ib_b = k.C_n_b.transpose() * trajectory.earth().omega_ie_n;
  k.f_ib_b = -(k.C_n_b.transpose() * trajectory.earth().g_n);
  return k;
}

/// The kinematics at t inside a piece (its segment's formula, one-sided at the piece's ends).
TurntableKinematics kinematics_in(const TurntableTrajectory& trajectory, const TimelinePiece& piece, double t) {
  if (!piece.segment) return rest_kinematics(trajectory, trajectory.segments().back().q_n_b_end);
  return trajectory.at_segment(*piece.segment, t - trajectory.segments()[*piece.segment].t_start);
}

/// blockdiag(C_n_b, C_n_b) J_e_p: the compensated output errors in n per parameter error, at the
/// estimate (triad_error_model.hpp compensation_jacobian, rates: dt = 1).
InputSensitivity input_sensitivity(const TurntableKinematics& k, const ImuParameters& estimate) {
  InputSensitivity G = InputSensitivity::Zero();
  G.block<3, TriadParam::size>(0, ImuParamIdx::gyro) =
      k.C_n_b * compensation_jacobian(estimate.gyro, measure(estimate.gyro, k.omega_ib_b), 1.0);
  G.block<3, TriadParam::size>(3, ImuParamIdx::accelerometer) =
      k.C_n_b * compensation_jacobian(estimate.accelerometer, measure(estimate.accelerometer, k.f_ib_b), 1.0);
  return G;
}

/// Phi = exp(F h) and Gamma = int_0^h exp(F s) ds B, from one exponential of the augmented matrix
/// [[F, B], [0, 0]] h (Van Loan 1978).
struct StepMatrices {
  StaticErrorMatrix Phi;
  InputMatrix Gamma;
};
StepMatrices step_matrices(const StaticErrorMatrix& F, const InputMatrix& B, double h) {
  constexpr int n = StaticErrorIdx::size + 6;
  Eigen::Matrix<double, n, n> A = Eigen::Matrix<double, n, n>::Zero();
  A.topLeftCorner<StaticErrorIdx::size, StaticErrorIdx::size>() = F * h;
  A.topRightCorner<StaticErrorIdx::size, 6>() = B * h;
  const Eigen::Matrix<double, n, n> E = A.exp();
  return {E.topLeftCorner<StaticErrorIdx::size, StaticErrorIdx::size>(), E.topRightCorner<StaticErrorIdx::size, 6>()};
}

/// What both computations along a trajectory share.
struct AlongSetup {
  const TurntableTrajectory& trajectory;
  EarthTerms earth;
  StaticErrorMatrix F;
  InputMatrix B;
  std::vector<double> times;
  std::vector<TimelinePiece> pieces;
};

AlongSetup along_setup(const NavigationBudgetConfig& config, const TurntableTrajectory& trajectory,
                       const ImuParamMatrix& covariance) {
  check_config(config);
  check_covariance(covariance);
  const double latitude = trajectory.sequence().site.latitude;
  if (!(std::abs(latitude) < 0.5 * units::kPi)) {
    throw std::invalid_argument("navigation budget: the trajectory's latitude must be inside (-90, 90) deg");
  }
  const StaticErrorSite site = static_error_site(trajectory.earth(), latitude);
  AlongSetup s{trajectory, trajectory.earth(), StaticErrorModel(site, StaticErrorInputs{}).F(), input_matrix(site),
               output_times(config), {}};
  s.pieces = timeline(trajectory, s.times);
  return s;
}

/// M over one piece: one exact step where the input is constant, midpoint steps while turning.
void advance_sensitivity(SensitivityMatrix& M, const AlongSetup& s, const TimelinePiece& piece,
                         const ImuParameters& estimate) {
  const double length = piece.t_end - piece.t_begin;
  const int steps = piece.rotating ? std::max(1, static_cast<int>(std::ceil(length / kTrajectoryRotationStep - 1e-9))) : 1;
  const double h = length / steps;
  const StepMatrices step = step_matrices(s.F, s.B, h);
  for (int i = 0; i < steps; ++i) {
    const double t_mid = piece.t_begin + (i + 0.5) * h;
    M = step.Phi * M + step.Gamma * input_sensitivity(kinematics_in(s.trajectory, piece, t_mid), estimate);
  }
}

}  // namespace

std::vector<NavigationSigma> navigation_budget_along(const NavigationBudgetConfig& config,
                                                     const TurntableTrajectory& trajectory,
                                                     const ImuParameters& estimate, const ImuParamMatrix& covariance) {
  const AlongSetup s = along_setup(config, trajectory, covariance);
  const ImuParamMatrix P_p = 0.5 * (covariance + covariance.transpose());
  SensitivityMatrix M = SensitivityMatrix::Zero();
  std::vector<NavigationSigma> budget{sigma_of(0.0, StaticErrorMatrix::Zero(), s.earth)};
  std::size_t next = 1;
  for (const TimelinePiece& piece : s.pieces) {
    advance_sensitivity(M, s, piece, estimate);
    if (next < s.times.size() && std::abs(piece.t_end - s.times[next]) <= kTimeTolerance) {
      StaticErrorMatrix P = M * P_p * M.transpose();
      P = 0.5 * (P + P.transpose());
      budget.push_back(sigma_of(s.times[next], P, s.earth));
      ++next;
    }
  }
  if (next != s.times.size()) throw std::logic_error("navigation budget: an output time was missed");
  return budget;
}

namespace {

/// The exact compensated output errors in n of one draw (true parameters `truth`) at kinematics k.
Eigen::Matrix<double, 6, 1> exact_error_n(const TurntableKinematics& k, const ImuParameters& estimate,
                                          const ImuParameters& truth) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = k.C_n_b * (compensate(estimate.gyro, measure(truth.gyro, k.omega_ib_b)) - k.omega_ib_b);
  e.tail<3>() = k.C_n_b * (compensate(estimate.accelerometer, measure(truth.accelerometer, k.f_ib_b)) - k.f_ib_b);
  return e;
}

/// One draw along the time line: x' = F x + B u(t) by Odeint, x x^T added at every output time.
void integrate_draw(const AlongSetup& s, const ImuParameters& estimate, const ImuParameters& truth,
                    std::vector<StaticErrorMatrix>& second_moment) {
  namespace odeint = boost::numeric::odeint;
  using State = std::array<double, StaticErrorIdx::size>;
  const StaticErrorIntegration tolerances;
  State x{};
  std::size_t next = 1;
  for (const TimelinePiece& piece : s.pieces) {
    // A constant input outside the turns: computed once.
    const std::optional<Eigen::Matrix<double, 6, 1>> constant =
        piece.rotating ? std::nullopt
                       : std::optional<Eigen::Matrix<double, 6, 1>>(
                             exact_error_n(kinematics_in(s.trajectory, piece, piece.t_begin), estimate, truth));
    auto system = [&](const State& state, State& dxdt, double t) {
      const Eigen::Matrix<double, 6, 1> u =
          constant ? *constant : exact_error_n(kinematics_in(s.trajectory, piece, t), estimate, truth);
      Eigen::Map<StaticErrorVector>(dxdt.data()) = s.F * Eigen::Map<const StaticErrorVector>(state.data()) + s.B * u;
    };
    const double length = piece.t_end - piece.t_begin;
    odeint::integrate_adaptive(odeint::make_controlled(tolerances.absolute_tolerance, tolerances.relative_tolerance,
                                                       odeint::runge_kutta_dopri5<State>()),
                               system, x, piece.t_begin, piece.t_end, std::min(length, 1.0));
    if (next < s.times.size() && std::abs(piece.t_end - s.times[next]) <= kTimeTolerance) {
      const StaticErrorVector v = Eigen::Map<const StaticErrorVector>(x.data());
      second_moment[next] += v * v.transpose();
      ++next;
    }
  }
}

}  // namespace

std::vector<NavigationSigma> navigation_budget_along_monte_carlo(const NavigationBudgetConfig& config,
                                                                 const TurntableTrajectory& trajectory,
                                                                 const ImuParameters& estimate,
                                                                 const ImuParamMatrix& covariance, int draws,
                                                                 std::uint64_t seed) {
  const AlongSetup s = along_setup(config, trajectory, covariance);
  if (draws < 2) throw std::invalid_argument("navigation budget: at least 2 Monte Carlo draws");
  const ImuParamMatrix S = covariance_square_root(covariance);
  std::vector<StaticErrorMatrix> second_moment(s.times.size(), StaticErrorMatrix::Zero());
  NormalSampler normal(seed);
  const TriadParamVector p_gyro = pack(estimate.gyro);
  const TriadParamVector p_accel = pack(estimate.accelerometer);
  for (int draw = 0; draw < draws; ++draw) {
    Eigen::Matrix<double, ImuParamIdx::size, 1> z;
    for (int i = 0; i < ImuParamIdx::size; ++i) z(i) = normal();
    const Eigen::Matrix<double, ImuParamIdx::size, 1> dp = S * z;
    ImuParameters truth;  // p = p_hat - dp
    truth.gyro = unpack(p_gyro - dp.segment<TriadParam::size>(ImuParamIdx::gyro));
    truth.accelerometer = unpack(p_accel - dp.segment<TriadParam::size>(ImuParamIdx::accelerometer));
    integrate_draw(s, estimate, truth, second_moment);
  }
  std::vector<NavigationSigma> budget;
  for (std::size_t k = 0; k < s.times.size(); ++k) {
    budget.push_back(sigma_of(s.times[k], second_moment[k] / static_cast<double>(draws), s.earth));
  }
  return budget;
}

std::optional<double> small_angle_range_end(const std::vector<NavigationSigma>& budget, double limit) {
  for (const NavigationSigma& s : budget) {
    if (std::max({s.tilt_east, s.tilt_north, s.heading}) > limit) return s.t;
  }
  return std::nullopt;
}

}  // namespace sinscal
