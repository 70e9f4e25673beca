#include "sinscal/simulator/turntable_simulator.hpp"

#include <algorithm>
#include <Eigen/LU>
#include <array>
// GCC 12 reports -Wmaybe-uninitialized inside odeint when it copies a default-constructed RKF78
// stepper (its scratch arrays are filled before use): a false positive in the library's code.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/numeric/odeint.hpp>
#pragma GCC diagnostic pop
#include <cmath>
#include <optional>
#include <vector>

#include "sinscal/simulator/random.hpp"

namespace sinscal {

namespace {

/// White noise plus a first-order Gauss-Markov bias of one triad, per sample of length dt.
class TriadNoiseProcess {
 public:
  TriadNoiseProcess(const TriadNoiseSpec& spec, double dt, std::uint64_t seed, RandomStream white_stream,
                    RandomStream bias_stream)
      : white_sigma_(spec.white_noise_density * std::sqrt(dt)), dt_(dt) {
    if (white_sigma_ > 0.0) {
      white_.emplace(seed, white_stream);
    }
    if (spec.bias_instability > 0.0) {
      bias_.emplace(seed, bias_stream);
      bias_sigma_ = spec.bias_instability;
      phi_ = std::exp(-dt / spec.bias_correlation_time);
      // sqrt(1 - phi^2) without cancellation for dt << tau: 1 - phi^2 = -expm1(-2 dt / tau).
      drive_sigma_ = bias_sigma_ * std::sqrt(-std::expm1(-2.0 * dt / spec.bias_correlation_time));
      for (int i = 0; i < 3; ++i) {
        gm_bias_(i) = bias_sigma_ * (*bias_)();  // stationary start
      }
    }
  }

  /// The noise of the next sample's increment [rad] or [m/s], in sensor axes.
  Vector3 next() {
    Vector3 noise = Vector3::Zero();
    if (bias_) {
      for (int i = 0; i < 3; ++i) {
        gm_bias_(i) = phi_ * gm_bias_(i) + drive_sigma_ * (*bias_)();
      }
      noise += gm_bias_ * dt_;
    }
    if (white_) {
      for (int i = 0; i < 3; ++i) {
        noise(i) += white_sigma_ * (*white_)();
      }
    }
    return noise;
  }

