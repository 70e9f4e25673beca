#include "sinscal/noise/noise_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

namespace sinscal::noise {

namespace {

struct Region {
  std::size_t first = 0;  // points [first, last]
  std::size_t last = 0;
};

/// True if point i's slope is determined by the data and within the band of `slope`.
bool on_slope(const std::vector<AllanPoint>& curve, const std::vector<double>& slopes, std::size_t i, double slope,
              const FitConfig& config) {
  return slope_sigma(curve[i], config.slope_window) <= config.slope_band &&
         std::abs(slopes[i] - slope) <= config.slope_band;
}

/// Runs of consecutive points on `slope`, at least min_ratio wide in tau.
std::vector<Region> slope_regions(const std::vector<AllanPoint>& curve, const std::vector<double>& slopes,
                                  double slope, double min_ratio, const FitConfig& config) {
  std::vector<Region> regions;
  std::size_t i = 0;
  while (i < curve.size()) {
    if (!on_slope(curve, slopes, i, slope, config)) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < curve.size() && on_slope(curve, slopes, j + 1, slope, config)) ++j;
    if (curve[j].tau >= min_ratio * curve[i].tau) regions.push_back({i, j});
    i = j + 1;
  }
  return regions;
}

/// value = weighted mean of AD * scale(tau) over the region (weights 1 / relative_sigma^2).
TermEstimate line_fit(const std::vector<AllanPoint>& curve, const Region& region, double (*scale)(double),
                      double tau_read) {
  double weighted = 0.0;
  double weights = 0.0;
  double weighted_sigma = 0.0;
  for (std::size_t i = region.first; i <= region.last; ++i) {
    const double w = 1.0 / (curve[i].relative_sigma * curve[i].relative_sigma);
    weighted += w * curve[i].deviation * scale(curve[i].tau);
    weighted_sigma += w * curve[i].relative_sigma;
    weights += w;
  }
  TermEstimate e;
  e.identified = true;
  e.value = weighted / weights;
  e.relative_sigma = weighted_sigma / weights;
  e.tau_begin = curve[region.first].tau;
  e.tau_end = curve[region.last].tau;
  e.tau_read = tau_read;
  return e;
}

double white_scale(double tau) { return std::sqrt(tau); }
double random_walk_scale(double tau) { return std::sqrt(3.0 / tau); }
double flat_scale(double) { return 1.0 / kBiasInstabilityFactor; }

/// min over the points of AD scale(tau) (1 + k r): each point's bound raised by k of its relative
/// sigma before the minimum, so that a point whose few clusters happen to read low does not give a
/// bound below the truth (the same k and form as `consistent`).
TermEstimate upper_bound(const std::vector<AllanPoint>& curve, double (*scale)(double), double k) {
  TermEstimate e;
  e.value = std::numeric_limits<double>::infinity();
  for (const AllanPoint& p : curve) {
    const double bound = p.deviation * scale(p.tau) * (1.0 + k * p.relative_sigma);
    if (bound < e.value) {
      e.value = bound;
      e.tau_read = p.tau;
    }
  }
  return e;
}

/// True if the estimate is at most the bound of every point, within k sigma of both.
bool consistent(const std::vector<AllanPoint>& curve, const TermEstimate& e, double (*scale)(double), double k) {
  for (const AllanPoint& p : curve) {
    if (e.value * (1.0 - k * e.relative_sigma) > p.deviation * scale(p.tau) * (1.0 + k * p.relative_sigma)) return false;
  }
  return true;
}

/// True if a determined point after the maximum at `peak` (up to the curve's next rise) falls faster
/// than white noise.
bool falls_faster_than_white(const std::vector<AllanPoint>& curve, const std::vector<double>& slopes, std::size_t peak,
                             const FitConfig& config) {
  for (std::size_t i = peak + 1; i < curve.size() && slopes[i] <= 0.0; ++i) {
    if (slope_sigma(curve[i], config.slope_window) <= config.slope_band && slopes[i] < -0.5 - config.slope_band) {
      return true;
    }
  }
  return false;
}

}  // namespace

double slope_sigma(const AllanPoint& point, double window_decades) {
  constexpr double kLn10 = 2.302585092994046;
  return std::sqrt(2.0) * point.relative_sigma / (kLn10 * 2.0 * window_decades);
}

