// The IMU's lever arm from the turntable's rotation centre: the IMU reference point (the
// x accelerometer) sits at r (in b) from the point of the table that does not move, so the IMU
// point is not at rest while the table turns. In the ENU frame at the centre (Earth-fixed):
//   v_n = C_n_b (omega_nb_b x r)       (the lever-arm velocity of a rigid body whose centre is at
//                                       rest in n, Groves 2013 sec. 2.5)
// with omega_nb_b = omega_ib_b - C_b_n omega_ie_n from the compensated gyro. The specific force the
// accelerometers sense already contains the point's acceleration (and the Coriolis term
// 2 omega_ie x v), so the strapdown solution integrates to this velocity: only the zero-velocity
// observation changes. It becomes
//   z = v_nav - C_n_b (omega_nb_b x r_est) = dv - C_n_b [omega_nb_b x] dr + noise,  dr = r_est - r_true
// (error = estimate minus truth), so H has -C_n_b [omega_nb_b x] in the group's columns.
// Neglected (second order): the attitude error phi and the gyro errors inside C_n_b and omega_nb_b,
// |phi| |v| < 10 arcsec x 17 mm/s = 1e-6 m/s and 0.1 deg/h x 0.1 m = 5e-8 m/s, against the
// observation's 1e-4 m/s.
//
// Known lever arm: CalibrationConfig::table_lever_arm, no state. Estimated: the term
// `table-lever-arm` adds the group table_lever_arm[i] (i = 0, 1, 2: x, y, z in b) [m], initial value
// the known one. It is a property of the mounting, not of the IMU: compensate has nothing to apply.
#pragma once

#include <Eigen/Core>

#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

inline constexpr const char* kTableLeverArmGroup = "table_lever_arm";

/// Appends the 3-state group table_lever_arm[0..2] with prior 1-sigma `sigma` [m] and initial value
/// `initial` [m].
void add_table_lever_arm_group(StateLayout& layout, double sigma, const Vector3& initial);

/// The velocity of the IMU point in n: C_n_b (omega_nb_b x r) [m/s].
Vector3 table_lever_arm_velocity(const Matrix3& C_n_b, const Vector3& omega_nb_b, const Vector3& r);

/// J_v_r = d v_n / d r = C_n_b [omega_nb_b x] (the observation's H columns are -J_v_r).
Matrix3 table_lever_arm_jacobian(const Matrix3& C_n_b, const Vector3& omega_nb_b);

}  // namespace sinscal
