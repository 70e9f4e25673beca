#include "sinscal/mechanization/imu_axes.hpp"

#include <cmath>

namespace sinscal {

namespace {

Matrix3 unsigned_permutation(const Matrix3& C_b_imu) { return C_b_imu.cwiseAbs(); }

}  // namespace

bool is_proper_signed_permutation(const Matrix3& C_b_imu) {
  for (int i = 0; i < 3; ++i) {
    int row_entries = 0;
    int column_entries = 0;
    for (int j = 0; j < 3; ++j) {
      for (const double x : {C_b_imu(i, j), C_b_imu(j, i)}) {
        if (x != 0.0 && x != 1.0 && x != -1.0) return false;
      }
      row_entries += C_b_imu(i, j) != 0.0 ? 1 : 0;
      column_entries += C_b_imu(j, i) != 0.0 ? 1 : 0;
    }
    if (row_entries != 1 || column_entries != 1) return false;
  }
  return C_b_imu.determinant() == 1.0;  // exact: entries are 0 and +-1
}

bool keeps_axis_order(const Matrix3& C_b_imu) { return C_b_imu.isDiagonal(0.0); }

SignedAxis imu_axis_along_b(const Matrix3& C_b_imu, int b_axis) {
  int i = 0;
  while (i < 2 && C_b_imu(b_axis, i) == 0.0) ++i;
  return {i, C_b_imu(b_axis, i)};
}

Vector3 in_body_axes(const Matrix3& C_b_imu, const Vector3& v_imu) {
  Vector3 v_b;
  for (int b = 0; b < 3; ++b) {
    const SignedAxis along = imu_axis_along_b(C_b_imu, b);
    v_b(b) = along.sign * v_imu(along.axis);
  }
  return v_b;
}

TriadErrors triad_errors_in_imu_axes(const TriadErrors& errors_b, const Matrix3& C_b_imu) {
  const Matrix3& T = C_b_imu;
  TriadErrors e;
  e.bias = T.transpose() * errors_b.bias;
  e.scale_factor_error = unsigned_permutation(T).transpose() * errors_b.scale_factor_error;
  e.installation = T.transpose() * errors_b.installation * T;
  return e;
}

TriadErrors triad_errors_in_body_axes(const TriadErrors& errors_imu, const Matrix3& C_b_imu) {
  const Matrix3& T = C_b_imu;
  TriadErrors e;
  e.bias = T * errors_imu.bias;
  e.scale_factor_error = unsigned_permutation(T) * errors_imu.scale_factor_error;
  e.installation = T * errors_imu.installation * T.transpose();
  return e;
}

ImuParameters imu_parameters_in_imu_axes(const ImuParameters& parameters_b, const Matrix3& C_b_imu) {
  return {triad_errors_in_imu_axes(parameters_b.gyro, C_b_imu),
          triad_errors_in_imu_axes(parameters_b.accelerometer, C_b_imu)};
}

ImuParameters imu_parameters_in_body_axes(const ImuParameters& parameters_imu, const Matrix3& C_b_imu) {
  return {triad_errors_in_body_axes(parameters_imu.gyro, C_b_imu),
          triad_errors_in_body_axes(parameters_imu.accelerometer, C_b_imu)};
}

ImuExtraErrors imu_extra_in_imu_axes(const ImuExtraErrors& extra_b, const Matrix3& C_b_imu) {
  const Matrix3& T = C_b_imu;
  ImuExtraErrors e;
  e.accel_lever_arm = T.transpose() * extra_b.accel_lever_arm * unsigned_permutation(T);
  e.accel_quadratic_scale_factor = T.transpose() * extra_b.accel_quadratic_scale_factor;
  e.gyro_g_sensitivity = T.transpose() * extra_b.gyro_g_sensitivity * T;
  e.time_offset = extra_b.time_offset;
  // Even terms (a |u|) change sign with their axis, odd ones (c u |u|, K3 u^3) do not; K_ij u_i u_j
  // takes the sign of axis j: K_b = |T| K_imu T^T.
  e.gyro_scale_factor_asymmetry = T.transpose() * extra_b.gyro_scale_factor_asymmetry;
  e.gyro_rate_scale_factor = unsigned_permutation(T).transpose() * extra_b.gyro_rate_scale_factor;
  e.accel_cubic_scale_factor = unsigned_permutation(T).transpose() * extra_b.accel_cubic_scale_factor;
  e.accel_cross_coupling = unsigned_permutation(T).transpose() * extra_b.accel_cross_coupling * T;
  return e;
}

ImuExtraErrors imu_extra_in_body_axes(const ImuExtraErrors& extra_imu, const Matrix3& C_b_imu) {
  const Matrix3& T = C_b_imu;
  ImuExtraErrors e;
  e.accel_lever_arm = T * extra_imu.accel_lever_arm * unsigned_permutation(T).transpose();
  e.accel_quadratic_scale_factor = T * extra_imu.accel_quadratic_scale_factor;
  e.gyro_g_sensitivity = T * extra_imu.gyro_g_sensitivity * T.transpose();
  e.time_offset = extra_imu.time_offset;
  e.gyro_scale_factor_asymmetry = T * extra_imu.gyro_scale_factor_asymmetry;
  e.gyro_rate_scale_factor = unsigned_permutation(T) * extra_imu.gyro_rate_scale_factor;
  e.accel_cubic_scale_factor = unsigned_permutation(T) * extra_imu.accel_cubic_scale_factor;
  e.accel_cross_coupling = unsigned_permutation(T) * extra_imu.accel_cross_coupling * T.transpose();
  return e;
}

}  // namespace sinscal
