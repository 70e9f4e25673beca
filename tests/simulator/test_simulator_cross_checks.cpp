// Properties of the simulator's real-data path (ExtraSensorIntegrator) against closed forms:
//   1. each sample covers exactly its nominal interval dt (not a difference of rounded absolute
//      times): late in a long static run an increment is the constant rate times dt to round-off.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
// RKF78 integrates a constant integrand exactly up to round-off; a few ulp of the increment.
constexpr double kStaticRelative = 1e-14;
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
