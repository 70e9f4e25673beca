// Two properties of the simulator's real-data path (ExtraSensorIntegrator) against closed forms:
//   1. each sample covers exactly its nominal interval dt (not a difference of rounded absolute
//      times): late in a long static run an increment is the constant rate times dt to round-off;
//   2. the gyro g-sensitivity senses the specific force at the IMU point, including the impulse
//      Delta omega x r_t of an instant rotation's rate jump (int omega_dot x r_t over the window).
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
// RKF78 integrates a constant integrand exactly up to round-off; a few ulp of the increment.
constexpr double kStaticRelative = 1e-14;
// The two rest windows around the start's jump differ only by round-off of O(1e-8 rad) increments.
constexpr double kImpulseRelative = 1e-9;
// At the stop the smooth part is extrapolated linearly from the two rotating windows before it: the
// residual is G g omega^2 dt^3 ~ 6e-13 rad, 1e-4 of the 7e-9 rad impulse.
constexpr double kExtrapolatedImpulseRelative = 1e-3;
const Vector3 kTableLeverArm(0.1, -0.05, 0.2);  // [m]

TurntableSequence sequence(double rate_hz, std::vector<TurntableStep> steps) {
  TurntableSequence q;
  q.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  q.rate_hz = rate_hz;
  q.steps = std::move(steps);
  return q;
}

std::vector<ImuSample> simulate(const TurntableTrajectory& trajectory, const ImuSpec& spec) {
  SimulationOptions options;
  options.noise = false;
  std::vector<ImuSample> samples;
  samples.reserve(trajectory.sample_count());
  TurntableSimulator(trajectory, ImuParameters{}, spec, options)
      .run([&](const ImuSample& s) { samples.push_back(s); }, nullptr);
  return samples;
}
}  // namespace

TEST_CASE("simulator real-data path: a sample late in a long run covers exactly dt", "[simulator][cross_check]") {
  // 20000 s at 10 Hz: t ~ 2e4 s, where consecutive time stamps differ from dt by up to ulp(t) = 3.6e-12 s,
  // 3.6e-11 of dt.
  const TurntableTrajectory trajectory(sequence(10.0, {TurntableStep::dwell(20000.0)}));
  ImuSpec spec;
  spec.table_lever_arm = kTableLeverArm;  // turns the real-data path on
  const std::vector<ImuSample> samples = simulate(trajectory, spec);
  const double dt = trajectory.sample_interval();
  const TurntableKinematics k = trajectory.at(1000.0);  // at rest: every instant the same
  const Vector3 omega = k.omega_ib_b;
  const Vector3 f_imu = k.f_ib_b + omega.cross(omega.cross(kTableLeverArm));
  double worst_dv = 0.0;
  double worst_dtheta = 0.0;
  for (std::size_t i = samples.size() - 2000; i < samples.size(); ++i) {
    worst_dv = std::max(worst_dv, (samples[i].dv - f_imu * dt).norm() / (f_imu * dt).norm());
    worst_dtheta = std::max(worst_dtheta, (samples[i].dtheta - omega * dt).norm() / (omega * dt).norm());
  }
  INFO("largest relative error: dv " << worst_dv << ", dtheta " << worst_dtheta);
  CHECK(worst_dv < kStaticRelative);
  CHECK(worst_dtheta < kStaticRelative);
}

TEST_CASE("simulator real-data path: the gyro g-sensitivity sees the lever arm's impulse at a rate jump",
          "[simulator][cross_check]") {
  const double rate = 10.0 * kDeg;
  const TurntableTrajectory trajectory(
      sequence(100.0, {TurntableStep::dwell(1.0), TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 20 * kDeg, rate),
                       TurntableStep::dwell(1.0)}));
  ImuSpec without;
  without.table_lever_arm = kTableLeverArm;
  ImuSpec with = without;
  with.extra.gyro_g_sensitivity << 2e-6, 1e-6, -3e-6, 0.5e-6, 4e-6, 1e-6, -1e-6, 2e-6, 3e-6;  // [rad/s per m/s^2]
  const std::vector<ImuSample> a = simulate(trajectory, without);
  const std::vector<ImuSample> b = simulate(trajectory, with);
  // With zero SPEC errors the difference of the gyro outputs is G int f_imu over each window.
  const auto g_part = [&](std::size_t i) { return Vector3(b[i].dtheta - a[i].dtheta); };
  // Sample k = 100 (index 99) ends at the start of the rotation (t = 1 s), k = 300 at its end
  // (t = 3 s): each window holds a jump. k = 99 is a rest window like k = 100's smooth part; at the
  // stop the smooth part of k = 300 is extrapolated from the rotating samples k = 298 and 299.
  const Vector3 jump(rate, 0.0, 0.0);  // omega_nb_b jumps by the rate about body x
  const Vector3 expected_start = with.extra.gyro_g_sensitivity * jump.cross(kTableLeverArm);
  const Vector3 start = g_part(99) - g_part(98);
  const Vector3 stop = g_part(299) - (2.0 * g_part(298) - g_part(297));
  INFO("start impulse " << start.transpose() << ", stop " << stop.transpose() << ", expected +-"
                        << expected_start.transpose());
  CHECK((start - expected_start).norm() < kImpulseRelative * expected_start.norm());
  CHECK((stop + expected_start).norm() < kExtrapolatedImpulseRelative * expected_start.norm());
}
