// Random triad parameters for the export tests: every SPEC parameter Gaussian with the given
// 1-sigma (bias [rad/s or m/s^2], scale factor [-], installation angle [rad]), from `rng`.
#pragma once

#include <random>

#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal::test {

inline TriadErrors random_triad(std::mt19937_64& rng, double bias, double scale, double angle) {
  std::normal_distribution<double> n(0.0, 1.0);
  TriadErrors t;
  t.bias = Vector3(n(rng), n(rng), n(rng)) * bias;
  t.scale_factor_error = Vector3(n(rng), n(rng), n(rng)) * scale;
  for (const auto& [i, j] : kInstallationEntries) t.installation(i, j) = n(rng) * angle;
  return t;
}

}  // namespace sinscal::test
