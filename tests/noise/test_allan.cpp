// The overlapping Allan variance against its definition computed independently (cluster averages of
// the rate, every start), its pooling over dwells, and white noise against AVAR = N^2 / tau.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sinscal/noise/allan.hpp"
#include "sinscal/simulator/random.hpp"

using namespace sinscal;
using namespace sinscal::noise;

namespace {

// Round-off of sums of a few thousand O(1) numbers compared in two orders.
constexpr double kRoundOff = 1e-12;  // [-] relative

/// IEEE 952 eq. C.3 with overlapping clusters, straight from the averages (no cumulative sums).
double allan_variance_by_definition(const std::vector<double>& x, std::size_t begin, std::size_t end, std::size_t m,
                                    double dt, std::size_t& terms) {
  const double tau = static_cast<double>(m) * dt;
  double mean = 0.0;
  for (std::size_t k = begin; k < end; ++k) mean += x[k];
  mean /= static_cast<double>(end - begin);
  double sum = 0.0;
  terms = 0;
  for (std::size_t j = begin; j + 2 * m <= end; ++j) {
    double first = 0.0, second = 0.0;
    for (std::size_t k = 0; k < m; ++k) {
      first += x[j + k] - mean;
      second += x[j + m + k] - mean;
    }
    const double difference = (second - first) / tau;  // difference of the two cluster averages
    sum += difference * difference;
    ++terms;
  }
  return sum / (2.0 * static_cast<double>(terms));
}

std::vector<double> white_increments(std::size_t n, double density, double dt, std::uint64_t seed) {
  NormalSampler normal(seed, RandomStream::gyro_white);
  std::vector<double> x(n);
  for (double& v : x) v = density * std::sqrt(dt) * normal();
  return x;
}

}  // namespace

TEST_CASE("overlapping Allan variance equals its definition, one dwell and pooled dwells", "[noise]") {
  const double dt = 0.01;
  std::vector<double> x = white_increments(3000, 1e-3, dt, 11);
  // Different constant offsets in the two dwells (a gravity projection per dwell) and a ramp between.
  for (std::size_t k = 0; k < 1200; ++k) x[k] += 0.098;
  for (std::size_t k = 1200; k < 1500; ++k) x[k] += 1e-3 * static_cast<double>(k);
  for (std::size_t k = 1500; k < 3000; ++k) x[k] += -0.05;
  const std::vector<Dwell> dwells = {{0, 1200}, {1500, 3000}};
  const std::vector<std::size_t> sizes = {1, 2, 3, 7, 50, 300, 599, 700};
  const std::vector<AllanPoint> curve = allan_deviation(x, dt, dwells, sizes);
  REQUIRE(curve.size() == sizes.size());  // 700 fits the second dwell (2m + 1 <= 1500) only
  for (const AllanPoint& p : curve) {
    std::size_t terms_a = 0, terms_b = 0;
    const double avar_a = p.cluster_samples * 2 + 1 <= 1200
                              ? allan_variance_by_definition(x, 0, 1200, p.cluster_samples, dt, terms_a)
                              : 0.0;
    const double avar_b = allan_variance_by_definition(x, 1500, 3000, p.cluster_samples, dt, terms_b);
    const double pooled = (avar_a * static_cast<double>(terms_a) + avar_b * static_cast<double>(terms_b)) /
                          static_cast<double>(terms_a + terms_b);
    CHECK(p.terms == terms_a + terms_b);
    CHECK(p.deviation * p.deviation == Approx(pooled).epsilon(kRoundOff));
    CHECK(p.tau == Approx(static_cast<double>(p.cluster_samples) * dt));
  }
}

TEST_CASE("white noise: Allan deviation N / sqrt(tau) within its stated 1-sigma", "[noise]") {
  const double dt = 0.01;
  const double density = 2e-4;  // [u/sqrt(s)]
  const std::vector<double> x = white_increments(200000, density, dt, 5);
  const std::vector<Dwell> dwells = {{0, x.size()}};
  const std::vector<std::size_t> sizes = cluster_sizes(dwells, AllanConfig{});
  REQUIRE(sizes.front() == 1);
  const std::vector<AllanPoint> curve = allan_deviation(x, dt, dwells, sizes);
  // Every point within 4 of its stated 1-sigma (a correct estimator leaves each point there with
  // probability > 99.99 %; the fixed seed makes the test deterministic).
  constexpr double kSigmas = 4.0;
  for (const AllanPoint& p : curve) {
    const double expected = density / std::sqrt(p.tau);
    CHECK(std::abs(p.deviation / expected - 1.0) < kSigmas * p.relative_sigma);
    CHECK(p.relative_sigma == Approx(1.0 / std::sqrt(2.0 * (std::floor(200000.0 / static_cast<double>(p.cluster_samples)) - 1.0))));
  }
  // The longest cluster leaves at least the configured degrees of freedom.
  CHECK(std::floor(200000.0 / static_cast<double>(sizes.back())) - 1.0 >= AllanConfig{}.min_degrees_of_freedom);
}

TEST_CASE("Allan variance: bad arguments are rejected", "[noise]") {
  const std::vector<double> x(10, 0.0);
  CHECK_THROWS_AS(allan_deviation(x, 0.0, {{0, 10}}, {1}), std::invalid_argument);
  CHECK_THROWS_AS(allan_deviation(x, 0.01, {{0, 11}}, {1}), std::invalid_argument);
  CHECK_THROWS_AS(allan_deviation(x, 0.01, {{0, 2}}, {1}), std::invalid_argument);
  CHECK_THROWS_AS(allan_deviation(x, 0.01, {{0, 10}}, {0}), std::invalid_argument);
  CHECK_THROWS_AS(cluster_sizes({{0, 10}}, AllanConfig{0.0, 4.0}), std::invalid_argument);
}