 private:
  double white_sigma_ = 0.0;
  double dt_ = 0.0;
  double bias_sigma_ = 0.0;
  double phi_ = 0.0;
  double drive_sigma_ = 0.0;
  Vector3 gm_bias_ = Vector3::Zero();
  std::optional<NormalSampler> white_;
  std::optional<NormalSampler> bias_;
};

// The sensor outputs with the real-data terms (imu_extra_errors.hpp), integrated exactly from the
// closed-form kinematics with Odeint's RKF78 (as the ideal increments, split at the segment ends and
// the ramp kinks):
//   gyro window (t_{k-1}, t_k]:            dtheta = measure_increment(gyro, int omega_ib_b + G int f_ib_b)
//   accelerometer window shifted by -tau:  u = (I + dC_a)^-1 f_eff,  f_eff_i = e_i . (f + W r_i),
//                                          dv_i = (1 + k_i) int u_i + q_i int u_i^2 + b_i dt
// with omega_dot_ib_b = omega_dot_nb_b - omega_nb_b x (C_b_n omega_ie_n) (omega_ie_n constant).
// The table lever arm r_t (ImuSpec::table_lever_arm: the IMU reference point from the table's
// rotation centre, which is Earth-fixed) adds to every accelerometer's lever arm, r_i -> r_t + r_i:
// with omega = omega_ib_b the rigid-body term W (r_t + r_i) is the whole inertial acceleration of the
// offset point relative to the centre (expanded with omega_ib = omega_ie + omega_nb it is
// omega_nb x (omega_nb x r) + omega_dot_nb x r + 2 omega_ie x (omega_nb x r) + omega_ie x (omega_ie x r):
// the table-frame acceleration, the Coriolis term 2 omega_ie x v and the centripetal change; rigid-body
// kinematics, Groves 2013 sec. 2.5). Gravity is taken at the centre: the gradient over |r_t| = 0.1 m is
// 2 g / R_e |r_t| = 3.1e-7 m/s^2 = 0.03 ug (neglected, as in the filter, which holds the position).
// The gyros' g-sensitivity sees the specific force at the IMU point, f + W r_t. A rate
// jump of an instant rotation start/stop inside a window is a Dirac of omega_dot: it adds the
// impulse (Delta omega x r_i) to int u, and (Delta omega x r_t) to the gyros' int f (u^2 of an
// impulse is undefined; the quadratic term takes the smooth part). Outside
// [0, duration] the table holds the kinematics of the ends (at rest before the start).
// The optional model terms (imu_extra_errors.hpp) integrate their own functions of the sensed input:
//   gyro:          u = (I + dC_g)^-1 omega_eff,  dtheta_i += a_i int |u_i| + c_i int u_i |u_i|
//   accelerometer: dv_i += K3_i int u_i^3 + sum_{j != i} K_ij int u_i u_j
// (the smooth part, as the quadratic term); without them the integrands are the ones above (the
// same adaptive steps: the outputs of runs without them do not change).
class ExtraSensorIntegrator {
 public:
  ExtraSensorIntegrator(const TurntableTrajectory& trajectory, const ImuParameters& truth, const ImuExtraErrors& extra,
                        const Vector3& table_lever_arm, const IncrementTolerance& tolerance)
      : trajectory_(trajectory),
        truth_(truth),
        extra_(extra),
        table_lever_arm_(table_lever_arm),
        tolerance_(tolerance),
        C_a_(Matrix3::Identity() + truth.accelerometer.installation),
        C_g_(Matrix3::Identity() + truth.gyro.installation) {
    gyro_nonlinear_ = has_gyro_nonlinearity(extra);
    accel_nonlinear_ = !extra.accel_cubic_scale_factor.isZero(0.0) || !extra.accel_cross_coupling.isZero(0.0);
    // Each accelerometer's position from the table centre (column i = r_t + r_i).
    lever_arm_from_centre_ = extra.accel_lever_arm.colwise() + table_lever_arm;
  }

  // Windows (t0, t0 + length]: `length` is the sample's nominal interval, not a difference of
  // absolute times (which would carry their rounding, ulp(t) / dt relative).
  Vector3 gyro(double t0, double length) const {
    const Vector3 r_t = table_lever_arm_;
    const std::array<double, 6> x = integrate<6>(t0, length, [&r_t](const TurntableKinematics& k, std::array<double, 6>& d,
                                                               const Vector3& omega, const Vector3& omega_dot) {
      // Specific force at the IMU point: f + omega x (omega x r_t) + omega_dot x r_t.
      const Vector3 f = k.f_ib_b + omega.cross(omega.cross(r_t)) + omega_dot.cross(r_t);
      d = {k.omega_ib_b.x(), k.omega_ib_b.y(), k.omega_ib_b.z(), f.x(), f.y(), f.z()};
    });
    // The impulse of the rate jumps inside the window: int (omega_dot x r_t) = Delta omega x r_t.
    const Vector3 f_integral = Vector3(x[3], x[4], x[5]) + rate_jumps(t0, t0 + length).cross(r_t);
    const Vector3 dtheta_eff = Vector3(x[0], x[1], x[2]) + extra_.gyro_g_sensitivity * f_integral;
    if (gyro_nonlinear_) return measure_increment(truth_.gyro, dtheta_eff, length) + gyro_nonlinear_terms(t0, length);
    return measure_increment(truth_.gyro, dtheta_eff, length);
  }

