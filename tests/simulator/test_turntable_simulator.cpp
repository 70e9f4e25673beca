// The simulator: the sensor model on the ideal increments, the noise statistics, determinism.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kDeg;
using sinscal::units::kDegPerHour;
// measure_increment() of the same ideal increment: identical code path, so bit-identical.
constexpr double kExact = 0.0;
// compensate(measure(x)) = x up to round-off of the O(1e-3 rad) / O(0.1 m/s) increments (a few ulp).
constexpr double kAngleRoundOff = 1e-18;     // [rad]
constexpr double kVelocityRoundOff = 1e-16;  // [m/s]
// Quaternions from products of unit quaternions: a few ulp.
constexpr double kAttitudeRoundOff = 1e-15;  // [rad]
// Reference times are k / rate_hz: multiples of 0.1 s up to the ulp of t (< 1e-12).
constexpr double kTimeGrid = 1e-9;  // [-] fraction of a reference interval

TurntableSequence short_sequence() {
  TurntableSequence q;
  q.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  q.rate_hz = 100.0;
  q.steps = {TurntableStep::dwell(20.0), TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, 10 * kDeg),
             TurntableStep::dwell(20.0), TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, 90 * kDeg, 10 * kDeg, 10 * kDeg),
             TurntableStep::dwell(10.0)};
  return q;
}

ImuSpec navigation_grade() {
  ImuSpec spec;
  spec.gyro.fixed.bias = Vector3(0.01, -0.02, 0.015) * kDegPerHour;
  spec.gyro.fixed.scale_factor_error = Vector3(20e-6, -30e-6, 10e-6);
  spec.gyro.fixed.installation << 0, -1e-4, 2e-4, 3e-4, 0, -1e-4, -2e-4, 1e-4, 0;
  spec.accelerometer.fixed.bias = Vector3(50e-6, -30e-6, 80e-6) * 9.80665;
  spec.accelerometer.fixed.scale_factor_error = Vector3(40e-6, 20e-6, -50e-6);
  spec.accelerometer.fixed.installation << 0, 1e-4, -2e-4, 0, 0, 1e-4, 0, 0, 0;  // lower-left: not symmetric
  spec.gyro_noise.white_noise_density = 0.001 * kDeg / 60.0;            // 0.001 deg/sqrt(h)
  spec.accelerometer_noise.white_noise_density = 5e-6 * 9.80665;        // 5 ug/sqrt(Hz)
  spec.reference_attitude_noise = 2.0 / 3600.0 * kDeg;                  // 2 arcsec
  return spec;
}

struct Recorded {
  std::vector<ImuSample> imu;
  std::vector<ReferenceSample> reference;
};

Recorded record(const TurntableSimulator& simulator) {
  Recorded r;
  simulator.run([&](const ImuSample& s) { r.imu.push_back(s); }, [&](const ReferenceSample& s) { r.reference.push_back(s); });
  return r;
}
}  // namespace

TEST_CASE("without noise the output is exactly the sensor model of the ideal increments", "[simulator]") {
  const TurntableTrajectory trajectory(short_sequence());
  const ImuSpec spec = navigation_grade();
  const ImuParameters truth = draw_parameters(spec, 7);
  const TurntableSimulator simulator(trajectory, truth, spec, SimulationOptions{false, 7, {}});
  const Recorded r = record(simulator);
  REQUIRE(r.imu.size() == trajectory.sample_count());
  REQUIRE(r.reference.size() == trajectory.sample_count() + 1);
  const IdealIncrementIntegrator integrator(trajectory);
  double worst = 0.0;
  for (std::size_t k = 1; k <= trajectory.sample_count(); k += 13) {
    const IdealIncrement ideal = integrator.sample(k);
    const ImuSample& s = r.imu[k - 1];
    CHECK(s.t == ideal.t);
    worst = std::max(worst, (s.dtheta - measure_increment(truth.gyro, ideal.dtheta_b, 0.01)).cwiseAbs().maxCoeff());
    worst = std::max(worst, (s.dv - measure_increment(truth.accelerometer, ideal.dv_b, 0.01)).cwiseAbs().maxCoeff());
  }
  CHECK(worst == kExact);
  // The compensation recovers the ideal increments (round-off of O(0.1) quantities).
  const IdealIncrement ideal = integrator.sample(2500);
  CHECK((compensate_increment(truth.gyro, r.imu[2499].dtheta, 0.01) - ideal.dtheta_b).norm() < kAngleRoundOff);
  CHECK((compensate_increment(truth.accelerometer, r.imu[2499].dv, 0.01) - ideal.dv_b).norm() < kVelocityRoundOff);
  // The reference is the true attitude.
  for (const std::size_t k : {std::size_t{0}, std::size_t{2500}, trajectory.sample_count()}) {
    const ReferenceSample& ref = r.reference[k];
    CHECK(ref.t == trajectory.sample_time(k));
    CHECK(ref.q_n_b.angularDistance(trajectory.at(ref.t).q_n_b) < kAttitudeRoundOff);
    CHECK(ref.q_n_b.w() >= 0.0);
  }
  // Fixed spec values are used as they are.
  CHECK(truth.gyro.bias == spec.gyro.fixed.bias);
  CHECK(truth.accelerometer.installation == spec.accelerometer.fixed.installation);
}

