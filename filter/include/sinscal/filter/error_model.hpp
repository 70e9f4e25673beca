// Linearised error dynamics of the strapdown solution on a turntable, and the attitude residual of
// the reference-attitude observation (the observation models: observation_models.hpp).
// Shared by the calibration filter and the observability analysis (one linearisation, not two).
//
// Error state x = [phi, dv, dp_gyro, dp_accel] (StateLayout), every error estimate minus truth,
// C_n_b_est = (I - [phi x]) C_n_b_true. Continuous time, the IMU at rest on the table (position
// known and held, so no position-error states):
//
//   phi_dot = -omega_in_n x phi + M dv - C_n_b domega_ib_b            (Savage 2000 eq. 12.2.1-2 /
//   dv_dot  =  f_n x phi + C_n_b df_ib_b - (2 omega_ie_n + omega_en_n) x dv + v_n x (M dv)
//                                                                       Titterton & Weston 2004
//                                                                       eqs. 12.6, 12.12 in ENU)
//   domega_ib_b = J_g dp_gyro / dt,  df_ib_b = J_a dp_accel / dt
//
// with M = d omega_en_n / d v_n and J_g, J_a the exact Jacobians of the SPEC compensation with
// respect to the triad parameters (compensation_jacobian), mapped to the estimated states of the
// installation model by TriadStateBlock::J_param_state.
#pragma once

#include <Eigen/Core>

#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// The navigation block (attitude, velocity errors: NavIdx).
using Matrix6 = Eigen::Matrix<double, NavIdx::size, NavIdx::size>;
using Vector6 = Eigen::Matrix<double, NavIdx::size, 1>;
/// 6 (NavIdx::size) x (number of parameter states), no heap allocation.
using NavParamMatrix = Eigen::Matrix<double, NavIdx::size, Eigen::Dynamic, Eigen::ColMajor, NavIdx::size, kMaxStates>;
/// 3 x (number of parameter states), no heap allocation.
using Nav3ParamMatrix = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3, kMaxStates>;

/// What the linearisation of one IMU interval needs.
struct ErrorModelPoint {
  Matrix3 C_n_b = Matrix3::Identity();     // attitude at mid-interval
  Vector3 f_ib_n = Vector3::Zero();        // specific force in n over the interval [m/s^2]
  Vector3 v_n = Vector3::Zero();           // velocity [m/s]
  EarthTerms earth;                        // Earth terms of the interval
  Vector3 dtheta_meas = Vector3::Zero();   // raw gyro increment [rad]
  Vector3 dv_meas = Vector3::Zero();       // raw accelerometer increment [m/s]
  double dt = 0.0;                         // interval [s]
};

/// Columns [begin, end) of F_np (counted from the first parameter state) that are zero by
/// construction in one row block; begin == end: none.
struct ZeroColumns {
  int begin = 0;
  int end = 0;
};

/// F = [[F_nn, F_np], [0, 0]] (parameters are random constants).
struct ErrorDynamics {
  Matrix6 F_nn = Matrix6::Zero();
  NavParamMatrix F_np;  // 6 x parameter_size
  // The structure of F_np that error_dynamics guarantees: the accelerometer states do not drive
  // the attitude error, the gyro states not the velocity error (TransitionAccumulator skips them).
  ZeroColumns att_zero_columns;  // zero in the attitude rows
  ZeroColumns dv_zero_columns;   // zero in the velocity rows
};

/// M = d omega_en_n / d v_n in ENU (from the transport-rate formula of sinscal::earth_terms).
Matrix3 J_omega_en_v(const EarthTerms& earth);

/// factor * C_n_b * compensation_jacobian(e, dx_meas, dt), from the Jacobian's column structure.
TriadJacobian rotated_compensation_jacobian(const Matrix3& C_n_b, const TriadErrors& e, const Vector3& dx_meas,
                                           double dt, double factor);

/// Continuous-time error dynamics at one point, with the current compensation estimates.
ErrorDynamics error_dynamics(const StateLayout& layout, const ErrorModelPoint& point,
                             const TriadErrors& gyro_estimate, const TriadErrors& accel_estimate);