const TermEstimate& ChannelNoise::term(NoiseTerm t) const {
  switch (t) {
    case NoiseTerm::white_noise: return white_noise;
    case NoiseTerm::bias_instability: return bias_instability;
    case NoiseTerm::random_walk: return random_walk;
  }
  return white_noise;
}

std::vector<double> local_slopes(const std::vector<AllanPoint>& curve, double window_decades) {
  std::vector<double> slopes(curve.size(), 0.0);
  if (curve.size() < 2) return slopes;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const double centre = std::log10(curve[i].tau);
    double n = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
    for (const AllanPoint& p : curve) {
      const double x = std::log10(p.tau);
      if (std::abs(x - centre) > window_decades + 1e-12) continue;
      const double y = std::log10(p.deviation);
      n += 1.0;
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
    }
    const double denominator = n * sxx - sx * sx;
    if (n >= 2.0 && denominator > 0.0) {
      slopes[i] = (n * sxy - sx * sy) / denominator;
    } else {
      // Too few neighbours within the window: the slope to the nearest point.
      const std::size_t k = i + 1 < curve.size() ? i + 1 : i - 1;
      slopes[i] = std::log(curve[k].deviation / curve[i].deviation) / std::log(curve[k].tau / curve[i].tau);
    }
  }
  return slopes;
}