TEST_CASE("white noise has the ARW/VRW sigma per sample (chi-square band, fixed seed)", "[simulator][slow]") {
  TurntableSequence q = short_sequence();
  q.steps = {TurntableStep::dwell(300.0)};  // 30000 samples
  const TurntableTrajectory trajectory(q);
  ImuSpec spec;
  spec.gyro_noise.white_noise_density = 0.01 * kDeg / 60.0;
  spec.accelerometer_noise.white_noise_density = 50e-6 * 9.80665;
  spec.reference_attitude_noise = 10.0 / 3600.0 * kDeg;
  const ImuParameters truth = draw_parameters(spec, 3);
  const Recorded noisy = record(TurntableSimulator(trajectory, truth, spec, SimulationOptions{true, 3, {}}));
  const Recorded clean = record(TurntableSimulator(trajectory, truth, spec, SimulationOptions{false, 3, {}}));
  const double n = static_cast<double>(noisy.imu.size());
  Vector3 ss_gyro = Vector3::Zero();
  Vector3 ss_accel = Vector3::Zero();
  for (std::size_t k = 0; k < noisy.imu.size(); ++k) {
    ss_gyro += (noisy.imu[k].dtheta - clean.imu[k].dtheta).cwiseAbs2();
    ss_accel += (noisy.imu[k].dv - clean.imu[k].dv).cwiseAbs2();
  }
  Vector3 ss_ref = Vector3::Zero();
  for (std::size_t k = 0; k < noisy.reference.size(); ++k) {
    const Vector3 e = quat_log(noisy.reference[k].q_n_b * clean.reference[k].q_n_b.conjugate());
    ss_ref += e.cwiseAbs2();
  }
  // sum of squares / sigma^2 is chi-square with n dof: mean n, sigma sqrt(2n); band of 5 sigma.
  const double band = 5.0 * std::sqrt(2.0 * n);
  const double sigma_gyro = spec.gyro_noise.white_noise_density * std::sqrt(0.01);
  const double sigma_accel = spec.accelerometer_noise.white_noise_density * std::sqrt(0.01);
  const double sigma_ref = spec.reference_attitude_noise;
  for (int i = 0; i < 3; ++i) {
    CHECK(std::abs(ss_gyro(i) / (sigma_gyro * sigma_gyro) - n) < band);
    CHECK(std::abs(ss_accel(i) / (sigma_accel * sigma_accel) - n) < band);
    CHECK(std::abs(ss_ref(i) / (sigma_ref * sigma_ref) - (n + 1)) < band);
  }
}

TEST_CASE("Gauss-Markov bias instability: stationary sigma and correlation", "[simulator][slow]") {
  TurntableSequence q = short_sequence();
  q.rate_hz = 10.0;
  q.steps = {TurntableStep::dwell(20000.0)};  // 200000 samples, 200 correlation times
  const TurntableTrajectory trajectory(q);
  ImuSpec spec;
  spec.gyro_noise.bias_instability = 0.005 * kDegPerHour;
  spec.gyro_noise.bias_correlation_time = 100.0;
  const ImuParameters truth = draw_parameters(spec, 5);
  const Recorded noisy = record(TurntableSimulator(trajectory, truth, spec, SimulationOptions{true, 5, {}}));
  const Recorded clean = record(TurntableSimulator(trajectory, truth, spec, SimulationOptions{false, 5, {}}));
  const double dt = 0.1;
  double sum2 = 0.0;
  double lag = 0.0;
  const std::size_t lag_samples = 1000;  // one correlation time
  std::vector<double> b(noisy.imu.size());
  for (std::size_t k = 0; k < b.size(); ++k) {
    b[k] = (noisy.imu[k].dtheta.x() - clean.imu[k].dtheta.x()) / dt;
    sum2 += b[k] * b[k];
  }
  for (std::size_t k = lag_samples; k < b.size(); ++k) lag += b[k] * b[k - lag_samples];
  const double sigma2 = spec.gyro_noise.bias_instability * spec.gyro_noise.bias_instability;
  const double variance = sum2 / static_cast<double>(b.size());
  const double correlation = lag / static_cast<double>(b.size() - lag_samples) / variance;
  // ~200 independent correlation times: the variance estimate has ~10 % 1-sigma; 3 sigma band.
  constexpr double kVarianceBand = 0.3;
  // The lag-tau autocorrelation exp(-1) = 0.37 is estimated to ~0.07 (1-sigma) from 200 tau.
  constexpr double kCorrelationBand = 0.2;
  CHECK(std::abs(variance / sigma2 - 1.0) < kVarianceBand);
  CHECK(std::abs(correlation - std::exp(-1.0)) < kCorrelationBand);
}