  // a_i int |u_i| + c_i int u_i |u_i| over the window, u = (I + dC_g)^-1 (omega_ib_b + G f_imu).
  Vector3 gyro_nonlinear_terms(double t0, double length) const {
    const Vector3 r_t = table_lever_arm_;
    const Eigen::PartialPivLU<Matrix3>& C_g = C_g_;
    const Matrix3 G = extra_.gyro_g_sensitivity;
    const std::array<double, 6> x = integrate<6>(t0, length, [&r_t, &C_g, &G](const TurntableKinematics& k, std::array<double, 6>& d,
                                                                     const Vector3& omega, const Vector3& omega_dot) {
      const Vector3 f = k.f_ib_b + omega.cross(omega.cross(r_t)) + omega_dot.cross(r_t);
      const Vector3 u = C_g.solve(k.omega_ib_b + G * f);
      d = {std::abs(u.x()), std::abs(u.y()), std::abs(u.z()), u.x() * std::abs(u.x()), u.y() * std::abs(u.y()), u.z() * std::abs(u.z())};
    });
    Vector3 out;
    for (int a = 0; a < 3; ++a) {
      out(a) = extra_.gyro_scale_factor_asymmetry(a) * x[static_cast<std::size_t>(a)] +
               extra_.gyro_rate_scale_factor(a) * x[static_cast<std::size_t>(3 + a)];
    }
    return out;
  }

  // K3_i int u_i^3 + sum_{j != i} K_ij int u_i u_j over the window (smooth part).
  Vector3 accelerometer_nonlinear_terms(double t0, double length) const {
    const Matrix3& r = lever_arm_from_centre_;
    const Eigen::PartialPivLU<Matrix3>& C_a = C_a_;
    const std::array<double, 6> x = integrate<6>(t0, length, [&r, &C_a](const TurntableKinematics& k, std::array<double, 6>& d,
                                                                const Vector3& omega, const Vector3& omega_dot) {
      const Vector3 u = C_a.solve(k.f_ib_b + size_effect(r, omega, omega_dot));
      d = {u.x() * u.x() * u.x(), u.y() * u.y() * u.y(), u.z() * u.z() * u.z(), u.x() * u.y(), u.x() * u.z(), u.y() * u.z()};
    });
    const Matrix3& K = extra_.accel_cross_coupling;
    Vector3 out;
    for (int a = 0; a < 3; ++a) out(a) = extra_.accel_cubic_scale_factor(a) * x[static_cast<std::size_t>(a)];
    out(0) += K(0, 1) * x[3] + K(0, 2) * x[4];
    out(1) += K(1, 0) * x[3] + K(1, 2) * x[5];
    out(2) += K(2, 0) * x[4] + K(2, 1) * x[5];
    return out;
  }

  Vector3 accelerometer(double t0, double length) const {
    const double t1 = t0 + length;
    const Matrix3& r = lever_arm_from_centre_;
    const Eigen::PartialPivLU<Matrix3>& C_a = C_a_;
    std::array<double, 6> x = integrate<6>(t0, length, [&r, &C_a](const TurntableKinematics& k, std::array<double, 6>& d,
                                                            const Vector3& omega, const Vector3& omega_dot) {
      const Vector3 u = C_a.solve(k.f_ib_b + size_effect(r, omega, omega_dot));
      d = {u.x(), u.y(), u.z(), u.x() * u.x(), u.y() * u.y(), u.z() * u.z()};
    });
    // Impulses of the rate jumps inside the window (linear in the jump: their sum at once).
    const Vector3 jump = rate_jumps(t0, t1);
    Vector3 impulse;
    for (int a = 0; a < 3; ++a) impulse(a) = jump.cross(r.col(a))(a);
    const Vector3 du = C_a.solve(impulse);
    for (int a = 0; a < 3; ++a) x[static_cast<std::size_t>(a)] += du(a);
    const TriadErrors& e = truth_.accelerometer;
    Vector3 dv;
    for (int a = 0; a < 3; ++a) {
      dv(a) = (1.0 + e.scale_factor_error(a)) * x[static_cast<std::size_t>(a)] +
              extra_.accel_quadratic_scale_factor(a) * x[static_cast<std::size_t>(3 + a)] + e.bias(a) * length;
    }
    if (accel_nonlinear_) dv += accelerometer_nonlinear_terms(t0, length);
    return dv;
  }

 private:
  // The sum of the jumps of omega_ib_b at the segment starts inside (t0, t1] (instant rotation
  // starts and stops; zero for ramped ones).
  Vector3 rate_jumps(double t0, double t1) const {
    const double eps = 1e-9 * trajectory_.sample_interval();
    const std::vector<TurntableSegment>& segments = trajectory_.segments();
    Vector3 sum = Vector3::Zero();
    for (std::size_t i = 1; i < segments.size(); ++i) {
      const double tb = segments[i].t_start;
      if (!(tb > t0 + eps && tb <= t1 + eps)) continue;
      sum += trajectory_.at_segment(i, 0.0).omega_ib_b - trajectory_.at_segment(i - 1, segments[i - 1].duration()).omega_ib_b;
    }
    return sum;
  }

