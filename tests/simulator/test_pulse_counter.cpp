// The pulse counter (simulator/pulse_counter.hpp): whole counts, the residue carried, the error of
// the integrated output bounded by half a count, and its variance w^2 / 12.
#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/simulator/pulse_counter.hpp"
#include "sinscal/simulator/random.hpp"

using namespace sinscal;

namespace {
constexpr double kWeight = 4.84813681109536e-06;  // 1 arcsec [rad]
constexpr std::size_t kSamples = 200000;
// The sample variance of kSamples residues of variance w^2/12 has a relative 1-sigma of
// sqrt(0.8 / kSamples) ~ 0.002 (uniform: kurtosis 1.8); 5 sigma.
constexpr double kVarianceTolerance = 0.01;
// kSamples additions into sums that reach ~1e-2 rad: at most kSamples ulp(1e-2) = 3.5e-13 rad =
// 7e-8 counts of round-off (the carried residue itself is exact to ulp(w)).
constexpr double kSumRoundOff = 1e-7;  // [counts]
}  // namespace

TEST_CASE("pulse counter: counts sum to the increments up to the carried residue", "[pulse_counter]") {
  PulseCounter counter(kWeight);
  NormalSampler normal(42);
  Vector3 true_sum = Vector3::Zero();
  Vector3 counts_sum = Vector3::Zero();
  double residue_square_sum = 0.0;
  for (std::size_t k = 0; k < kSamples; ++k) {
    // A slow rate plus noise of many counts (the residue is then uniform).
    const Vector3 increment(7.3e-7 + 3.0 * kWeight * normal(), -2e-6 + 3.0 * kWeight * normal(), 5.0 * kWeight * normal());
    const Vector3 counts = counter.count(increment);
    for (int i = 0; i < 3; ++i) REQUIRE(counts(i) == std::round(counts(i)));  // whole counts
    REQUIRE(counter.residue().cwiseAbs().maxCoeff() <= 0.5 * kWeight);
    true_sum += increment;
    counts_sum += counts;
    residue_square_sum += counter.residue().squaredNorm();
  }
  CHECK(((counts_sum * kWeight + counter.residue() - true_sum) / kWeight).cwiseAbs().maxCoeff() < kSumRoundOff);
  const double variance = residue_square_sum / (3.0 * kSamples);
  CHECK(std::abs(variance / (kWeight * kWeight / 12.0) - 1.0) < kVarianceTolerance);
}

TEST_CASE("pulse counter: a constant rate below one count per sample", "[pulse_counter]") {
  // 0.3 counts a sample: counts 0,1,0,0,1,... summing to 0.3 k within half a count.
  PulseCounter counter(1.0);
  double sum = 0.0;
  for (int k = 1; k <= 1000; ++k) {
    sum += counter.count(Vector3::Constant(0.3)).x();
    CHECK(std::abs(sum - 0.3 * k) <= 0.5 + 1e-12);
  }
  CHECK_THROWS_AS(PulseCounter(0.0), std::invalid_argument);
  CHECK_THROWS_AS(PulseCounter(-1.0), std::invalid_argument);
}