TEST_CASE("same seed, same output, other seed, other noise and draws", "[simulator]") {
  const TurntableTrajectory trajectory(short_sequence());
  ImuSpec spec = navigation_grade();
  spec.gyro.sigma.bias = Vector3::Constant(0.01 * kDegPerHour);
  spec.accelerometer.sigma.installation << 0, 1e-4, 1e-4, 1e-4, 0, 1e-4, 1e-4, 1e-4, 0;
  spec.gyro_noise.bias_instability = 0.003 * kDegPerHour;
  spec.gyro_noise.bias_correlation_time = 300.0;
  const auto run = [&](std::uint64_t seed) {
    return record(TurntableSimulator(trajectory, draw_parameters(spec, seed), spec, SimulationOptions{true, seed, {}}));
  };
  const Recorded a = run(11);
  const Recorded b = run(11);
  const Recorded c = run(12);
  bool identical = a.imu.size() == b.imu.size();
  bool all_differ = true;
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    identical = identical && a.imu[k].dtheta == b.imu[k].dtheta && a.imu[k].dv == b.imu[k].dv;
    all_differ = all_differ && a.imu[k].dtheta != c.imu[k].dtheta;
  }
  CHECK(identical);
  CHECK(all_differ);
  const ImuParameters d11 = draw_parameters(spec, 11);
  const ImuParameters d12 = draw_parameters(spec, 12);
  CHECK(d11.gyro.bias == draw_parameters(spec, 11).gyro.bias);
  CHECK(d11.gyro.bias != d12.gyro.bias);
  CHECK(d11.accelerometer.installation.diagonal() == Vector3::Zero());
  CHECK(d11.accelerometer.installation(0, 1) != spec.accelerometer.fixed.installation(0, 1));
  // Undrawn terms stay at their fixed values.
  CHECK(d11.gyro.scale_factor_error == spec.gyro.fixed.scale_factor_error);
}

TEST_CASE("progress is reported and the reference can be decimated", "[simulator]") {
  const TurntableTrajectory trajectory(short_sequence());
  ImuSpec spec;
  spec.reference_decimation = 10;
  std::size_t references = 0;
  std::vector<std::size_t> progress;
  TurntableSimulator(trajectory, draw_parameters(spec, 1), spec)
      .run({}, [&](const ReferenceSample& s) {
        const double phase = std::fmod(s.t * 10.0, 1.0);
        CHECK(std::min(phase, 1.0 - phase) < kTimeGrid);
        ++references;
      }, [&](std::size_t done, std::size_t total) {
        CHECK(total == trajectory.sample_count());
        progress.push_back(done);
      }, 2000);
  CHECK(references == trajectory.sample_count() / 10 + 1);
  REQUIRE(!progress.empty());
  CHECK(progress.back() == trajectory.sample_count());
  CHECK(progress.front() == 2000);
}

TEST_CASE("bad specs are rejected", "[simulator]") {
  ImuSpec spec;
  spec.gyro.fixed.installation(1, 1) = 1e-3;
  CHECK_THROWS_WITH(validate(spec), Catch::Contains("zero diagonal"));
  spec = ImuSpec{};
  spec.accelerometer.sigma.bias(0) = -1.0;
  CHECK_THROWS_WITH(validate(spec), Catch::Contains("negative 1-sigma"));
  spec = ImuSpec{};
  spec.gyro_noise.bias_instability = 1e-6;
  CHECK_THROWS_WITH(validate(spec), Catch::Contains("correlation time"));
  spec = ImuSpec{};
  spec.reference_decimation = 0;
  CHECK_THROWS_WITH(validate(spec), Catch::Contains("decimation"));
}
