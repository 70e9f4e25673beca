// Noise terms recovered from simulated data: a 2-hour static recording of the turntable simulator
// (white noise and a Gauss-Markov gyro bias), the dwells of a run with rotations, and an exactly
// discretised rate random walk; terms absent from the data must land in "not identified".
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "sinscal/mechanization/units.hpp"
#include "sinscal/noise/imu_noise.hpp"
#include "sinscal/simulator/random.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;
using namespace sinscal::noise;

namespace {

using sinscal::units::kPi;
using sinscal::units::kDeg;
using sinscal::units::kDegPerHour;
using sinscal::units::kMicroG;
// A correct estimate lies within 3 of its stated 1-sigma with probability 99.7 % (fixed seeds).
constexpr double kSigmas = 3.0;

TurntableSequence static_sequence(double rate_hz, std::vector<TurntableStep> steps) {
  TurntableSequence q;
  q.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  q.rate_hz = rate_hz;
  q.steps = std::move(steps);
  return q;
}

/// The spec of the tests: ARW 0.003 deg/sqrt(h), VRW 15 ug/sqrt(Hz), deterministic errors of a
/// navigation-grade IMU (constant: invisible to the Allan variance).
ImuSpec test_spec() {
  ImuSpec spec;
  spec.gyro.fixed.bias = Vector3(0.01, -0.02, 0.015) * kDegPerHour;
  spec.gyro.fixed.scale_factor_error = Vector3(20e-6, -30e-6, 10e-6);
  spec.accelerometer.fixed.bias = Vector3(50e-6, -30e-6, 80e-6) * 9.80665;
  spec.gyro_noise.white_noise_density = 0.003 * kDeg / 60.0;
  spec.accelerometer_noise.white_noise_density = 15.0 * kMicroG;
  return spec;
}

std::vector<ImuSample> simulate(const TurntableSequence& sequence, const ImuSpec& spec, std::uint64_t seed) {
  const TurntableTrajectory trajectory(sequence);
  const TurntableSimulator simulator(trajectory, draw_parameters(spec, seed), spec, SimulationOptions{true, seed, {}});
  std::vector<ImuSample> samples;
  samples.reserve(trajectory.sample_count());
  simulator.run([&](const ImuSample& s) { samples.push_back(s); }, {});
  return samples;
}

/// AVAR of white noise N plus a first-order Gauss-Markov process (stationary sigma s, correlation
/// time T): N^2 / tau + (2 s^2 T / tau) (1 - T / (2 tau) (3 - 4 e^{-tau/T} + e^{-2 tau/T}))
/// (IEEE Std 952-1997 eq. C.17 with q_c^2 = 2 s^2 / T).
double analytic_avar(double tau, double N, double s, double T) {
  const double x = tau / T;
  const double gauss_markov =
      s > 0.0 ? 2.0 * s * s * T / tau * (1.0 - (3.0 - 4.0 * std::exp(-x) + std::exp(-2.0 * x)) / (2.0 * x)) : 0.0;
  return N * N / tau + gauss_markov;
}

/// 1847 s at 100 Hz of an accelerometer channel: white noise N plus quantisation noise of the
/// integrated output (IEEE Std 952 C.2: the velocity read out with a uniform error e_k, increments
/// x_k = v_k + e_k - e_{k-1}, AVAR = 3 Q^2 / tau^2, Q = q / sqrt(12)) dominating up to 30 s. Beyond
/// 30 s the white noise shows only in clusters too few to determine a slope. The Allan curve.
constexpr double kQuantisedDt = 0.01;        // [s]
constexpr double kQuantisedN = 5.0 * kMicroG;  // [m/s^1.5]
std::vector<AllanPoint> quantised_white_noise_curve(std::uint64_t seed) {
  const double crossing = 30.0;                             // [s] where 3 Q^2 / tau^2 = N^2 / tau
  const double Q = kQuantisedN * std::sqrt(crossing / 3.0);  // [m/s]
  const double q = Q * std::sqrt(12.0);                     // read-out quantum [m/s]
  NormalSampler normal(seed, RandomStream::accelerometer_white);
  std::vector<double> x(184700);
  double previous_error = 0.0;
  for (double& v : x) {
    const double error = q * (normal.uniform() - 0.5);
    v = kQuantisedN * std::sqrt(kQuantisedDt) * normal() + error - previous_error;
    previous_error = error;
  }
  const std::vector<Dwell> dwells = {{0, x.size()}};
  return allan_deviation(x, kQuantisedDt, dwells, cluster_sizes(dwells, AllanConfig{}));
}

}  // namespace

