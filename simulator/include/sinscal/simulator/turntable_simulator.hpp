// The turntable simulator: ideal increments of a sequence (ideal_increments.hpp) passed through the
// docs/formats.md section 2 sensor model with the true errors, plus the random processes of the spec:
//   dtheta_meas = measure_increment(gyro, dtheta_b, dt) + b_gm,g dt + ARW sqrt(dt) w
//   dv_meas     = measure_increment(accelerometer, dv_b, dt) + b_gm,a dt + VRW sqrt(dt) w
//   q_ref       = exp(n) q_n_b,  n ~ N(0, sigma_ref^2 I) per axis, white (n in the n frame)
// with w ~ N(0, I) white per sample and b_gm a first-order Gauss-Markov bias, discretised exactly:
//   b_k = phi b_{k-1} + sigma sqrt(1 - phi^2) w_k,  phi = exp(-dt / tau),  b_0 ~ N(0, sigma^2)
// (Maybeck 1979 sec. 4.9; Groves 2013 sec. 4.4.3), its contribution to sample k being b_k dt.
// With noise off every random process is zero; the (possibly drawn) deterministic errors stay.
//
// Output streams sample by sample to callbacks: memory does not grow with the run length.
// Deterministic: every random process has its own stream (random.hpp) seeded from `seed`.
#pragma once

#include <cstdint>
#include <functional>

#include "sinscal/mechanization/imu_sample.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"
#include "sinscal/mechanization/turntable.hpp"
#include "sinscal/simulator/ideal_increments.hpp"
#include "sinscal/simulator/imu_spec.hpp"

namespace sinscal {

struct SimulationOptions {
  bool noise = true;        // false: no white noise, no bias instability, no reference noise
  std::uint64_t seed = 1;   // seed of every random stream
  IncrementTolerance tolerance;  // of the ideal increments
};

/// Called with (samples done, samples total) every `progress_interval` samples and at the end.
using ProgressCallback = std::function<void(std::size_t, std::size_t)>;
using ImuSink = std::function<void(const ImuSample&)>;
using ReferenceSink = std::function<void(const ReferenceSample&)>;

class TurntableSimulator {
 public:
  /// `truth` are the true errors (usually draw_parameters(spec, seed)); the spec gives the noise.
  /// The trajectory must outlive the simulator. Throws std::invalid_argument on a bad spec.
  TurntableSimulator(const TurntableTrajectory& trajectory, const ImuParameters& truth, const ImuSpec& spec,
                     SimulationOptions options = {});

  /// Runs the whole sequence once: imu_sink gets samples 1..N (t = k dt) in order; reference_sink
  /// gets t = 0 and then every reference_decimation-th sample time. Either sink may be empty.
  void run(const ImuSink& imu_sink, const ReferenceSink& reference_sink, const ProgressCallback& progress = {},
           std::size_t progress_interval = 100000) const;

  const ImuParameters& truth() const { return truth_; }

 private:
  const TurntableTrajectory* trajectory_;
  ImuParameters truth_;
  ImuSpec spec_;
  SimulationOptions options_;
};

}  // namespace sinscal
