// A three-axis turntable's geometry and the gimbal-angle <-> attitude chain.
//
// Frames: n = ENU at the site; t = the table's base (its zero azimuth and its level); o, m, i = the
// outer, middle and inner gimbal frames; b = the IMU body frame, fixed to the inner frame and equal
// to it (the IMU is mounted with its axes along the inner frame's; a mounting rotation is part of
// the installation the calibration estimates). Each axis is a signed coordinate axis of its parent
// frame (outer in t, middle in o, inner in m) and turns its frame by the reported angle minus its
// zero offset (the reading at which the frame is physically at zero):
//   C_n_b = C_n_t  R(a_o, theta_o - z_o)  R(a_m, theta_m - z_m)  R(a_i, theta_i - z_i)
//   C_n_t = R(e_x, level_x) R(e_y, level_y) R(e_z, -azimuth)
// with R(a, alpha) = exp(alpha [a x]) (active, right-handed), level_x / level_y the base's tilt
// about east / north, and azimuth the heading of the base's y axis from north, clockwise (a base
// turned east by azimuth: t_y points to sin(az) east + cos(az) north).
//
// Inverse (Davenport angles with orthogonal consecutive axes; Shuster & Markley 2003): with
// R = C_t_n C_n_b = R1(alpha1) R2(alpha2) R3(alpha3) (alpha_k = theta_k - z_k),
//   a1^T R a3 = (a1.a3) cos alpha2 + a1.(a2 x a3) sin alpha2 = cos(alpha2 - lambda),
//   lambda = atan2(a1.(a2 x a3), a1.a3)          (R1 fixes a1, R3 fixes a3),
// two branches alpha2 = lambda +- atan2(|a1 x R a3|, a1^T R a3); then alpha1 turns R2 a3 into R a3 about a1, and
// alpha3 turns R2^T a1 into R^T a1 about a3 (both in the plane normal to the axis). Gimbal lock
// (R2 a3 parallel to a1: the outer and inner axes aligned) leaves only alpha1 +- alpha3 defined:
// the inner angle keeps the hint's value (0 without a hint) and the outer takes the rest, so the
// attitude is still exact.
#pragma once

#include <array>
#include <optional>

#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

/// A signed coordinate axis (+x, -z, ...).
struct GimbalAxis {
  int index = 2;       // 0 = x, 1 = y, 2 = z
  double sign = 1.0;   // +1 or -1
  Vector3 vector() const { return sign * Vector3::Unit(index); }
};

struct TurntableGeometry {
  GimbalAxis outer{2, 1.0};    // in the base frame t (default: vertical, azimuth)
  GimbalAxis middle{0, 1.0};   // in the outer frame (default: x)
  GimbalAxis inner{1, 1.0};    // in the middle frame (default: y)
  Vector3 zero_offset = Vector3::Zero();  // reading of (outer, middle, inner) at the physical zero [rad]
  double azimuth = 0.0;        // heading of the base's y axis from north, clockwise [rad]
  double level_x = 0.0;        // tilt of the base about east [rad]
  double level_y = 0.0;        // tilt of the base about north [rad]
};

/// Throws std::invalid_argument unless consecutive axes are orthogonal (outer/middle, middle/inner)
/// and every value is finite.
void validate(const TurntableGeometry& geometry);

/// Gimbal angles (outer, middle, inner) as reported [rad].
using GimbalAngles = Vector3;

/// C_n_b of the reported gimbal angles.
Matrix3 gimbal_to_C_n_b(const TurntableGeometry& geometry, const GimbalAngles& angles);

/// The base frame's attitude C_n_t (azimuth and level).
Matrix3 table_base_C_n_t(const TurntableGeometry& geometry);

struct GimbalSolution {
  GimbalAngles angles = GimbalAngles::Zero();  // reported angles [rad]
  bool gimbal_lock = false;                    // outer and inner axes aligned: the split is the hint's
};

/// Reported gimbal angles of an attitude. Without a hint: the middle angle's branch nearer zero,
/// angles in (-pi, pi]. With a hint (e.g. the previous sample's angles): the branch nearer the hint,
/// each angle unwrapped to within pi of the hint (a continuous record).
GimbalSolution C_n_b_to_gimbal(const TurntableGeometry& geometry, const Matrix3& C_n_b,
                               const std::optional<GimbalAngles>& hint = std::nullopt);

}  // namespace sinscal
