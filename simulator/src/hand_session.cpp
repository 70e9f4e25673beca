#include "sinscal/simulator/hand_session.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/random.hpp"

namespace sinscal {

namespace {

// A duration rounded to whole samples, at least one.
double on_grid(double duration, double rate_hz) {
  return std::max(1.0, std::round(duration * rate_hz)) / rate_hz;
}

double between(NormalSampler& random, double lo, double hi) { return lo + (hi - lo) * random.uniform(); }

RotationAxis axis_of(int k) { return k == 0 ? RotationAxis::x : k == 1 ? RotationAxis::y : RotationAxis::z; }

// One trapezoidal turn of `angle` [rad] about `axis` (see the header).
TurntableStep turn(NormalSampler& random, const HandSessionSpec& spec, RotationAxis axis, double angle, double rate_hz) {
  const double ramp = on_grid(between(random, spec.ramp_min, spec.ramp_max), rate_hz);
  const double wanted_rate = between(random, spec.rate_min, spec.rate_max);
  const double cruise = on_grid(std::abs(angle) / wanted_rate - ramp, rate_hz);
  const double rate = std::abs(angle) / (cruise + ramp);
  return TurntableStep::rotate(axis, RotationFrame::body, angle, rate, rate / ramp);
}

}  // namespace

std::vector<TurntableStep> hand_session_steps(const HandSessionSpec& spec, double rate_hz) {
  const bool ok = spec.first_rest > 0.0 && spec.positions >= 1 && spec.rest_min > 0.0 && spec.rest_max >= spec.rest_min &&
                  spec.rate_min > 0.0 && spec.rate_max >= spec.rate_min && spec.ramp_min > 0.0 &&
                  spec.ramp_max >= spec.ramp_min && std::isfinite(spec.rest_max + spec.rate_max + spec.ramp_max) &&
                  rate_hz > 0.0;
  if (!ok) throw std::invalid_argument("hand session: expected positive, ordered ranges and at least one position");
  NormalSampler random(spec.seed, RandomStream::hand_session);
  std::vector<TurntableStep> steps;
  steps.push_back(TurntableStep::dwell(on_grid(spec.first_rest, rate_hz)));
  for (std::size_t k = 0; k < spec.positions; ++k) {
    const int first_axis = std::min(2, static_cast<int>(3.0 * random.uniform()));
    const double sign = random.uniform() < 0.5 ? -1.0 : 1.0;
    steps.push_back(turn(random, spec, axis_of(first_axis), sign * between(random, 60.0, 120.0) * units::kDeg, rate_hz));
    if (random.uniform() < 0.5) {
      const int second_axis = (first_axis + 1 + std::min(1, static_cast<int>(2.0 * random.uniform()))) % 3;
      const double second_sign = random.uniform() < 0.5 ? -1.0 : 1.0;
      steps.push_back(
          turn(random, spec, axis_of(second_axis), second_sign * between(random, 20.0, 60.0) * units::kDeg, rate_hz));
    }
    steps.push_back(TurntableStep::dwell(on_grid(between(random, spec.rest_min, spec.rest_max), rate_hz)));
  }
  return steps;
}

}  // namespace sinscal
