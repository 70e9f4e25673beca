#include "sinscal/noise/allan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sinscal::noise {

namespace {

double degrees_of_freedom(const std::vector<Dwell>& dwells, std::size_t m) {
  double clusters = 0.0;
  double used = 0.0;
  for (const Dwell& d : dwells) {
    if (d.size() >= 2 * m + 1) {
      clusters += static_cast<double>(d.size() / m);
      used += 1.0;
    }
  }
  return clusters - used;
}

}  // namespace

std::vector<std::size_t> cluster_sizes(const std::vector<Dwell>& dwells, const AllanConfig& config) {
  if (!(config.points_per_decade > 0.0) || !std::isfinite(config.points_per_decade) ||
      !(config.min_degrees_of_freedom >= 1.0) || !std::isfinite(config.min_degrees_of_freedom)) {
    throw std::invalid_argument("cluster_sizes: points_per_decade must be > 0 and min_degrees_of_freedom >= 1");
  }
  std::vector<std::size_t> sizes;
  for (int i = 0;; ++i) {
    const double m_real = std::round(std::pow(10.0, i / config.points_per_decade));
    if (m_real > 1e15) break;
    const std::size_t m = static_cast<std::size_t>(m_real);
    if (!sizes.empty() && m == sizes.back()) continue;
    if (degrees_of_freedom(dwells, m) < config.min_degrees_of_freedom) break;
    sizes.push_back(m);
  }
  return sizes;
}

std::vector<AllanPoint> allan_deviation(const std::vector<double>& increments, double dt,
                                        const std::vector<Dwell>& dwells,
                                        const std::vector<std::size_t>& cluster_samples) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("allan_deviation: dt must be > 0");
  bool any = false;
  for (const Dwell& d : dwells) {
    if (d.end > increments.size() || d.begin > d.end) {
      throw std::invalid_argument("allan_deviation: a dwell lies outside the data");
    }
    any = any || d.size() >= 3;
  }
  if (!any) throw std::invalid_argument("allan_deviation: no dwell has three samples");

  // Cumulative sums of each dwell, its mean removed (long double accumulation).
  std::vector<std::vector<double>> sums(dwells.size());
  for (std::size_t d = 0; d < dwells.size(); ++d) {
    const Dwell& dwell = dwells[d];
    long double total = 0.0L;
    for (std::size_t k = dwell.begin; k < dwell.end; ++k) total += increments[k];
    const long double mean = dwell.size() > 0 ? total / static_cast<long double>(dwell.size()) : 0.0L;
    std::vector<double>& S = sums[d];
    S.resize(dwell.size() + 1);
    long double running = 0.0L;
    S[0] = 0.0;
    for (std::size_t k = dwell.begin; k < dwell.end; ++k) {
      running += static_cast<long double>(increments[k]) - mean;
      S[k - dwell.begin + 1] = static_cast<double>(running);
    }
  }

  std::vector<AllanPoint> curve;
  curve.reserve(cluster_samples.size());
  for (const std::size_t m : cluster_samples) {
    if (m == 0) throw std::invalid_argument("allan_deviation: a cluster size is 0");
    long double sum_sq = 0.0L;
    std::size_t terms = 0;
    double clusters = 0.0;
    double used = 0.0;
    for (std::size_t d = 0; d < dwells.size(); ++d) {
      const std::size_t M = dwells[d].size();
      if (M < 2 * m + 1) continue;
      const std::vector<double>& S = sums[d];
      for (std::size_t j = 0; j + 2 * m <= M; ++j) {
        const double second_difference = S[j + 2 * m] - 2.0 * S[j + m] + S[j];
        sum_sq += static_cast<long double>(second_difference) * second_difference;
      }
      terms += M - 2 * m + 1;
      clusters += static_cast<double>(M / m);
      used += 1.0;
    }
    if (terms == 0) continue;
    AllanPoint point;
    point.cluster_samples = m;
    point.tau = static_cast<double>(m) * dt;
    point.terms = terms;
    point.independent_clusters = clusters;
    const double dof = std::max(clusters - used, 1.0);
    point.relative_sigma = 1.0 / std::sqrt(2.0 * dof);
    const long double avar = sum_sq / (2.0L * point.tau * point.tau * static_cast<long double>(terms));
    point.deviation = std::sqrt(static_cast<double>(avar));
    curve.push_back(point);
  }
  return curve;
}

}  // namespace sinscal::noise