TEST_CASE("2-hour static simulation: ARW, VRW and a Gauss-Markov bias instability recovered", "[noise][slow]") {
  // 20 Hz keeps the test fast (144 000 samples); the terms read at tau >= 1 s do not depend on the rate.
  const double rate_hz = 20.0;
  ImuSpec spec = test_spec();
  const double gm_sigma = 0.3 * kDegPerHour;  // Gauss-Markov bias: stationary 1-sigma
  const double gm_time = 100.0;               // its correlation time [s]
  spec.gyro_noise.bias_instability = gm_sigma;
  spec.gyro_noise.bias_correlation_time = gm_time;
  const std::vector<ImuSample> samples = simulate(static_sequence(rate_hz, {TurntableStep::dwell(7200.0)}), spec, 7);
  const ImuNoise result = analyse_imu_noise(samples, 1.0 / rate_hz);
  REQUIRE(result.dwells.size() == 1);
  CHECK(result.dwells[0].size() == samples.size());

  // The flat point of the true curve: the maximum of the analytic AD over the Gauss-Markov hump.
  const double N_gyro = spec.gyro_noise.white_noise_density;
  double tau_peak = 0.0, ad_peak = 0.0;
  for (double tau = 0.5 * gm_time; tau < 10.0 * gm_time; tau *= 1.001) {
    const double ad = std::sqrt(analytic_avar(tau, N_gyro, gm_sigma, gm_time));
    if (ad > ad_peak) {
      ad_peak = ad;
      tau_peak = tau;
    }
  }
  const double bias_instability_true = ad_peak / kBiasInstabilityFactor;

  for (std::size_t axis = 0; axis < 3; ++axis) {
    INFO("axis " << axis);
    const ChannelNoise& gyro = result.terms[axis];
    const ChannelNoise& accel = result.terms[3 + axis];
    REQUIRE(gyro.white_noise.identified);
    REQUIRE(accel.white_noise.identified);
    CHECK(std::abs(gyro.white_noise.value / N_gyro - 1.0) < kSigmas * gyro.white_noise.relative_sigma);
    CHECK(std::abs(accel.white_noise.value / spec.accelerometer_noise.white_noise_density - 1.0) <
          kSigmas * accel.white_noise.relative_sigma);
    REQUIRE(gyro.bias_instability.identified);
    CHECK(std::abs(gyro.bias_instability.value / bias_instability_true - 1.0) <
          kSigmas * gyro.bias_instability.relative_sigma);
    // Read on the hump of the true curve (within a factor 2 of its peak at 1.89 T).
    CHECK(gyro.bias_instability.tau_read > tau_peak / 2.0);
    CHECK(gyro.bias_instability.tau_read < tau_peak * 2.0);
    // Not in the data: a rate random walk (the Gauss-Markov bias falls off after its hump), and the
    // accelerometers' bias instability and random walk (white noise only).
    CHECK_FALSE(gyro.random_walk.identified);
    CHECK_FALSE(accel.bias_instability.identified);
    CHECK_FALSE(accel.random_walk.identified);
    // Upper bounds: at least what the true curve implies (white noise only: K, B of the AD at the
    // longest cluster within the estimate's scatter there).
    const AllanPoint& last = result.curves[3 + axis].back();
    CHECK(accel.bias_instability.value > 0.0);
    const double k = FitConfig{}.consistency_sigmas;  // each point's bound is raised by k of its sigma
    CHECK(accel.random_walk.value <= last.deviation * std::sqrt(3.0 / last.tau) * (1.0 + k * last.relative_sigma) *
                                         (1.0 + 1e-12));
  }
}

