// Kalman filter core for an error state whose first six states (navigation errors) are dynamic
// and whose remaining states (sensor parameters) are random constants, so that the transition
// matrix is Phi = [[A, B], [0, I]] (TransitionAccumulator). Two verbs: predict and update.
// The update is in Joseph form, P is symmetrised after every step, and health is reported as
// values (FilterHealth), never by exiting. The discrete Kalman filter, the Joseph form and the NIS
// of the innovations: Bar-Shalom, Li & Kirubarajan 2001 ch. 5 (README reference 6).
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>

#include "sinscal/filter/error_model.hpp"

namespace sinscal {

/// Thrown when the covariance stops being finite, symmetric positive definite.
class FilterDivergence : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct UpdateResult {
  bool accepted = false;
  double nis = 0.0;  // normalised innovation squared r^T S^-1 r
};

struct FilterHealth {
  bool finite = true;
  bool positive_definite = true;
  double min_diagonal = 0.0;  // smallest variance on P's diagonal
};

/// The Joseph triangle of the selected updates four rows at a time (AVX2) where the CPU has it and
/// the build targets x86-64 (SINSCAL_WIDE_KERNELS), else two (SSE2, the x86-64 baseline). Both
/// make the same multiplications and additions in the same order on each element (no FMA): the
/// same bits either way.
bool wide_kernels();
/// Chooses the wide kernels (if the CPU has them) or the narrow ones; returns wide_kernels().
/// For tests and benchmarks comparing the two.
bool use_wide_kernels(bool wide);

class ErrorStateKalman {
 public:
  explicit ErrorStateKalman(int state_size);

  void set_covariance(const Eigen::MatrixXd& P0);
  /// The covariance (symmetric: the selected updates leave the upper triangle to be mirrored here).
  const Eigen::MatrixXd& P() const {
    mirror_lower();
    return P_;
  }
  const Eigen::VectorXd& x() const { return x_; }
  int size() const { return static_cast<int>(x_.size()); }

  /// x <- Phi x,  P <- Phi P Phi^T + Qd, with Phi = [[A, B], [0, I]] (exploits the structure:
  /// ~6 n^2 operations instead of 2 n^3). Qd_nav is added to the navigation block and
  /// q_param (variance per interval, per parameter state) to the parameter diagonal.
  void predict(const Matrix6& A, const NavParamMatrix& B, const Matrix6& Qd_nav,
               const Eigen::VectorXd& q_param);

  /// Joseph-form update with the measured error r (r = H x_true + noise, noise ~ N(0, R)):
  /// innovation nu = r - H x, S = H P H^T + R, K = P H^T S^-1, x <- x + K nu,
  /// P <- (I - K H) P (I - K H)^T + K R K^T. If gate > 0 and nu^T S^-1 nu > gate the update is
  /// skipped (accepted = false). The general form: the calibration filter's observations select
  /// states and use the two forms below; the tests hold them equal to this one.
  UpdateResult update(const Eigen::MatrixXd& H, const Eigen::VectorXd& r, const Eigen::MatrixXd& R,
                      double gate);

  /// The same Joseph-form update for an observation of three consecutive states,
  /// H = [0 .. I_3 .. 0] with I_3 at `offset` (velocity or attitude): the products collapse to
  /// column selections and one symmetric rank-6 update of P's lower triangle, mirrored
  /// (~3 n^2 instead of ~4 m n^2 + 2 n^2 m).
  UpdateResult update_selected(int offset, const Vector3& r, const Matrix3& R, double gate);

  /// The same with a second 3-state block in H: H = [0 .. I_3 at `offset` .. H_block at
  /// `block_offset` .. 0] (the zero velocity with an estimated table lever arm; ~3 n^2 like
  /// update_selected instead of the general update's dynamic products).
  UpdateResult update_selected_with_block(int offset, int block_offset, const Matrix3& H_block, const Vector3& r,
                                          const Matrix3& R, double gate);

  /// After the estimate has been fed back into the navigation solution and the compensation.
  void reset_state() { x_.setZero(); }

  /// Checks finiteness and positive definiteness (Cholesky).
  FilterHealth health() const;
  /// Throws FilterDivergence with `context` if health() fails.
  void require_healthy(const std::string& context) const;

 private:
  /// Copies P's lower triangle to its upper one if an update left it behind.
  void mirror_lower() const;

  Eigen::VectorXd x_;
  // The selected updates compute P's lower triangle only, and predict reads the lower one: the upper
  // triangle is mirrored when it is read (P(), health(), the general update and the block update),
  // not in every epoch.
  mutable Eigen::MatrixXd P_;
  mutable bool upper_stale_ = false;
};

}  // namespace sinscal
