// The IEEE Std 952-1997 (annex C) / IEEE Std 1293-2018 noise terms read from an Allan curve:
//   white noise (ARW / VRW) N:    AVAR = N^2 / tau,                slope -1/2, N = AD(1 s)
//   bias instability B:           AD = sqrt(2 ln 2 / pi) B = 0.664 B, slope 0
//   random walk (RRW / AccRW) K:  AVAR = K^2 tau / 3,              slope +1/2, K = AD(3 s)
// (the values of the fitted lines at tau = 1 s and 3 s).
//
// The local slope s_i at point i is the least-squares slope of log AD over log tau through the points
// within +-slope_window decades; the data determine it to sigma_s = sqrt(2) r_i / (ln 10 * 2 window)
// (r_i the point's relative 1-sigma, the two ends of the window independent), and a point with
// sigma_s > slope_band cannot show any slope. A term is identified only where its slope region is
// present: a run of consecutive determined points with |s_i - s_term| <= slope_band spanning at least
// min_region_ratio in tau (inside such a run the term dominates the curve). In addition
//   - white noise: the first such run (the shortest clusters, best determined); N is the weighted mean
//     of AD sqrt(tau) over the run (weights w_i = 1 / relative_sigma_i^2), its relative 1-sigma
//     sum w_i sigma_i / sum w_i (a bound on the standard deviation of the weighted mean whatever the correlation of
//     the points, which overlap: no gain from averaging is claimed);
//   - bias instability: a flat run at least flat_min_ratio wide in tau (flicker noise), or a maximum
//     (the slope falls through zero from + to -, at a determined point within the band: the hump of
//     a Gauss-Markov bias, whose peak is 0.62 sigma_GM at 1.89 T); a minimum between a falling and a
//     rising part (slope -1/2 meeting +1/2 makes |slope| <= 0.15 over a factor 1.86 only) is the
//     crossing of two terms, not a bias instability. Of the candidates the one with the lowest AD;
//     B = AD / 0.664 at its flattest point, with that point's relative 1-sigma;
//   - random walk: a +1/2 run after the bias-instability run (or after the white-noise run without
//     one; the rise of a Gauss-Markov bias before its hump is left to the hump); K as N above.
// Two checks keep a term from being read off a part of the curve that something else makes (a
// vehicle's sway: a periodic signal's Allan deviation has a hump at 0.37 / f0 and then falls with
// an envelope of slope -1, IEEE Std 952 C.1.6):
//   - consistency: white noise and random walk are each at most the total at every tau, so an
//     estimate above the bound of some point, N (1 - k r_N) > AD_i sqrt(tau_i) (1 + k r_i) (K alike
//     with sqrt(3 / tau_i)), k = consistency_sigmas, is contradicted by the curve: the next region is
//     tried, and without a consistent one the term is not identified;
//   - a maximum is a bias instability only if the curve after it (up to its next rise) never falls
//     faster than white noise: a determined point with slope < -1/2 - slope_band there is the fall
//     of a periodic signal (a Gauss-Markov hump falls towards -1/2, never steeper).
// A curve with a zero deviation (noise-free data) identifies nothing.
// The leading points below which AD sqrt(tau) still rises beyond both points' k sigma within half a
// decade are left out of all of it: the sensor's own output filter correlates its samples there (a
// filtered white noise reads below N^2 / tau at tau near the filter's time constant; xsens's
// accelerometers 14 % below at one sample), which would otherwise give a "bound" below the white
// noise the curve shows from 0.03 s on. The start is left out only where a white noise region
// follows it (a rate random walk makes AD sqrt(tau) rise for good).
// A term without its region is not identified; its number is then an upper bound from the whole curve
// (each term's AVAR is at most the total), each point raised by k of its relative sigma r before the
// minimum (a point of few clusters reads low by chance; the raw minimum fell below the truth in 14 of
// 20 seeds of tests/noise's quantisation case): N <= min AD sqrt(tau) (1 + k r),
// B <= min AD (1 + k r) / 0.664, K <= min AD sqrt(3 / tau) (1 + k r), k = consistency_sigmas.
#pragma once

#include <vector>

#include "sinscal/noise/allan.hpp"

namespace sinscal::noise {

/// sqrt(2 ln 2 / pi): the flat Allan deviation of bias instability B is this times B (IEEE 952 C.1).
inline constexpr double kBiasInstabilityFactor = 0.66429;

enum class NoiseTerm { white_noise, bias_instability, random_walk };

struct TermEstimate {
  bool identified = false;     // false: `value` is an upper bound, `relative_sigma` 0
  double value = 0.0;          // N [u/sqrt(s)], B [u], K [u/s^1.5] for a channel in rate unit u
  double relative_sigma = 0.0; // 1-sigma of value relative to it [-]
  double tau_begin = 0.0;      // the slope region used [s] (identified terms)
  double tau_end = 0.0;
  double tau_read = 0.0;       // identified: where the value is read; upper bound: where the bound is
};

struct ChannelNoise {
  TermEstimate white_noise;
  TermEstimate bias_instability;
  TermEstimate random_walk;
  const TermEstimate& term(NoiseTerm t) const;
};

struct FitConfig {
  double slope_window = 0.25;     // half-width of the local slope fit [decades]
  double slope_band = 0.15;       // allowed |slope - theoretical slope| [-]
  double min_region_ratio = 2.0;  // tau_end / tau_begin of a slope region at least [-]
  double flat_min_ratio = 3.0;    // a flat region this wide is bias instability (flicker) [-]
  double consistency_sigmas = 3.0;  // k of the consistency check [-]
};

/// The 1-sigma of a point's local slope from its relative 1-sigma.
double slope_sigma(const AllanPoint& point, double window_decades);

/// The local log-log slopes of a curve (one per point; 0 for fewer than two points).
std::vector<double> local_slopes(const std::vector<AllanPoint>& curve, double window_decades);

/// The three terms of one channel. Throws std::invalid_argument on an empty curve or a bad config.
ChannelNoise fit_noise_terms(const std::vector<AllanPoint>& curve, const FitConfig& config = {});

}  // namespace sinscal::noise
