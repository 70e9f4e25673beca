// The simulator's real-data terms against independent truth: the SPEC outputs of
// the ideal increments (IdealIncrementIntegrator) plus closed forms of each term, sample by sample.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kDeg;
constexpr double kG = 9.80665;
// Gauss-Legendre rule of the size effect over a 10 ms sample: exact for the quadratic-in-time
// [omega x]^2 of a ramp but for the Earth-rate part (1e-13 m/s); RKF78 increments ~1e-15.
constexpr double kVelocityTolerance = 1e-12;  // [m/s]
constexpr double kAngleTolerance = 1e-15;     // [rad]

TurntableSequence ramp_sequence() {
  TurntableSequence q;
  q.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  q.rate_hz = 100.0;
  q.steps = {TurntableStep::dwell(1.0),
             TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, 10 * kDeg, 20 * kDeg),
             TurntableStep::dwell(1.0),
             TurntableStep::rotate(RotationAxis::z, RotationFrame::body, -90 * kDeg, 10 * kDeg, 20 * kDeg),
             TurntableStep::dwell(1.0)};
  return q;
}

ImuParameters triad_truth() {
  ImuParameters p;
  p.gyro.scale_factor_error = Vector3(20e-6, -30e-6, 10e-6);
  p.gyro.installation << 0, -1e-4, 2e-4, 3e-4, 0, -1e-4, -2e-4, 1e-4, 0;
  p.gyro.bias = Vector3(1e-7, -2e-7, 1.5e-7);
  p.accelerometer.bias = Vector3(50e-6, -30e-6, 80e-6) * kG;
  p.accelerometer.scale_factor_error = Vector3(40e-6, 20e-6, -50e-6);
  p.accelerometer.installation << 0, 1e-4, -2e-4, 0, 0, 1e-4, 0, 0, 0;
  return p;
}

std::vector<ImuSample> simulate(const TurntableTrajectory& trajectory, const ImuParameters& truth, const ImuSpec& spec) {
  SimulationOptions options;
  options.noise = false;
  std::vector<ImuSample> out;
  TurntableSimulator(trajectory, truth, spec, options).run([&](const ImuSample& s) { out.push_back(s); }, {});
  return out;
}

// omega_dot_ib_b at t (omega_ie_n constant): omega_dot_nb_b - omega_nb_b x (omega_ib_b - omega_nb_b).
Vector3 omega_dot_ib_b(const TurntableKinematics& k) {
  return k.omega_nb_b_dot - k.omega_nb_b.cross(k.omega_ib_b - k.omega_nb_b);
}
}  // namespace

