// The sensor error model of docs/formats.md section 2, one type for both the gyro and the accelerometer triad:
//
//   x_meas = (I + diag(k)) * (I + dC)^-1 * x_b + bias + noise
//   x_b    = (I + dC) * (I + diag(k))^-1 * (x_meas - bias)          (compensation)
//
// x_b is omega_ib_b or f_ib_b; increments (dtheta, dv) follow the same model with bias * dt.
// C = I + dC maps the sensor frame (g~ or a~) into the body frame b.
#pragma once

#include <array>
#include <utility>

#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

/// Parameters of one triad (SI: bias in rad/s or m/s^2, k and dC dimensionless / rad).
struct TriadErrors {
  Vector3 bias = Vector3::Zero();                // [sensor output unit]
  Vector3 scale_factor_error = Vector3::Zero();  // k [-]
  Matrix3 installation = Matrix3::Zero();        // dC, zero diagonal [rad]
};

/// The errors of a whole IMU (docs/formats.md section 4's parameter file): the same model for both triads.
struct ImuParameters {
  TriadErrors gyro;           // bias [rad/s]
  TriadErrors accelerometer;  // bias [m/s^2]
};

/// The 12 parameters of a triad as a vector, in the order of the state names of docs/formats.md section 5:
/// bias[0..2], scale_factor_error[0..2], installation[i][j] for the off-diagonal (i, j) row by row.
struct TriadParam {
  static constexpr int bias = 0;
  static constexpr int scale_factor_error = 3;
  static constexpr int installation = 6;
  static constexpr int size = 12;
};
using TriadParamVector = Eigen::Matrix<double, TriadParam::size, 1>;
using TriadJacobian = Eigen::Matrix<double, 3, TriadParam::size>;

/// Off-diagonal entries (i, j) of dC in state order.
inline constexpr std::array<std::pair<int, int>, 6> kInstallationEntries = {
    {{0, 1}, {0, 2}, {1, 0}, {1, 2}, {2, 0}, {2, 1}}};

TriadParamVector pack(const TriadErrors& errors);
TriadErrors unpack(const TriadParamVector& p);

/// Ideal sensor output (no noise) for the true quantity x_b.
Vector3 measure(const TriadErrors& e, const Vector3& x_b);
/// Ideal increment output for the true increment dx_b over dt.
Vector3 measure_increment(const TriadErrors& e, const Vector3& dx_b, double dt);

/// Compensation of a measured rate / specific force (exact inverse of measure()).
Vector3 compensate(const TriadErrors& e, const Vector3& x_meas);
/// Compensation of a measured increment over dt.
Vector3 compensate_increment(const TriadErrors& e, const Vector3& dx_meas, double dt);

/// J_comp_p: Jacobian of compensate_increment(e, dx_meas, dt) with respect to the 12 parameters
/// at e (exact derivative, not the small-error approximation). With dt = 1 and a rate it is the
/// Jacobian of compensate().
///   d/d bias  = -(I + dC)(I + K)^-1 dt
///   d/d k_i   = -(I + dC) e_i z_i / (1 + k_i),  z = (I + K)^-1 (dx_meas - bias dt)
///   d/d dC_ij = e_i z_j
TriadJacobian compensation_jacobian(const TriadErrors& e, const Vector3& dx_meas, double dt);

}  // namespace sinscal
