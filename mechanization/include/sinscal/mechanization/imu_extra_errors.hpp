// The real-data error terms that are not part of the docs/formats.md section 2 triad model (one
// small struct next to TriadErrors, which stays the one type of both triads):
//
//   size effect (accelerometer inner lever arms): accelerometer i sits at r_i from the IMU's
//     reference point (the x accelerometer defines it: r_0 = 0) and senses the specific force there,
//       f_eff_i = e_i . (f_ib_b + omega x (omega x r_i) + omega_dot x r_i),  omega = omega_ib_b
//     (rigid-body acceleration of an offset point, Titterton & Weston 2004 sec. 8.4.3;
//     Savage 2000 sec. 7.1.2);
//   quadratic accelerometer scale factor q_i: a_i = (1 + k_i) u_i + q_i u_i^2 + b_i with
//     u = (I + dC_a)^-1 f_eff (the SPEC triad model with a second-order term per sensor axis);
//   gyro g-sensitivity G: the gyro triad senses omega_eff = omega_ib_b + G f_ib_b (SPEC model on top);
//   gyro-accelerometer time offset tau: the accelerometer channel lags the gyro channel by tau,
//     the accelerometer increment stamped t_k integrates over (t_{k-1} - tau, t_k - tau]
//     (tau > 0: accelerometer data are late). The gyro (and the reference attitude) define time.
//   The optional terms of the IEEE model equations (docs/formats.md "Optional model terms"), with
//   u = (I + dC)^-1 x_eff the input in sensor axes as in the triad model:
//     gyro:          w_i = (1 + k_i) u_i + a_i |u_i| + c_i u_i |u_i| + b_i
//                    a_i scale-factor asymmetry (scale factor 1 + k_i + a_i for positive rates,
//                    1 + k_i - a_i for negative: IEEE Std 952-1997 sec. 3 / IEEE Std 1431-2004
//                    "scale factor asymmetry", half the difference of the two scale factors),
//                    c_i rate-dependent scale factor (scale factor 1 + k_i + c_i |u_i|: the
//                    first term of the scale-factor nonlinearity, IEEE Std 952-1997 annex B,
//                    IEEE Std 1431-2004 eq. (1) with a rate-dependent scale factor);
//     accelerometer: a_i = (1 + k_i) u_i + q_i u_i^2 + K3_i u_i^3 + sum_{j != i} K_ij u_i u_j + b_i
//                    (IEEE Std 1293-1998 eq. (1) / IEEE Std 836 model equation: K3 the cubic
//                    coefficient, K_ij the cross-coupling coefficients Kip, Kio of the products
//                    of the input with the other two axes of the triad).
//
// Compensation of one sample k (SI, increments over dt; compensate_sample):
//   1. gyro:  dtheta_eff = compensate_increment(gyro, dtheta_k); with a or c:
//             z = (dtheta_k - b dt) ./ (1 + k),  u_i = z_i - (a_i |z_i| + c_i z_i |z_i| / dt) / (1 + k_i),
//             dtheta_eff = (I + dC) u   (first order in a, c: the neglected terms are a^2 u, c^2 u^3)
//   2. accel: dv_s = dv_k + tau D,  D = (dv_next - dv_prev) / span          (time shift, first order)
//             z = (dv_s - b dt) ./ (1 + k),  u_i = z_i - q_i z_i^2 / ((1 + k_i) dt)   (quadratic,
//             first order in q: the neglected q^2 u^3 term is < 1e-9 of u for |q u| < 1e-4)
//             u_i -= (K3_i z_i^3 / dt + sum_{j != i} K_ij z_i z_j) / ((1 + k_i) dt)   (cubic,
//             cross-coupling; first order as q; int u^3 taken as z^3 / dt^2, as int u^2 = z^2 / dt)
//             dv_eff = (I + dC) u
//   3. omega = (dtheta_eff - G dv_eff) / dt;  omega_dot = (dtheta_eff,next - dtheta_eff,prev) / (span dt)
//   4. dv_b = dv_eff - dt s,  s_i = e_i . (W r_i),  W = [omega x]^2 + [omega_dot x]
//      dtheta_b = dtheta_eff - G dv_eff
// where prev/next are the neighbouring samples and span the time between their centres (2 dt; dt
// at the first and the last sample, which use the one-sided difference). The central differences
// are symmetric about sample k: zero phase (no lag), the filter processes sample k once sample
// k + 1 is read (a one-sample delay of the whole replay, not of one sensor path).
#pragma once