namespace {

// Checks the curve and the configuration; true for a curve with a zero deviation.
bool check_curve(const std::vector<AllanPoint>& curve, const FitConfig& config) {
  if (curve.empty()) throw std::invalid_argument("fit_noise_terms: empty Allan curve");
  if (!(config.slope_window > 0.0) || !(config.slope_band > 0.0) || !(config.min_region_ratio >= 1.0) ||
      !(config.flat_min_ratio >= 1.0) || !(config.consistency_sigmas >= 0.0)) {
    throw std::invalid_argument("fit_noise_terms: bad configuration");
  }
  bool noiseless = false;
  for (const AllanPoint& p : curve) {
    if (!(p.deviation >= 0.0) || !std::isfinite(p.deviation)) {
      throw std::invalid_argument("fit_noise_terms: the Allan curve has a non-finite deviation");
    }
    noiseless = noiseless || p.deviation == 0.0;
  }
  return noiseless;
}

// White noise: the first -1/2 region the curve does not contradict (`region` set to it).
TermEstimate fit_white_noise(const std::vector<AllanPoint>& curve, const std::vector<double>& slopes,
                             const FitConfig& config, std::optional<Region>& region) {
  for (const Region& r : slope_regions(curve, slopes, -0.5, config.min_region_ratio, config)) {
    const TermEstimate e = line_fit(curve, r, white_scale, 1.0);
    if (!consistent(curve, e, white_scale, config.consistency_sigmas)) continue;
    region = r;
    return e;
  }
  return upper_bound(curve, white_scale, config.consistency_sigmas);
}

// Bias instability: a wide flat region (flicker) or a maximum (the hump of a correlated bias),
// the lowest one (`region` set to it).
TermEstimate fit_bias_instability(const std::vector<AllanPoint>& curve, const std::vector<double>& slopes,
                                  const FitConfig& config, std::optional<Region>& flat_region) {
  std::size_t flattest = 0;
  const auto consider = [&](const Region& r, std::size_t k) {
    if (!flat_region || curve[k].deviation < curve[flattest].deviation) {
      flat_region = r;
      flattest = k;
    }
  };
  for (const Region& r : slope_regions(curve, slopes, 0.0, config.flat_min_ratio, config)) {
    std::size_t k = r.first;
    for (std::size_t i = r.first; i <= r.last; ++i) {
      if (std::abs(slopes[i]) < std::abs(slopes[k])) k = i;
    }
    consider(r, k);
  }
  for (std::size_t i = 0; i + 1 < curve.size(); ++i) {
    // The slope falls through zero between i and i + 1; the point nearer zero is the peak.
    if (!(slopes[i] > 0.0 && slopes[i + 1] <= 0.0)) continue;
    const std::size_t k = std::abs(slopes[i]) <= std::abs(slopes[i + 1]) ? i : i + 1;
    if (on_slope(curve, slopes, k, 0.0, config) && !falls_faster_than_white(curve, slopes, k, config)) {
      consider({i, i + 1}, k);
    }
  }
  if (!flat_region) return upper_bound(curve, flat_scale, config.consistency_sigmas);
  TermEstimate e;
  e.identified = true;
  e.value = curve[flattest].deviation * flat_scale(curve[flattest].tau);
  e.relative_sigma = curve[flattest].relative_sigma;
  e.tau_begin = curve[flat_region->first].tau;
  e.tau_end = curve[flat_region->last].tau;
  e.tau_read = curve[flattest].tau;
  return e;
}

// Random walk: a +1/2 region after `after_tau` (the bias instability's, or the white noise's).
TermEstimate fit_random_walk(const std::vector<AllanPoint>& curve, const std::vector<double>& slopes,
                             const FitConfig& config, double after_tau) {
  for (const Region& r : slope_regions(curve, slopes, 0.5, config.min_region_ratio, config)) {
    if (curve[r.first].tau <= after_tau) continue;
    const TermEstimate e = line_fit(curve, r, random_walk_scale, 3.0);
    if (!consistent(curve, e, random_walk_scale, config.consistency_sigmas)) continue;
    return e;
  }
  return upper_bound(curve, random_walk_scale, config.consistency_sigmas);
}

// The leading points below which AD sqrt(tau) still rises, beyond both points' k sigma, within half a
// decade of tau: there the noise is below N^2 / tau, the sensor's own low-pass filter (anti-aliasing,
// output filter) correlating the samples: a first-order filtered white noise is a Gauss-Markov
// process whose AVAR approaches N^2 / tau only for tau well above the filter's time constant
// (IEEE Std 952-1997 eq. C.17). White noise keeps AD sqrt(tau) flat and quantisation makes it fall.
// Leaving points out never invalidates a bound (every point bounds each term); it only loosens it.
// Returns the curve from the first point at which the rise has stopped.
std::vector<AllanPoint> without_filtered_start(const std::vector<AllanPoint>& curve, double k) {
  constexpr double kFilterWindow = 3.1622776601683795;  // half a decade in tau [-]
  const auto rises_after = [&](std::size_t i) {
    const double low = curve[i].deviation * std::sqrt(curve[i].tau) * (1.0 + k * curve[i].relative_sigma);
    for (std::size_t j = i + 1; j < curve.size() && curve[j].tau <= kFilterWindow * curve[i].tau; ++j) {
      if (curve[j].deviation * std::sqrt(curve[j].tau) * (1.0 - k * curve[j].relative_sigma) > low) return true;
    }
    return false;
  };
  std::size_t first = 0;
  while (first + 1 < curve.size() && rises_after(first)) ++first;
  return std::vector<AllanPoint>(curve.begin() + static_cast<std::ptrdiff_t>(first), curve.end());
}

// The three terms from a curve without its filtered start.
ChannelNoise fit_usable_curve(const std::vector<AllanPoint>& curve, const FitConfig& config) {
  ChannelNoise result;
  const std::vector<double> slopes = local_slopes(curve, config.slope_window);
  std::optional<Region> white_region;
  result.white_noise = fit_white_noise(curve, slopes, config, white_region);
  std::optional<Region> flat_region;
  result.bias_instability = fit_bias_instability(curve, slopes, config, flat_region);
  const double after_tau = flat_region    ? curve[flat_region->last].tau
                           : white_region ? curve[white_region->last].tau
                                          : 0.0;
  result.random_walk = fit_random_walk(curve, slopes, config, after_tau);
  return result;
}

}  // namespace

ChannelNoise fit_noise_terms(const std::vector<AllanPoint>& curve, const FitConfig& config) {
  ChannelNoise result;
  if (check_curve(curve, config)) {
    // A zero deviation (noise-free or constant data): no slope, every term bounded by zero.
    result.white_noise = upper_bound(curve, white_scale, config.consistency_sigmas);
    result.bias_instability = upper_bound(curve, flat_scale, config.consistency_sigmas);
    result.random_walk = upper_bound(curve, random_walk_scale, config.consistency_sigmas);
    return result;
  }
  // The start is the sensor's filter only where white noise shows after it (a rate random walk, or a
  // Gauss-Markov bias, also makes AD sqrt(tau) rise, and then for good).
  const std::vector<AllanPoint> usable = without_filtered_start(curve, config.consistency_sigmas);
  if (usable.size() < curve.size()) {
    ChannelNoise after_filter = fit_usable_curve(usable, config);
    if (after_filter.white_noise.identified) return after_filter;
  }
  return fit_usable_curve(curve, config);
}

}  // namespace sinscal::noise
