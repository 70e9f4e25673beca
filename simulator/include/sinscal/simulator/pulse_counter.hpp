// A pulse-output IMU channel (the counter of a pulse-rebalanced accelerometer or of a ring laser
// gyro's fringe counter): each sample outputs a whole number of counts of weight w, and what is
// left below one count is carried to the next sample, as the hardware's accumulator does:
//   a_k = r_{k-1} + x_k,   n_k = round(a_k / w),   r_k = a_k - n_k w,   r_0 = 0
// (x_k the true increment, rounding to nearest, so |r_k| <= w / 2). The counts sum to the true
// increments up to the last residue: w sum n_k = sum x_k - r_k, so the integrated angle or velocity
// is never off by more than w / 2 and the error does not grow. As noise this is the quantisation
// noise of IEEE Std 952-1997 Annex C: the integrated output carries an error r_k of variance
// w^2 / 12 (uniform residue), a white error on the angle (velocity), i.e. each increment carries
// r_{k-1} - r_k (variance w^2 / 6, negatively correlated from one sample to the next). Its Allan
// deviation is sqrt(3) Q / tau with Q = w / sqrt(12).
#pragma once

#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

class PulseCounter {
 public:
  /// weight > 0 [rad or m/s per count]; throws std::invalid_argument otherwise.
  explicit PulseCounter(double weight);
  /// The counts of the next sample whose true increments are `increment` (three channels).
  Vector3 count(const Vector3& increment);
  /// What is carried to the next sample [rad or m/s], |residue| <= weight / 2.
  const Vector3& residue() const { return residue_; }
  double weight() const { return weight_; }

 private:
  double weight_;
  Vector3 residue_ = Vector3::Zero();
};

}  // namespace sinscal