TEST_CASE("a run with rotations: dwells detected inside the true ones, noise from the dwells only", "[noise][slow]") {
  const double rate_hz = 20.0;
  const std::vector<TurntableStep> steps = {
      TurntableStep::dwell(600.0),
      TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, 10 * kDeg),
      TurntableStep::dwell(600.0),
      TurntableStep::rotate(RotationAxis::y, RotationFrame::body, -180 * kDeg, 20 * kDeg, 20 * kDeg),
      TurntableStep::dwell(600.0),
      TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, 90 * kDeg, 5 * kDeg),
      TurntableStep::dwell(600.0)};
  const TurntableSequence sequence = static_sequence(rate_hz, steps);
  const ImuSpec spec = test_spec();
  const std::vector<ImuSample> samples = simulate(sequence, spec, 3);
  const ImuNoise result = analyse_imu_noise(samples, 1.0 / rate_hz);

  const TurntableTrajectory trajectory(sequence);
  std::vector<const TurntableSegment*> true_dwells;
  for (const TurntableSegment& s : trajectory.segments()) {
    if (!s.rotating) true_dwells.push_back(&s);
  }
  REQUIRE(result.dwells.size() == true_dwells.size());
  // Detected dwells lie inside the true ones, short by at most two 1-s blocks at an end next to a turn
  // (the block that straddles the turn and the edge block dropped).
  const std::size_t kMaxShortfall = static_cast<std::size_t>(2 * rate_hz);
  for (std::size_t d = 0; d < true_dwells.size(); ++d) {
    const std::size_t true_begin = true_dwells[d]->sample_begin;  // samples (begin, end] = indices [begin, end)
    const std::size_t true_end = true_dwells[d]->sample_end;
    CHECK(result.dwells[d].begin >= true_begin);
    CHECK(result.dwells[d].end <= true_end);
    CHECK(result.dwells[d].begin <= true_begin + (d == 0 ? 0 : kMaxShortfall));
    CHECK(result.dwells[d].end + (d + 1 == true_dwells.size() ? 0 : kMaxShortfall) >= true_end);
  }
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const ChannelNoise& gyro = result.terms[axis];
    const ChannelNoise& accel = result.terms[3 + axis];
    REQUIRE(gyro.white_noise.identified);
    REQUIRE(accel.white_noise.identified);
    CHECK(std::abs(gyro.white_noise.value / spec.gyro_noise.white_noise_density - 1.0) <
          kSigmas * gyro.white_noise.relative_sigma);
    CHECK(std::abs(accel.white_noise.value / spec.accelerometer_noise.white_noise_density - 1.0) <
          kSigmas * accel.white_noise.relative_sigma);
  }
}

TEST_CASE("a rate random walk alone: K recovered, white noise and bias instability not identified", "[noise]") {
  // Increments of a continuous random walk of the rate, integrated exactly over each sample interval
  // (jointly normal: dB ~ N(0, K^2 dt), integral of B = r dt + dB dt / 2 + K sqrt(dt^3 / 12) z), so
  // AVAR = K^2 tau / 3 at every cluster (IEEE Std 952 eq. C.12); a white noise far below it.
  const double dt = 1.0;
  const double K = 1e-6;        // [u/s^1.5]
  const double N_white = 1e-9;  // [u/sqrt(s)]: AVAR crossing at sqrt(3) N / K = 0.0017 s < dt
  NormalSampler normal(17, RandomStream::gyro_white);
  std::vector<double> x(100000);
  double rate = 0.0;
  for (double& v : x) {
    const double dB = K * std::sqrt(dt) * normal();
    v = rate * dt + dB * dt / 2.0 + K * std::sqrt(dt * dt * dt / 12.0) * normal() + N_white * std::sqrt(dt) * normal();
    rate += dB;
  }
  const std::vector<Dwell> dwells = {{0, x.size()}};
  const std::vector<AllanPoint> curve = allan_deviation(x, dt, dwells, cluster_sizes(dwells, AllanConfig{}));
  const ChannelNoise terms = fit_noise_terms(curve);
  REQUIRE(terms.random_walk.identified);
  CHECK(std::abs(terms.random_walk.value / K - 1.0) < kSigmas * terms.random_walk.relative_sigma);
  CHECK_FALSE(terms.white_noise.identified);
  CHECK_FALSE(terms.bias_instability.identified);
  // The bounds hold the truth: N <= min AD sqrt(tau).
  CHECK(terms.white_noise.value >= N_white);
}

TEST_CASE("white noise hidden by quantisation in a short recording is not identified, its bound holds", "[noise]") {
  const ChannelNoise terms = fit_noise_terms(quantised_white_noise_curve(23));
  CHECK_FALSE(terms.white_noise.identified);
  CHECK(terms.white_noise.value >= kQuantisedN);  // N <= min AD sqrt(tau) (1 + k r)
  CHECK_FALSE(terms.bias_instability.identified);
  CHECK_FALSE(terms.random_walk.identified);
}

