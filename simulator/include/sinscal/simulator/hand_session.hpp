// A hand-held multi-position session as a turntable program (docs/simulator.md "Hand sessions"):
// what imu_tk's and imucal's users record, made reproducible so that a calibration can be scored
// against a truth. A first rest, then `positions` rests of random length, each reached by a
// hand-speed turn from the one before:
//   - rest k: uniform in [rest_min, rest_max], snapped to the sample grid;
//   - the turn: one rotation about a random body axis (x, y or z) by a random +-[60, 120] deg, then
//     with probability 1/2 a second one about another axis by +-[20, 60] deg (a hand does not turn
//     about one axis only), each a trapezoid: ramp time t_r uniform in [ramp_min, ramp_max], cruise
//     rate near uniform in [rate_min, rate_max]; t_r and the cruise time are whole samples, the
//     cruise rate then angle / (t_c + t_r) and the acceleration rate / t_r, so the step lasts
//     t_c + 2 t_r exactly (mechanization/turntable.hpp's trapezoid).
// The numbers come from the hand_session random stream of `seed` (random.hpp): the same spec gives
// the same program on every platform.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sinscal/mechanization/turntable.hpp"

namespace sinscal {

struct HandSessionSpec {
  double first_rest = 50.0;     // [s]
  std::size_t positions = 37;   // rests after the first [-]
  double rest_min = 2.0;        // [s]
  double rest_max = 10.0;       // [s]
  double rate_min = 1.0471975511965976;  // [rad/s] 60 deg/s
  double rate_max = 3.490658503988659;   // [rad/s] 200 deg/s
  double ramp_min = 0.1;        // [s]
  double ramp_max = 0.4;        // [s]
  std::uint64_t seed = 1;
};

/// The steps of the session at the sample rate rate_hz. Throws std::invalid_argument on a spec out
/// of range (non-positive or inverted intervals, no position).
std::vector<TurntableStep> hand_session_steps(const HandSessionSpec& spec, double rate_hz);

}  // namespace sinscal