/// Transition matrix of an interval, Phi = [[A, B], [0, I]], of the step-by-step second-order
/// product (StepwiseTransitionAccumulator) computed from moments, without a 6 x 6 times 6 x n
/// product per sample.
///
/// On a turntable at a fixed site F_nn is constant over an interval except its specific-force
/// block [f_n x] (noise, sensor errors, table micro-motion). Within a segment of steps whose other
/// F_nn blocks equal the first step's (kMomentSegmentTolerance) and which lasts at most
/// kMomentSegmentSpan, with tau_k the time from step k's midpoint to the segment end, T the span,
/// N the mean F_nn and s_k = T - tau_k:
///   A = exp(N T)                          (Taylor to (N T)^4; first order exact: N T = sum F_nn dt)
///   B = sum_k exp(N tau_k) F_np,k dt_k    (Van Loan 1978, the integral of exp(F tau) F_np)
///     = S0 + N (T S0 - S1) + N^2 (T^2 S0 - 2 T S1 + S2) / 2 - (dv rows) sum_k E_k F_np,k(att rows) dt_k
/// with the moments S_j = sum_k s_k^j F_np,k dt_k, accumulated per sample (three axpys), and the
/// last term the first-order effect of the variation of [f_n x] about its mean,
/// E_k = int_0^{s_k} ([f_n x] - mean) dt (3 x 3 times 3 x n per sample). This is second-order
/// accurate like the step-by-step product: both truncate the same expansion of the
/// Peano-Baker series, they differ by O(|F_nn|^3 T^3) and by the commutators of the variation
/// with F_nn (relative ~|df| |omega_ie| T^2). A step whose other blocks differ, or that would
/// make the segment longer than kMomentSegmentSpan, closes the segment (A <- A_seg A,
/// B <- A_seg B + B_seg): on a moving vehicle this degrades gracefully to one segment per step.
class TransitionAccumulator {
 public:
  explicit TransitionAccumulator(int parameter_size);
  void reset();
  void add_step(const ErrorDynamics& F, double dt);

  const Matrix6& A() const;
  const NavParamMatrix& B() const;
  double elapsed() const { return elapsed_; }

 private:
  void close_segment() const;
  void open_segment(const Matrix6& F_nn);

  // The product of the closed segments (mutable: A() and B() close the open segment lazily).
  mutable Matrix6 A_;
  mutable NavParamMatrix B_;
  mutable bool product_started_ = false;  // a segment has been closed since reset()
  // The open segment.
  mutable int segment_steps_ = 0;
  double segment_span_ = 0.0;         // T so far [s]
  Matrix6 F_nn_first_;                // F_nn of the segment's first step
  Matrix6 integral_F_nn_;             // sum F_nn dt
  Matrix3 E_f_end_;                   // int_0^T ([f x] - [f x]_first) dt so far
  NavParamMatrix S0_;                 // sum F_np dt
  NavParamMatrix S1_;                 // sum s F_np dt
  NavParamMatrix S2_;                 // sum s^2 F_np dt
  Nav3ParamMatrix W_;                  // 3 x n: sum E_k(first) F_np,k(att rows) dt
  double elapsed_ = 0.0;
};

/// The reference (slow) path: Phi accumulated step by step with the second-order step
/// Phi_k = I + F dt + (F dt)^2 / 2 (F at the step midpoint), Phi <- Phi_k Phi. Two 6 x 6 times
/// 6 x n products per sample; valid for any F (no assumption on its variation). Used by the
/// tests as the reference of TransitionAccumulator.
class StepwiseTransitionAccumulator {
 public:
  explicit StepwiseTransitionAccumulator(int parameter_size);
  void reset();
  void add_step(const ErrorDynamics& F, double dt);

  const Matrix6& A() const { return A_; }
  const NavParamMatrix& B() const { return B_; }
  double elapsed() const { return elapsed_; }

 private:
  Matrix6 A_;
  NavParamMatrix B_;
  double elapsed_ = 0.0;
};

/// Continuous white-noise spectral densities driving the navigation errors.
struct NavProcessNoise {
  Vector3 gyro_arw = Vector3::Zero();   // angle random walk per gyro axis [rad/sqrt(s)]
  Vector3 accel_vrw = Vector3::Zero();  // velocity random walk per accelerometer axis [m/s/sqrt(s)]
};

/// Continuous process noise of the navigation block, Q_c = G diag(q) G^T with G = C_n_b
/// (the sensor noise enters in body axes).
Matrix6 nav_process_noise(const Matrix3& C_n_b, const NavProcessNoise& noise);

/// True if every axis of each triad has the same density: then C diag(q) C^T = q I for any
/// attitude and Q_c does not depend on C_n_b.
bool is_isotropic(const NavProcessNoise& noise);

/// Attitude residual against a reference: z = vee(log(C_n_b_ref * C_n_b_est^T)) = phi + noise.
Vector3 attitude_residual(const Matrix3& C_n_b_ref, const Matrix3& C_n_b_est);

}  // namespace sinscal
