// Deterministic random numbers for the simulator: the same seed gives the same numbers on every
// platform with IEEE doubles (std::normal_distribution is implementation-defined, so it is not used).
//   - std::mt19937_64 (its output sequence is fixed by the C++ standard),
//   - uniform doubles from the top 53 bits,
//   - normal deviates by Marsaglia's polar method (Marsaglia & Bray 1964),
//   - one independent engine per noise source, seeded by SplitMix64 (Steele et al. 2014) of the
//     user seed and the source's id, so adding a source never shifts the numbers of another.
#pragma once

#include <cstdint>
#include <random>

namespace sinscal {

/// The random streams of a simulation, one per noise source.
enum class RandomStream : std::uint64_t {
  parameters = 1,          // draws of the IMU errors given as 1-sigma
  gyro_white = 2,          // angle random walk
  accelerometer_white = 3, // velocity random walk
  gyro_bias_instability = 4,
  accelerometer_bias_instability = 5,
  reference_attitude = 6,  // turntable reference-attitude noise
  hand_session = 7,        // the rests and turns of a generated hand session (hand_session.hpp)
  clock_jitter = 8,        // the host clock's time-stamp jitter (runs/simulate_run.hpp)
};

/// SplitMix64 finaliser (Steele, Lea, Flood 2014): a well-mixed 64-bit hash.
std::uint64_t splitmix64(std::uint64_t x);

/// The engine seed of a stream: splitmix64(seed ^ splitmix64(stream id)).
std::uint64_t stream_seed(std::uint64_t seed, RandomStream stream);

/// Standard normal deviates N(0, 1) from an mt19937_64, by the Marsaglia polar method.
class NormalSampler {
 public:
  explicit NormalSampler(std::uint64_t engine_seed);
  NormalSampler(std::uint64_t seed, RandomStream stream) : NormalSampler(stream_seed(seed, stream)) {}

  double operator()();
  /// Uniform in the open interval (0, 1).
  double uniform();

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace sinscal