#include "sinscal/mechanization/so3.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// The non-triad error terms of an IMU (SI). Zero: the SPEC model.
struct ImuExtraErrors {
  /// Column i = r_i, the position of accelerometer i from the IMU reference point in b [m];
  /// column 0 (the x accelerometer, the origin) must be zero.
  Matrix3 accel_lever_arm = Matrix3::Zero();
  /// q_i [1/(m/s^2)]: a_i gets q_i u_i^2 (1 ug/g^2 = 1e-6 / 9.80665 per m/s^2).
  Vector3 accel_quadratic_scale_factor = Vector3::Zero();
  /// G [rad/s per m/s^2]: the gyros sense omega_ib_b + G f_ib_b (1 deg/h/g = 4.9e-7 rad/s / 9.80665 m/s^2).
  Matrix3 gyro_g_sensitivity = Matrix3::Zero();
  /// tau [s]: the accelerometer channel lags the gyro channel by tau.
  double time_offset = 0.0;
  /// a_i [-]: gyro i gets a_i |u_i| (scale factor 1 + k_i +- a_i for positive / negative rates).
  Vector3 gyro_scale_factor_asymmetry = Vector3::Zero();
  /// c_i [1/(rad/s)]: gyro i gets c_i u_i |u_i| (1 ppm/(deg/s) = 1e-6 / (pi / 180) per rad/s).
  Vector3 gyro_rate_scale_factor = Vector3::Zero();
  /// K3_i [1/(m/s^2)^2]: accelerometer i gets K3_i u_i^3 (1 ug/g^3 = 1e-6 / 9.80665^2 per (m/s^2)^2).
  Vector3 accel_cubic_scale_factor = Vector3::Zero();
  /// K_ij [1/(m/s^2)], zero diagonal: accelerometer i gets K_ij u_i u_j, j != i (ug/g^2 as q).
  Matrix3 accel_cross_coupling = Matrix3::Zero();

  bool any() const;
};

/// True if a or c (the gyro's optional nonlinear terms) is not zero.
bool has_gyro_nonlinearity(const ImuExtraErrors& extra);

/// Step 1 of the header comment: the gyro increment compensated for the triad and a, c.
Vector3 compensate_gyro_increment(const TriadErrors& gyro, const ImuExtraErrors& extra, const Vector3& dtheta, double dt);

/// Size effect s_i = e_i . (W r_i), W = [omega x]^2 + [omega_dot x] (the extra specific force
/// sensed by accelerometer i, in b) [m/s^2].
Vector3 size_effect(const Matrix3& lever_arm, const Vector3& omega_ib_b, const Vector3& omega_dot_ib_b);

/// The raw samples around sample k that compensate_sample needs.
struct SampleWindow {
  Vector3 dtheta = Vector3::Zero();       // raw increments of sample k
  Vector3 dv = Vector3::Zero();
  Vector3 dtheta_prev = Vector3::Zero();  // of sample k - 1 (sample k itself at the first sample)
  Vector3 dtheta_next = Vector3::Zero();  // of sample k + 1 (sample k itself at the last sample)
  Vector3 dv_prev = Vector3::Zero();
  Vector3 dv_next = Vector3::Zero();
  double dt = 0.0;                        // interval of sample k [s]
  double span = 0.0;                      // time between the centres of prev and next [s]
};

/// Compensated sample and what the linearisation needs.
struct CompensatedSample {
  Vector3 dtheta_b = Vector3::Zero();     // compensated gyro increment [rad]
  Vector3 dv_b = Vector3::Zero();         // compensated accelerometer increment [m/s]
  Vector3 omega_ib_b = Vector3::Zero();   // mean rate of the sample [rad/s]
  Vector3 omega_dot_ib_b = Vector3::Zero();  // angular acceleration at mid-sample [rad/s^2]
  Vector3 f_eff_b = Vector3::Zero();      // dv_eff / dt [m/s^2]
  Vector3 z = Vector3::Zero();            // scaled accelerometer increment (step 2) [m/s]
  Vector3 D = Vector3::Zero();            // raw accelerometer rate difference (step 2) [m/s^2]
  Vector3 z_gyro = Vector3::Zero();       // scaled gyro increment (step 1) [rad]
};

/// Steps 1-4 of the header comment with the triad estimates and the extra terms.
CompensatedSample compensate_sample(const TriadErrors& gyro, const TriadErrors& accel, const ImuExtraErrors& extra,
                                    const SampleWindow& window);

}  // namespace sinscal