TEST_CASE("simulator: size effect, quadratic scale factor and g-sensitivity sample by sample", "[simulator][imu_extra]") {
  const TurntableTrajectory trajectory(ramp_sequence());
  const ImuParameters truth = triad_truth();
  ImuSpec spec;
  spec.extra.accel_lever_arm.col(1) = Vector3(0.02, -0.01, 0.015);
  spec.extra.accel_lever_arm.col(2) = Vector3(-0.01, 0.03, 0.005);
  spec.extra.gyro_g_sensitivity << 0.1, -0.05, 0.02, 0.03, 0.08, -0.04, -0.02, 0.06, 0.1;
  spec.extra.gyro_g_sensitivity *= kDeg / 3600.0 / kG;
  const std::vector<ImuSample> with = simulate(trajectory, truth, spec);
  spec.extra.accel_quadratic_scale_factor = Vector3(20e-6, -15e-6, 10e-6) / kG;
  const std::vector<ImuSample> with_q = simulate(trajectory, truth, spec);
  const IdealIncrementIntegrator ideal(trajectory);
  const Matrix3 C_a_inv = (Matrix3::Identity() + truth.accelerometer.installation).inverse();
  const double dt = trajectory.sample_interval();
  REQUIRE(with.size() == trajectory.sample_count());
  double largest_size_effect = 0.0;
  for (std::size_t k = 1; k <= trajectory.sample_count(); ++k) {
    const IdealIncrement inc = ideal.sample(k);
    const double t0 = trajectory.sample_time(k - 1);
    const std::size_t seg = trajectory.segment_of_sample(k);
    const double tau0 = t0 - trajectory.segments()[seg].t_start;
    // 3-point Gauss-Legendre rule of the size effect over the sample (interior nodes: a ramp kink
    // at a sample boundary does not enter; exact to degree 5 in time).
    Vector3 s_int = Vector3::Zero();
    const double nodes[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
    const double weights[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
    for (int m = 0; m < 3; ++m) {
      const TurntableKinematics kin = trajectory.at_segment(seg, tau0 + 0.5 * dt * (1.0 + nodes[m]));
      s_int += weights[m] * dt * size_effect(spec.extra.accel_lever_arm, kin.omega_ib_b, omega_dot_ib_b(kin));
    }
    largest_size_effect = std::max(largest_size_effect, s_int.cwiseAbs().maxCoeff());
    const Vector3 dv_expected = measure_increment(truth.accelerometer, inc.dv_b + s_int, dt);
    const Vector3 dtheta_expected = measure_increment(truth.gyro, inc.dtheta_b + spec.extra.gyro_g_sensitivity * inc.dv_b, dt);
    INFO("sample " << k);
    CHECK((with[k - 1].dv - dv_expected).cwiseAbs().maxCoeff() < kVelocityTolerance);
    CHECK((with[k - 1].dtheta - dtheta_expected).cwiseAbs().maxCoeff() < kAngleTolerance);
    // Quadratic term: q_i int u_i^2 with u = (I + dC)^-1 f_eff; u changes by < 2e-3 of itself in a
    // sample, so int u^2 = (int u)^2 / dt to 1e-6 relative, 1e-10 m/s here.
    const Vector3 u = C_a_inv * (inc.dv_b + s_int);
    constexpr double kQuadraticTolerance = 1e-10;  // [m/s]
    const Vector3 q_expected = spec.extra.accel_quadratic_scale_factor.cwiseProduct(u.cwiseProduct(u)) / dt;
    CHECK((with_q[k - 1].dv - with[k - 1].dv - q_expected).cwiseAbs().maxCoeff() < kQuadraticTolerance);
  }
  // The size effect is visible (a few mm/s^2 in the ramps): the check above is not vacuous.
  CHECK(largest_size_effect > 1e-5);
}

TEST_CASE("simulator: the time offset shifts the accelerometer window only", "[simulator][imu_extra]") {
  const TurntableTrajectory trajectory(ramp_sequence());
  const ImuParameters truth = triad_truth();
  ImuSpec spec;
  spec.extra.time_offset = 2.5e-3;  // the accelerometer lags by 2.5 ms
  const std::vector<ImuSample> shifted = simulate(trajectory, truth, spec);
  const IdealIncrementIntegrator ideal(trajectory);
  const double dt = trajectory.sample_interval();
  double largest_shift = 0.0;
  for (std::size_t k = 2; k <= trajectory.sample_count(); ++k) {
    const IdealIncrement inc = ideal.sample(k);
    // The window (t_{k-1} - tau, t_k - tau]: the end of sample k-1 and the start of sample k.
    const double t0 = trajectory.sample_time(k - 1);
    const std::size_t seg_k = trajectory.segment_of_sample(k);
    const std::size_t seg_p = trajectory.segment_of_sample(k - 1);
    const double tau = spec.extra.time_offset;
    const IdealIncrement head = ideal.integrate_segment(seg_p, t0 - tau - trajectory.segments()[seg_p].t_start, tau);
    const IdealIncrement body = ideal.integrate_segment(seg_k, t0 - trajectory.segments()[seg_k].t_start, dt - tau);
    const Vector3 dv_expected = measure_increment(truth.accelerometer, head.dv_b + body.dv_b, dt);
    INFO("sample " << k);
    CHECK((shifted[k - 1].dv - dv_expected).cwiseAbs().maxCoeff() < kVelocityTolerance);
    CHECK((shifted[k - 1].dtheta - measure_increment(truth.gyro, inc.dtheta_b, dt)).cwiseAbs().maxCoeff() < kAngleTolerance);
    largest_shift = std::max(largest_shift, (dv_expected - measure_increment(truth.accelerometer, inc.dv_b, dt)).norm());
  }
  CHECK(largest_shift > 1e-5);  // 2.5 ms of a 1.7 m/s^2/s specific-force change: visible
}

TEST_CASE("simulator: the x accelerometer's lever arm must be zero", "[simulator][imu_extra]") {
  ImuSpec spec;
  spec.extra.accel_lever_arm(1, 0) = 0.01;
  CHECK_THROWS_AS(validate(spec), std::invalid_argument);
}
