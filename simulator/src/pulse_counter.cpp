#include "sinscal/simulator/pulse_counter.hpp"

#include <cmath>
#include <stdexcept>

namespace sinscal {

PulseCounter::PulseCounter(double weight) : weight_(weight) {
  if (!(weight > 0.0) || !std::isfinite(weight)) {
    throw std::invalid_argument("PulseCounter: the pulse weight must be positive and finite");
  }
}

Vector3 PulseCounter::count(const Vector3& increment) {
  Vector3 counts;
  for (int i = 0; i < 3; ++i) {
    const double accumulated = residue_(i) + increment(i);
    counts(i) = std::nearbyint(accumulated / weight_) + 0.0;  // + 0.0: no negative zero in files
    residue_(i) = accumulated - counts(i) * weight_;
  }
  return counts;
}

}  // namespace sinscal