  // Integral over the window [t0, t0 + length] of the integrand, split at segment ends and kinks.
  // The pieces are offsets from t0 that end at exactly `length`.
  template <std::size_t N, typename Integrand>
  std::array<double, N> integrate(double t0, double length_total, const Integrand& integrand) const {
    namespace odeint = boost::numeric::odeint;
    using State = std::array<double, N>;
    const double T = trajectory_.duration();
    std::vector<double> cuts{0.0};
    for (std::size_t i = 0; i < trajectory_.segments().size(); ++i) {
      const TurntableSegment& s = trajectory_.segments()[i];
      std::vector<double> points{s.t_start};
      for (const double kink : trajectory_.breakpoints(i)) points.push_back(s.t_start + kink);
      for (const double p : points) {
        if (p > t0 && p - t0 < length_total) cuts.push_back(p - t0);
      }
    }
    for (const double p : {0.0, T}) {
      if (p > t0 && p - t0 < length_total) cuts.push_back(p - t0);
    }
    std::sort(cuts.begin(), cuts.end());
    cuts.push_back(length_total);
    State total{};
    const auto stepper = odeint::make_controlled(tolerance_.absolute, tolerance_.relative,
                                                 odeint::runge_kutta_fehlberg78<State>());
    for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
      const double a = t0 + cuts[p];
      const double length = cuts[p + 1] - cuts[p];
      if (!(length > 0.0)) continue;
      const double mid = std::clamp(a + 0.5 * length, 0.0, T);
      const std::size_t index = trajectory_.segment_index(mid);
      const TurntableSegment& s = trajectory_.segments()[index];
      const auto system = [&](const State&, State& dxdt, double tau) {
        const double local = std::clamp(a + tau, std::max(0.0, s.t_start), std::min(T, s.t_end)) - s.t_start;
        const TurntableKinematics k = trajectory_.at_segment(index, local);
        // Held outside [0, duration]: no angular acceleration there.
        const bool inside = a + tau >= 0.0 && a + tau <= T;
        const Vector3 omega_ie_b = k.omega_ib_b - k.omega_nb_b;
        // theta_ddot jumps at the piece ends (kinks): take it from inside the piece, not from the
        // one-sided formula of the neighbouring phase at the end point.
        const double nudge = 1e-9 * length;
        const double local_inside = std::clamp(a + std::clamp(tau, nudge, length - nudge), s.t_start, s.t_end) - s.t_start;
        const Vector3 omega_nb_b_dot = trajectory_.at_segment(index, local_inside).omega_nb_b_dot;
        const Vector3 omega_dot = inside ? Vector3(omega_nb_b_dot - k.omega_nb_b.cross(omega_ie_b)) : Vector3::Zero();
        integrand(k, dxdt, k.omega_ib_b, omega_dot);
      };
      State x{};
      odeint::integrate_adaptive(stepper, system, x, 0.0, length, length);
      for (std::size_t i = 0; i < N; ++i) total[i] += x[i];
    }
    return total;
  }

  const TurntableTrajectory& trajectory_;
  ImuParameters truth_;
  ImuExtraErrors extra_;
  Vector3 table_lever_arm_;
  IncrementTolerance tolerance_;
  Eigen::PartialPivLU<Matrix3> C_a_;  // I + dC_a: u = (I + dC_a)^-1 f_eff by a solve
  Eigen::PartialPivLU<Matrix3> C_g_;  // I + dC_g
  Matrix3 lever_arm_from_centre_;
  bool gyro_nonlinear_ = false;
  bool accel_nonlinear_ = false;
};

}  // namespace

TurntableSimulator::TurntableSimulator(const TurntableTrajectory& trajectory, const ImuParameters& truth,
                                       const ImuSpec& spec, SimulationOptions options)
    : trajectory_(&trajectory), truth_(truth), spec_(spec), options_(options) {
  validate(spec_);
}

