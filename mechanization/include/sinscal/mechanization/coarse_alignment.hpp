// Analytic coarse alignment of a static IMU from gravity and the Earth rate (TRIAD).
//
// At rest at the site, the mean specific force and inertial rate in b are
//   f_ib_b = C_b_n (-g_n) = C_b_n (0, 0, g),   omega_ib_b = C_b_n omega_ie_n,  omega_ie_n = Omega (0, cos L, sin L)
// (n = ENU). Two non-parallel vector pairs fix C_n_b; with the better-known specific force as the
// primary vector (Shuster & Oh 1981 TRIAD; Groves 2013 sec. 5.6.2 eq. 5.101; Titterton & Weston
// 2004 sec. 10.2.1):
//   r1 = f / |f|,   r2 = (f x omega) / |f x omega|,   r3 = r1 x r2   (in both frames)
//   C_n_b = [r1_n r2_n r3_n] [r1_b r2_b r3_b]^T.
// The level follows from f alone; the heading from the horizontal Earth rate, Omega cos L, so a gyro
// bias b_h perpendicular to f gives a heading error of about b_h / (Omega cos L) (Groves eq. 5.103):
// usable where |b_h| << Omega cos L (navigation grade), meaningless at the poles.
#pragma once

#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

/// The attitude C_n_b from the mean specific force f_ib_b [m/s^2] and inertial rate omega_ib_b
/// [rad/s] of a static interval, at the site of `earth` (its omega_ie_n). Throws
/// std::invalid_argument when f or omega is zero or they are parallel (|sin angle| < 1e-3: at a pole).
Matrix3 coarse_alignment(const Vector3& f_ib_b, const Vector3& omega_ib_b, const EarthTerms& earth);

}  // namespace sinscal
