// Simulated turntable runs for the calibrator tests, held in memory (the tests exercise the
// library, not the files): a multi-position sequence built in code, the simulator of
// simulator/, and in-memory sources for calibrate().
#pragma once

#include <cmath>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/vector_sources.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

namespace sinscal::test {

using sinscal::units::kPi;
using sinscal::units::kDeg;
using sinscal::units::kArcsec;
using sinscal::units::kDegPerHour;
using sinscal::units::kMicroG;
using sinscal::units::kPpm;

/// A compact multi-position sequence: 18 rotations of 90 deg at 10 deg/s about body axes (x, y and
/// z in turn, each axis flipped through +-g), `dwell_s` at each of the 19 positions.
inline TurntableSequence multi_position_sequence(double dwell_s) {
  TurntableSequence seq;
  seq.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  seq.rate_hz = 100.0;
  const double rate = 10.0 * kDeg;
  const RotationAxis X = RotationAxis::x;
  const RotationAxis Y = RotationAxis::y;
  const RotationAxis Z = RotationAxis::z;
  const std::vector<std::pair<RotationAxis, double>> rotations = {
      {X, 90}, {X, 90}, {X, 90}, {X, 90}, {Y, 90}, {Y, 90}, {Y, 90}, {Y, 90}, {X, 90},
      {Z, 90}, {Z, 90}, {Z, 90}, {Z, 90}, {X, -90}, {Y, 90}, {Z, 90}, {Y, -90}, {Z, -90}};
  seq.steps.push_back(TurntableStep::dwell(dwell_s));
  for (const auto& [axis, angle] : rotations) {
    seq.steps.push_back(TurntableStep::rotate(axis, RotationFrame::body, angle * kDeg, rate));
    seq.steps.push_back(TurntableStep::dwell(dwell_s));
  }
  return seq;
}

/// A navigation-grade IMU: truth drawn from 1-sigma values.
inline ImuSpec navigation_grade_spec() {
  ImuSpec spec;
  const auto triad = [](double bias, double scale, double installation) {
    TriadErrorSpec t;
    t.sigma.bias = Vector3::Constant(bias);
    t.sigma.scale_factor_error = Vector3::Constant(scale);
    for (const auto& [i, j] : kInstallationEntries) t.sigma.installation(i, j) = installation;
    return t;
  };
  spec.gyro = triad(0.01 * kDegPerHour, 30 * kPpm, 30 * kArcsec);
  spec.accelerometer = triad(50 * kMicroG, 30 * kPpm, 30 * kArcsec);
  spec.gyro_noise.white_noise_density = 0.001 * kDeg / 60.0;  // 0.001 deg/sqrt(h)
  spec.accelerometer_noise.white_noise_density = 5 * kMicroG; // 5 ug/sqrt(Hz)
  spec.reference_attitude_noise = 2 * kArcsec;
  return spec;
}

struct SimulatedRun {
  ImuParameters truth;
  std::vector<ImuSample> imu;
  std::vector<ReferenceSample> reference;
};

inline SimulatedRun simulate_run(const TurntableSequence& sequence, const ImuSpec& spec, std::uint64_t seed,
                                 bool noise = true) {
  const TurntableTrajectory trajectory(sequence);
  SimulatedRun run;
  run.truth = draw_parameters(spec, seed);
  SimulationOptions options;
  options.seed = seed;
  options.noise = noise;
  const TurntableSimulator simulator(trajectory, run.truth, spec, options);
  run.imu.reserve(trajectory.sample_count());
  simulator.run([&](const ImuSample& s) { run.imu.push_back(s); },
                [&](const ReferenceSample& s) { run.reference.push_back(s); });
  return run;
}

inline CalibrationResult calibrate_run(const SimulatedRun& run, const CalibrationConfig& config) {
  VectorImuSource imu(run.imu);
  VectorReferenceSource reference(run.reference);
  return calibrate(config, imu, reference);
}

/// Parameter error (estimate - truth) in the result's state coordinates (parameters only; the
/// real-data terms' groups against `extra_truth`).
inline Eigen::VectorXd parameter_error(const CalibrationResult& result, const ImuParameters& truth,
                                       const ImuExtraErrors& extra_truth = ImuExtraErrors{}) {
  const StateLayout& layout = result.layout;
  Eigen::VectorXd error(layout.parameter_size());
  const auto block_error = [&](const TriadStateBlock& block, const TriadErrors& estimate, const TriadErrors& t) {
    // Truth projected on the model's states (least squares; exact for modelled entries).
    const Eigen::VectorXd theta_true = block.J_param_state.colPivHouseholderQr().solve(pack(t));
    const Eigen::VectorXd theta_est = block.J_param_state.colPivHouseholderQr().solve(pack(estimate));
    error.segment(block.offset - NavIdx::size, block.size) = theta_est - theta_true;
  };
  block_error(layout.gyro(), result.estimate.gyro, truth.gyro);
  block_error(layout.accelerometer(), result.estimate.accelerometer, truth.accelerometer);
  Eigen::VectorXd extra_error = Eigen::VectorXd::Zero(layout.size());
  imu_extra_to_state(layout, result.extra_estimate, extra_error);
  Eigen::VectorXd extra_true = Eigen::VectorXd::Zero(layout.size());
  imu_extra_to_state(layout, extra_truth, extra_true);
  const int g0 = layout.groups_offset();
  error.tail(layout.groups_size()) = (extra_error - extra_true).segment(g0, layout.groups_size());
  return error;
}

}  // namespace sinscal::test
