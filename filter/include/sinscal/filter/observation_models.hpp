// The observations of the calibration filter at a filter epoch, each a 3-dof model
// r = H x + noise with its H blocks, residual r and noise R = sigma^2 I:
//   zero velocity:                          H = [0 I 0],            r = v_n (the table holds the IMU still)
//   zero velocity with a table lever arm:   H = [0 I .. -J_v_r ..], r = v_n - C_n_b (omega_nb_b x r_b)
//                                           (table_lever_arm.hpp; J_v_r at the estimated arm's group,
//                                           no second block for a known arm)
//   reference attitude:                     H = [I 0 0],            r = vee(log(C_ref C_est^T))
//   commanded rotation:                     H = [I .. -L_n at the clone], R not isotropic
//                                           (commanded_transition.hpp)
// and the Gate through which each kind of observation passes (chi-square test with a lock-out guard).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>

#include "sinscal/filter/kalman.hpp"
#include "sinscal/filter/state_layout.hpp"

namespace sinscal {

/// H = [0 .. I_3 at `offset` .. H_block at `block_offset` .. 0] (block_offset < 0: no second block).
struct Observation3 {
  int offset = 0;
  int block_offset = -1;
  Matrix3 H_block = Matrix3::Zero();
  Vector3 residual = Vector3::Zero();
  double sigma = 0.0;  // noise 1-sigma per axis
  std::optional<Matrix3> covariance;  // if set: the noise covariance R, replacing sigma^2 I

  Matrix3 R() const { return covariance ? *covariance : Matrix3(Matrix3::Identity() * (sigma * sigma)); }
  /// R^-1/2 H as a dense 3 x n matrix (the information matrix of the observability analysis).
  Eigen::MatrixXd whitened_H(int n) const;
};

Observation3 zero_velocity_observation(const Vector3& v_n, double sigma);
/// The IMU point on the table moves with v_n = C_n_b (omega_nb_b x r); `arm_group` the estimated
/// arm's group (nullptr: r is known).
Observation3 table_zero_velocity_observation(const Vector3& v_n, const Matrix3& C_n_b, const Vector3& omega_nb_b,
                                             const Vector3& r, const StateGroup* arm_group, double sigma);
Observation3 reference_attitude_observation(const Matrix3& C_n_b_reference, const Matrix3& C_n_b_estimate,
                                            double sigma);

/// The Joseph-form update of one observation (ErrorStateKalman's selection forms).
UpdateResult apply_observation(ErrorStateKalman& kf, const Observation3& observation, double gate);

/// The chi-square gate of one kind of 3-dof observation: an innovation whose NIS exceeds the
/// chi2_3(probability) quantile is rejected; after max_consecutive rejections in a row the next
/// one is applied regardless (counted as forced), so that a transient the linear model did not
/// foresee cannot shut the observation out for the rest of a pass. Probability 0: no gate.
class Gate {
 public:
  Gate(double probability, int max_consecutive);

  /// The NIS threshold of the next update (0: applied regardless).
  double threshold() const;
  void record(const UpdateResult& update);
  void reset();
  /// Ends a streak of rejections without an update (the state was reinitialised instead).
  void end_streak() { streak_ = 0; }
  /// True if the next update is forced through (the streak reached its limit).
  bool locked_out() const { return streak_ >= max_consecutive_; }

  std::size_t accepted() const { return accepted_; }
  std::size_t rejected() const { return rejected_; }
  std::size_t forced() const { return forced_; }
  /// Mean NIS / dof of the accepted updates (0 if none).
  double nis_mean() const;
  /// Largest NIS / dof of a forced update (0 if none).
  double max_forced_nis() const { return max_forced_nis_; }

 private:
  double gate_;
  std::size_t max_consecutive_;
  std::size_t streak_ = 0;  // consecutive rejections
  std::size_t accepted_ = 0;
  std::size_t rejected_ = 0;
  std::size_t forced_ = 0;
  double nis_sum_ = 0.0;
  double max_forced_nis_ = 0.0;
};

}  // namespace sinscal
