// The IMU's own axes against the body frame b (docs/formats.md section 4, run.json "imu_axes").
//
// T = C_b_imu maps a vector in the IMU's axes into b: v_b = T v_imu. It is a signed permutation
// with det T = +1 (column i is the b axis, with its sign, along which IMU axis i points). |T| is
// T with its signs dropped (the permutation alone).
//
// The docs/formats.md section 2 model in the IMU's axes,
//   x_meas_imu = (I + diag(k_imu)) (I + dC_imu)^-1 x_imu + bias_imu,   x_imu = T^T x_b,
// multiplied by T is the same model in b (T diag(k) T^T = diag(|T| k) for a signed permutation):
//   x_meas_b = T x_meas_imu = (I + diag(k_b)) (I + dC_b)^-1 x_b + bias_b,
//   bias_b = T bias_imu,   k_b = |T| k_imu,   dC_b = T dC_imu T^T   (exact, not a linearisation),
// so the filter works in b and its estimates go back with
//   bias_imu = T^T bias_b, k_imu = |T|^T k_b, dC_imu = T^T dC_b T.
// The real-data terms (imu_extra_errors.hpp) map as what they are: the g-sensitivity is a matrix
// from specific force to rate (G_imu = T^T G_b T); a quadratic scale factor is odd in the axis
// sign (q_imu = T^T q_b); the time offset is a scalar; the accelerometer lever arms are vectors,
// one per accelerometer: column j of R_imu is accelerometer j's position in the IMU's axes,
// R_imu = T^T R_b |T|, measured from the same point (the accelerometer along b's x).
#pragma once

#include "sinscal/mechanization/imu_extra_errors.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// True if C_b_imu is a signed permutation matrix (entries 0, +1, -1, one non-zero per row and
/// column) with determinant +1.
bool is_proper_signed_permutation(const Matrix3& C_b_imu);

/// True if T is diagonal (axes kept in order, at most their signs flipped).
bool keeps_axis_order(const Matrix3& C_b_imu);

/// The IMU axis along b axis `b_axis` (0-2) and its sign: the non-zero entry of row b_axis of T.
struct SignedAxis {
  int axis = 0;
  double sign = 1.0;
};
SignedAxis imu_axis_along_b(const Matrix3& C_b_imu, int b_axis);

/// v_b = C_b_imu v_imu by permuting and signing the entries (no products with the zero entries: an
/// infinite or NaN entry stays in its own axis instead of turning the others into NaN).
Vector3 in_body_axes(const Matrix3& C_b_imu, const Vector3& v_imu);

/// The triad's parameters expressed in the IMU's axes, from those in b (and back).
TriadErrors triad_errors_in_imu_axes(const TriadErrors& errors_b, const Matrix3& C_b_imu);
TriadErrors triad_errors_in_body_axes(const TriadErrors& errors_imu, const Matrix3& C_b_imu);

ImuParameters imu_parameters_in_imu_axes(const ImuParameters& parameters_b, const Matrix3& C_b_imu);
ImuParameters imu_parameters_in_body_axes(const ImuParameters& parameters_imu, const Matrix3& C_b_imu);

ImuExtraErrors imu_extra_in_imu_axes(const ImuExtraErrors& extra_b, const Matrix3& C_b_imu);
ImuExtraErrors imu_extra_in_body_axes(const ImuExtraErrors& extra_imu, const Matrix3& C_b_imu);

}  // namespace sinscal