void TurntableSimulator::run(const ImuSink& imu_sink, const ReferenceSink& reference_sink,
                             const ProgressCallback& progress, std::size_t progress_interval) const {
  const TurntableTrajectory& trajectory = *trajectory_;
  const double dt = trajectory.sample_interval();
  const std::size_t total = trajectory.sample_count();
  const IdealIncrementIntegrator integrator(trajectory, options_.tolerance);
  const bool noise = options_.noise;
  const std::uint64_t seed = options_.seed;
  TriadNoiseProcess gyro_noise(noise ? spec_.gyro_noise : TriadNoiseSpec{}, dt, seed, RandomStream::gyro_white,
                               RandomStream::gyro_bias_instability);
  TriadNoiseProcess accelerometer_noise(noise ? spec_.accelerometer_noise : TriadNoiseSpec{}, dt, seed,
                                        RandomStream::accelerometer_white,
                                        RandomStream::accelerometer_bias_instability);
  const double reference_sigma = noise ? spec_.reference_attitude_noise : 0.0;
  NormalSampler reference_normal(seed, RandomStream::reference_attitude);

  const auto emit_reference = [&](std::size_t k) {
    if (!reference_sink) {
      return;
    }
    ReferenceSample reference;
    reference.t = trajectory.sample_time(k);
    const Quaternion q_true = trajectory.at(reference.t).q_n_b;
    if (reference_sigma > 0.0) {
      Vector3 error_n;
      for (int i = 0; i < 3; ++i) {
        error_n(i) = reference_sigma * reference_normal();
      }
      reference.q_n_b = (quat_exp(error_n) * q_true).normalized();
    } else {
      reference.q_n_b = q_true;
    }
    // Hamilton sign convention of the files: qw >= 0.
    if (reference.q_n_b.w() < 0.0) {
      reference.q_n_b.coeffs() = -reference.q_n_b.coeffs();
    }
    reference_sink(reference);
  };

  emit_reference(0);
  const std::size_t interval = progress_interval == 0 ? total : progress_interval;
  const bool extra = spec_.extra.any() || !spec_.table_lever_arm.isZero(0.0);
  const bool temperature = spec_.temperature.any();  // validate(): not with `extra`
  const ExtraSensorIntegrator extra_integrator(trajectory, truth_, spec_.extra, spec_.table_lever_arm, options_.tolerance);
  for (std::size_t k = 1; k <= total; ++k) {
    ImuSample sample;
    if (extra) {
      // Sample k covers (t_{k-1}, t_{k-1} + dt]: the nominal interval, as the ideal increments.
      const double t0 = trajectory.sample_time(k - 1);
      const double tau = spec_.extra.time_offset;
      sample.t = trajectory.sample_time(k);
      sample.dtheta = extra_integrator.gyro(t0, dt) + gyro_noise.next();
      sample.dv = extra_integrator.accelerometer(t0 - tau, dt) + accelerometer_noise.next();
    } else {
      const IdealIncrement ideal = integrator.sample(k);
      sample.t = ideal.t;
      if (temperature) {
        // The errors at the sample's temperature (TemperatureSpec, imu_spec.hpp).
        sample.temperature_c = temperature_at(spec_.temperature, sample.t);
        const ImuParameters e = parameters_at_temperature(truth_, spec_.temperature, sample.temperature_c);
        sample.dtheta = measure_increment(e.gyro, ideal.dtheta_b, dt) + gyro_noise.next();
        sample.dv = measure_increment(e.accelerometer, ideal.dv_b, dt) + accelerometer_noise.next();
      } else {
        sample.dtheta = measure_increment(truth_.gyro, ideal.dtheta_b, dt) + gyro_noise.next();
        sample.dv = measure_increment(truth_.accelerometer, ideal.dv_b, dt) + accelerometer_noise.next();
      }
    }
    if (imu_sink) {
      imu_sink(sample);
    }
    if (k % spec_.reference_decimation == 0) {
      emit_reference(k);
    }
    if (progress && (k % interval == 0 || k == total)) {
      progress(k, total);
    }
  }
}

}  // namespace sinscal
