// The simulator's table lever arm against closed forms: an IMU at r from the table's
// rotation centre senses the extra specific force W r, W = [omega x]^2 + [omega_dot x]
// (omega = omega_ib_b), on top of the centre's; its gyros are unaffected. Independent checks:
//   1. sample by sample, dv(r) - dv(0) against a Gauss-Legendre quadrature of W r from the
//      trajectory's closed-form kinematics;
//   2. physics: a rotation from rest to rest leaves the IMU point at rest again, so the extra
//      specific force rotated into n sums to the Coriolis term alone,
//      sum_k C_n_b dv_extra = int 2 omega_ie_n x v_n dt = 2 omega_ie_n x (C_n_b(T) - C_n_b(0)) r.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sinscal/mechanization/so3.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kDeg;
// 5-point Gauss-Legendre over a 10 ms sample: exact for the polynomial rate of a ramp inside a
// piece, the Earth-rate part's trigonometric terms ~1e-13 m/s; RKF78 increments ~1e-15.
constexpr double kVelocityTolerance = 1e-12;  // [m/s]
constexpr double kAngleTolerance = 1e-15;     // [rad]
// The sum of increments rotated with the mid-sample attitude misses (dt^2 / 12) int omega x a_dot dt
// (6e-7 m/s at 100 Hz, measured; 6e-9 m/s at the 1 kHz of that check), the neglected centripetal
// change omega_ie^2 int |dp| dt is 5e-9 m/s, against a Coriolis velocity of ~2e-5 m/s.
constexpr double kCoriolisTolerance = 5e-8;  // [m/s]

const Vector3 kLeverArm(0.05, -0.08, 0.12);  // [m]

TurntableSequence ramp_sequence(double rate_hz = 100.0) {
  TurntableSequence q;
  q.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  q.rate_hz = rate_hz;
  q.steps = {TurntableStep::dwell(1.0),
             TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, 30 * kDeg, 60 * kDeg),
             TurntableStep::dwell(1.0),
             TurntableStep::rotate(RotationAxis::z, RotationFrame::body, -90 * kDeg, 30 * kDeg, 60 * kDeg),
             TurntableStep::dwell(1.0)};
  return q;
}

std::vector<ImuSample> simulate(const TurntableTrajectory& trajectory, const ImuSpec& spec) {
  SimulationOptions options;
  options.noise = false;
  std::vector<ImuSample> out;
  TurntableSimulator(trajectory, ImuParameters{}, spec, options).run([&](const ImuSample& s) { out.push_back(s); }, {});
  return out;
}

// W r at t from the closed-form kinematics (omega_ie_n constant in n).
Vector3 lever_arm_specific_force(const TurntableTrajectory& trajectory, double t, const Vector3& r) {
  const TurntableKinematics k = trajectory.at(t);
  const Vector3 omega = k.omega_ib_b;
  const Vector3 omega_dot = k.omega_nb_b_dot - k.omega_nb_b.cross(k.omega_ib_b - k.omega_nb_b);
  return omega.cross(omega.cross(r)) + omega_dot.cross(r);
}
}  // namespace

TEST_CASE("simulator: the table lever arm's specific force sample by sample, gyros unaffected", "[simulator][table_lever_arm]") {
  const TurntableTrajectory trajectory(ramp_sequence());
  ImuSpec spec;
  const std::vector<ImuSample> centre = simulate(trajectory, spec);
  spec.table_lever_arm = kLeverArm;
  const std::vector<ImuSample> offset = simulate(trajectory, spec);
  REQUIRE(centre.size() == offset.size());
  // 5-point Gauss-Legendre nodes and weights on [-1, 1].
  const double a = std::sqrt(5.0 - 2.0 * std::sqrt(10.0 / 7.0)) / 3.0;
  const double b = std::sqrt(5.0 + 2.0 * std::sqrt(10.0 / 7.0)) / 3.0;
  const double wa = (322.0 + 13.0 * std::sqrt(70.0)) / 900.0;
  const double wb = (322.0 - 13.0 * std::sqrt(70.0)) / 900.0;
  const std::vector<std::pair<double, double>> rule = {{0.0, 128.0 / 225.0}, {a, wa}, {-a, wa}, {b, wb}, {-b, wb}};
  const double dt = trajectory.sample_interval();
  double worst_dv = 0.0;
  double worst_dtheta = 0.0;
  double largest = 0.0;
  for (std::size_t k = 0; k < offset.size(); ++k) {
    const double t1 = offset[k].t;
    const double t0 = t1 - dt;
    Vector3 expected = Vector3::Zero();
    for (const auto& [x, w] : rule) expected += 0.5 * dt * w * lever_arm_specific_force(trajectory, t0 + 0.5 * dt * (1.0 + x), kLeverArm);
    const Vector3 extra = offset[k].dv - centre[k].dv;
    worst_dv = std::max(worst_dv, (extra - expected).cwiseAbs().maxCoeff());
    largest = std::max(largest, extra.cwiseAbs().maxCoeff());
    worst_dtheta = std::max(worst_dtheta, (offset[k].dtheta - centre[k].dtheta).cwiseAbs().maxCoeff());
  }
  INFO("largest lever-arm increment " << largest << " m/s, worst error " << worst_dv);
  CHECK(largest > 1e-4);  // the term is there: |W r| dt ~ 0.05 m/s^2 x 10 ms
  CHECK(worst_dv < kVelocityTolerance);
  CHECK(worst_dtheta < kAngleTolerance);
}

TEST_CASE("simulator: a table lever arm's rest-to-rest specific force sums to the Coriolis term", "[simulator][table_lever_arm]") {
  const TurntableTrajectory trajectory(ramp_sequence(1000.0));  // 1 kHz: see kCoriolisTolerance
  ImuSpec spec;
  const std::vector<ImuSample> centre = simulate(trajectory, spec);
  spec.table_lever_arm = kLeverArm;
  const std::vector<ImuSample> offset = simulate(trajectory, spec);
  const double dt = trajectory.sample_interval();
  Vector3 sum_n = Vector3::Zero();
  for (std::size_t k = 0; k < offset.size(); ++k) {
    const Matrix3 C_mid = trajectory.at(offset[k].t - 0.5 * dt).C_n_b;
    sum_n += C_mid * (offset[k].dv - centre[k].dv);
  }
  const Matrix3 C_0 = trajectory.at(0.0).C_n_b;
  const Matrix3 C_T = trajectory.at(offset.back().t).C_n_b;
  const Vector3 coriolis = 2.0 * trajectory.earth().omega_ie_n.cross((C_T - C_0) * kLeverArm);
  INFO("sum " << sum_n.transpose() << ", Coriolis closed form " << coriolis.transpose());
  CHECK(coriolis.norm() > 1e-5);  // what the check resolves: 0.25 ug over the run's seconds
  CHECK((sum_n - coriolis).cwiseAbs().maxCoeff() < kCoriolisTolerance);
}
