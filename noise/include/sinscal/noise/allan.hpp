// Overlapping Allan variance of increment data (IEEE Std 952-1997 annex C; IEEE Std 1293-2018 annex C;
// Riley, NIST SP 1065 (2008) eq. 11), computed per still segment (dwell) and combined.
//
// For one channel of increments x_k over samples of interval dt (angle [rad] or velocity [m/s]), a
// dwell of M samples, its mean removed, and the cumulative sums S_0 = 0, S_j = sum_{k<j} x_k, the
// cluster of m samples (tau = m dt) gives
//   AVAR(tau) = sum_{j=0}^{M-2m} (S_{j+2m} - 2 S_{j+m} + S_j)^2 / (2 tau^2 (M - 2m + 1))
// (the rate or specific-force averages over adjacent clusters, every start j: the overlapping
// estimator). Removing the mean leaves every second difference unchanged and keeps S small (a dwell's
// gravity projection differs from the next one's). Several dwells are combined by pooling their terms:
//   AVAR(tau) = sum_d sum_j D_dj^2 / (2 tau^2 sum_d (M_d - 2m + 1)),
// i.e. the dwells' variances weighted by their numbers of terms; a dwell shorter than 2m + 1 samples
// contributes nothing at that tau.
//
// Confidence: with n_d = floor(M_d / m) independent clusters in dwell d, the relative 1-sigma of the
// Allan deviation is taken as 1 / sqrt(2 (sum_d n_d - D)) (D dwells used): for one dwell, Lesage &
// Audoin (1973) / IEEE Std 952 eq. C.13, sigma(AD)/AD = 1 / sqrt(2 (N/m - 1)). It ignores the gain of
// the overlapping estimator and so is conservative.
#pragma once

#include <cstddef>
#include <vector>

namespace sinscal::noise {

/// A still segment of the data: samples [begin, end) (0-based indices into the series).
struct Dwell {
  std::size_t begin = 0;
  std::size_t end = 0;
  std::size_t size() const { return end - begin; }
};

/// One point of an Allan curve.
struct AllanPoint {
  double tau = 0.0;                  // cluster time m dt [s]
  std::size_t cluster_samples = 0;   // m
  std::size_t terms = 0;             // overlapping terms sum_d (M_d - 2m + 1)
  double independent_clusters = 0.0; // sum_d floor(M_d / m)
  double relative_sigma = 0.0;       // 1-sigma of the Allan deviation relative to it [-]
  double deviation = 0.0;            // Allan deviation [channel unit / s]
};

struct AllanConfig {
  double points_per_decade = 10.0;      // cluster sizes spaced logarithmically [1/decade]
  double min_degrees_of_freedom = 4.0;  // longest tau: sum_d n_d - D at least this [-] (relative sigma <= 0.35)
};

/// The cluster sizes m = round(10^(i / points_per_decade)), duplicates removed, from 1 up to the
/// largest that leaves config.min_degrees_of_freedom for the dwells. Throws std::invalid_argument on
/// a bad config.
std::vector<std::size_t> cluster_sizes(const std::vector<Dwell>& dwells, const AllanConfig& config);

/// The Allan curve of one channel of increments at the given cluster sizes (dt [s] > 0). Throws
/// std::invalid_argument if a dwell lies outside the data, or no dwell has three samples.
std::vector<AllanPoint> allan_deviation(const std::vector<double>& increments, double dt,
                                        const std::vector<Dwell>& dwells,
                                        const std::vector<std::size_t>& cluster_samples);

}  // namespace sinscal::noise
