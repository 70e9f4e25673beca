// Attitude algebra on SO(3): skew matrices, exp/log of rotation vectors, quaternions.
//
// Conventions (docs/formats.md section 1): C_n_b maps body vectors into n; quaternions are Hamilton, scalar
// first when written to files. A rotation vector phi gives C = exp([phi x]) (Rodrigues).
// References: Groves (2013) sections 2.2-2.3; Savage (1998) section 3.2.2; Sophus so3.hpp for the
// small-angle branches.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sinscal {

using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Quaternion = Eigen::Quaterniond;

/// [v x]: the cross-product matrix, skew(a) * b == a.cross(b).
Matrix3 skew(const Vector3& v);

/// Inverse of skew on the antisymmetric part: vee((M - M^T)/2).
Vector3 vee(const Matrix3& M);

/// Rodrigues: C = I + sin(t)/t [phi x] + (1 - cos t)/t^2 [phi x]^2, t = |phi| (Groves eq. 2.39).
/// Taylor branch for t^2 below 1e-10 (error below 1e-20).
Matrix3 exp_so3(const Vector3& phi);

/// Rotation vector of a rotation matrix, |phi| in [0, pi]. Near pi it uses the symmetric part
/// (C + I)/2 = u u^T, which stays accurate where the antisymmetric part vanishes.
Vector3 log_so3(const Matrix3& C);

/// Quaternion of the rotation vector phi: [cos(t/2), sin(t/2)/t phi] (Savage eq. 3.2.2.1-8),
/// Taylor branch for small t.
Quaternion quat_exp(const Vector3& phi);

/// Rotation vector of a unit quaternion (the shorter of q and -q), |phi| in [0, pi].
Vector3 quat_log(const Quaternion& q);

/// Right Jacobian of SO(3): exp(phi + d) ~ exp(phi) exp(J_r(phi) d) (Chirikjian; Sola 2018 eq. 143).
Matrix3 right_jacobian_so3(const Vector3& phi);

/// Closest proper rotation to M in the Frobenius norm (SVD), used to re-orthonormalise DCMs.
Matrix3 orthonormalize(const Matrix3& M);

}  // namespace sinscal