TEST_CASE("the upper bound of a term not identified holds the truth over seeds, the raw minimum does not",
          "[noise]") {
  // The quantisation case above over 20 seeds: the white noise shows only beyond 30 s, in clusters
  // too few to determine a slope, so it is bounded, never identified. The bound is
  // min AD sqrt(tau) (1 + k r); the raw min AD sqrt(tau) is the lowest of many noisy points.
  constexpr int kSeeds = 20;
  // A point's bound is below the truth with probability about 0.1 % at k = 3 (one-sided); the
  // minimum over some ten determined points: at most 1 of 20 seeds may miss.
  constexpr int kMaxMissedSeeds = 1;
  const double N = kQuantisedN;
  int missed = 0;
  int raw_missed = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const std::vector<AllanPoint> curve = quantised_white_noise_curve(static_cast<std::uint64_t>(100 + seed));
    const ChannelNoise terms = fit_noise_terms(curve);
    INFO("seed " << seed);
    CHECK_FALSE(terms.white_noise.identified);
    if (terms.white_noise.value < N) ++missed;
    double raw = std::numeric_limits<double>::infinity();
    for (const AllanPoint& p : curve) raw = std::min(raw, p.deviation * std::sqrt(p.tau));
    if (raw < N) ++raw_missed;
  }
  INFO("bound below the truth in " << missed << " seeds, the raw minimum in " << raw_missed);
  CHECK(missed <= kMaxMissedSeeds);
  // The case is one where the inflation matters (else this test shows nothing about it).
  CHECK(raw_missed > kMaxMissedSeeds);
}

TEST_CASE("white noise through the sensor's own output filter: its start is left out, N identified", "[noise]") {
  // Rate samples of a white noise N through a first-order low-pass of time constant T = 0.3 dt
  // (y_k = a y_(k-1) + (1 - a) w_k, a = exp(-dt / T)): unit gain at low frequency, so AVAR -> N^2 / tau
  // for tau >> T, but below it at tau of a few samples (a Gauss-Markov process, IEEE Std 952 eq. C.17:
  // AVAR ~ N^2 / tau (1 - 3 T / (2 tau)) for tau >> T). xsens's gyros read 8 % low at one sample.
  const double dt = 0.01;
  const double T = 0.3 * dt;
  const double N = 1e-4;  // [u/sqrt(s)]
  const double a = std::exp(-dt / T);
  NormalSampler normal(29, RandomStream::gyro_white);
  std::vector<double> x(200000);
  double y = 0.0;
  for (double& v : x) {
    y = a * y + (1.0 - a) * N / std::sqrt(dt) * normal();
    v = y * dt;  // the increment of one sample interval
  }
  const std::vector<Dwell> dwells = {{0, x.size()}};
  const std::vector<AllanPoint> curve = allan_deviation(x, dt, dwells, cluster_sizes(dwells, AllanConfig{}));
  // The case shows the filter: the first point reads below the truth by more than 3 of its sigma.
  REQUIRE(curve.front().deviation * std::sqrt(curve.front().tau) < N * (1.0 - kSigmas * curve.front().relative_sigma));
  const ChannelNoise terms = fit_noise_terms(curve);
  REQUIRE(terms.white_noise.identified);
  CHECK(terms.white_noise.tau_begin > curve.front().tau);
  // What the filter still takes from AD sqrt(tau) where the fit begins (the expansion above).
  const double filter_deficit = 1.0 - std::sqrt(1.0 - 1.5 * T / terms.white_noise.tau_begin);
  INFO("N " << terms.white_noise.value / N << " N from " << terms.white_noise.tau_begin << " s, deficit " << filter_deficit);
  CHECK(std::abs(terms.white_noise.value / N - 1.0) < kSigmas * terms.white_noise.relative_sigma + filter_deficit);
}

TEST_CASE("dwells found when the turns take most of the run", "[noise]") {
  // 2 x 60 s of dwell around a 300 s turn at 1.2 deg/s: the median block turns, the ceiling of the
  // data-derived threshold (1 deg/s) still keeps the turn out.
  const double rate_hz = 20.0;
  const TurntableSequence sequence = static_sequence(
      rate_hz, {TurntableStep::dwell(60.0), TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, 360 * kDeg, 1.2 * kDeg),
                TurntableStep::dwell(60.0)});
  const std::vector<ImuSample> samples = simulate(sequence, test_spec(), 5);
  const std::vector<Dwell> dwells = detect_dwells(samples, 1.0 / rate_hz);
  REQUIRE(dwells.size() == 2);
  CHECK(dwells[0].begin == 0);
  CHECK(dwells[0].end <= static_cast<std::size_t>(60 * rate_hz));
  CHECK(dwells[0].end + static_cast<std::size_t>(2 * rate_hz) >= static_cast<std::size_t>(60 * rate_hz));
  CHECK(dwells[1].begin >= static_cast<std::size_t>(360 * rate_hz));
  CHECK(dwells[1].end == samples.size());
}
