#include "sinscal/mechanization/imu_extra_errors.hpp"

#include <cmath>

namespace sinscal {

bool ImuExtraErrors::any() const {
  return !accel_lever_arm.isZero(0.0) || !accel_quadratic_scale_factor.isZero(0.0) ||
         !gyro_g_sensitivity.isZero(0.0) || time_offset != 0.0 || has_gyro_nonlinearity(*this) ||
         !accel_cubic_scale_factor.isZero(0.0) || !accel_cross_coupling.isZero(0.0);
}

bool has_gyro_nonlinearity(const ImuExtraErrors& extra) {
  return !extra.gyro_scale_factor_asymmetry.isZero(0.0) || !extra.gyro_rate_scale_factor.isZero(0.0);
}

Vector3 compensate_gyro_increment(const TriadErrors& gyro, const ImuExtraErrors& extra, const Vector3& dtheta, double dt) {
  // Without a and c the triad model's own inverse (the same operations as before these terms).
  if (!has_gyro_nonlinearity(extra)) return compensate_increment(gyro, dtheta, dt);
  const Vector3 one_plus_k = Vector3::Ones() + gyro.scale_factor_error;
  const Vector3 z = (dtheta - gyro.bias * dt).cwiseQuotient(one_plus_k);
  Vector3 u;
  for (int i = 0; i < 3; ++i) {
    const double magnitude = std::abs(z(i));
    u(i) = z(i) - (extra.gyro_scale_factor_asymmetry(i) * magnitude + extra.gyro_rate_scale_factor(i) * z(i) * magnitude / dt) /
                      one_plus_k(i);
  }
  return u + gyro.installation * u;
}

Vector3 size_effect(const Matrix3& lever_arm, const Vector3& omega_ib_b, const Vector3& omega_dot_ib_b) {
  // a_i = omega x (omega x r_i) + omega_dot x r_i (Titterton & Weston 2004 sec. 8.4.3).
  const Matrix3 S = skew(omega_ib_b);
  const Matrix3 W = S * S + skew(omega_dot_ib_b);
  Vector3 s;
  for (int i = 0; i < 3; ++i) s(i) = W.row(i).dot(lever_arm.col(i));
  return s;
}

CompensatedSample compensate_sample(const TriadErrors& gyro, const TriadErrors& accel, const ImuExtraErrors& extra,
                                    const SampleWindow& w) {
  CompensatedSample out;
  const double dt = w.dt;
  // 1. gyro triad.
  const Vector3 dtheta_eff = compensate_gyro_increment(gyro, extra, w.dtheta, dt);
  out.z_gyro = (w.dtheta - gyro.bias * dt).cwiseQuotient(Vector3::Ones() + gyro.scale_factor_error);
  // 2. accelerometer: time shift, triad scale and bias, quadratic term, installation.
  out.D = (w.dv_next - w.dv_prev) / w.span;
  const Vector3 dv_s = w.dv + extra.time_offset * out.D;
  const Vector3 one_plus_k = Vector3::Ones() + accel.scale_factor_error;
  out.z = (dv_s - accel.bias * dt).cwiseQuotient(one_plus_k);
  Vector3 u;
  for (int i = 0; i < 3; ++i) {
    u(i) = out.z(i) - extra.accel_quadratic_scale_factor(i) * out.z(i) * out.z(i) / (one_plus_k(i) * dt);
    // Cubic and cross-coupling (zero without them: u unchanged).
    double nonlinear = extra.accel_cubic_scale_factor(i) * out.z(i) * out.z(i) * out.z(i) / dt;
    for (int j = 0; j < 3; ++j) {
      if (j != i) nonlinear += extra.accel_cross_coupling(i, j) * out.z(i) * out.z(j);
    }
    u(i) -= nonlinear / (one_plus_k(i) * dt);
  }
  const Vector3 dv_eff = u + accel.installation * u;
  out.f_eff_b = dv_eff / dt;
  // 3. rate and angular acceleration (central difference of the compensated gyro increments).
  const Vector3 dtheta_g = dtheta_eff - extra.gyro_g_sensitivity * dv_eff;
  out.omega_ib_b = dtheta_g / dt;
  const Vector3 dtheta_next = compensate_gyro_increment(gyro, extra, w.dtheta_next, dt);
  const Vector3 dtheta_prev = compensate_gyro_increment(gyro, extra, w.dtheta_prev, dt);
  out.omega_dot_ib_b = (dtheta_next - dtheta_prev) / (w.span * dt);
  // 4. size effect.
  out.dtheta_b = dtheta_g;
  out.dv_b = dv_eff - dt * size_effect(extra.accel_lever_arm, out.omega_ib_b, out.omega_dot_ib_b);
  return out;
}

}  // namespace sinscal
