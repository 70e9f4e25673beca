#include "sinscal/mechanization/turntable_geometry.hpp"

#include <cmath>
#include <stdexcept>

#include "sinscal/mechanization/units.hpp"

namespace sinscal {

namespace {
using units::kPi;
// Gimbal lock: |sin| of the angle between the outer axis and the turned inner axis below this (the
// angles of one sample then split arbitrarily; 1e-9 rad keeps the remaining solve well conditioned).
constexpr double kGimbalLockSin = 1e-9;

Matrix3 axis_rotation(const Vector3& axis, double angle) { return exp_so3(angle * axis); }

// Angle of the rotation about unit `axis` taking `from` to `to` (both projected on the plane normal to it).
double angle_about(const Vector3& axis, const Vector3& from, const Vector3& to) {
  const Vector3 p = from - axis.dot(from) * axis;
  const Vector3 q = to - axis.dot(to) * axis;
  return std::atan2(axis.dot(p.cross(q)), p.dot(q));
}

double wrap_pi(double angle) {
  double a = std::remainder(angle, 2.0 * kPi);  // [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

// The 2 pi equivalent of `angle` nearest `reference`.
double unwrap_near(double angle, double reference) { return reference + wrap_pi(angle - reference); }
}  // namespace

void validate(const TurntableGeometry& g) {
  for (const GimbalAxis* a : {&g.outer, &g.middle, &g.inner}) {
    if (a->index < 0 || a->index > 2 || std::abs(std::abs(a->sign) - 1.0) != 0.0) {
      throw std::invalid_argument("turntable geometry: an axis must be +-x, +-y or +-z");
    }
  }
  if (g.outer.index == g.middle.index || g.middle.index == g.inner.index) {
    throw std::invalid_argument("turntable geometry: the middle axis must be orthogonal to the outer and the inner axes");
  }
  if (!g.zero_offset.allFinite() || !std::isfinite(g.azimuth) || !std::isfinite(g.level_x) || !std::isfinite(g.level_y)) {
    throw std::invalid_argument("turntable geometry: offsets, azimuth and level must be finite");
  }
}

Matrix3 table_base_C_n_t(const TurntableGeometry& g) {
  return axis_rotation(Vector3::UnitX(), g.level_x) * axis_rotation(Vector3::UnitY(), g.level_y) *
         axis_rotation(Vector3::UnitZ(), -g.azimuth);
}

Matrix3 gimbal_to_C_n_b(const TurntableGeometry& g, const GimbalAngles& angles) {
  const Vector3 alpha = angles - g.zero_offset;
  return table_base_C_n_t(g) * axis_rotation(g.outer.vector(), alpha(0)) * axis_rotation(g.middle.vector(), alpha(1)) *
         axis_rotation(g.inner.vector(), alpha(2));
}

GimbalSolution C_n_b_to_gimbal(const TurntableGeometry& g, const Matrix3& C_n_b, const std::optional<GimbalAngles>& hint) {
  const Vector3 a1 = g.outer.vector();
  const Vector3 a2 = g.middle.vector();
  const Vector3 a3 = g.inner.vector();
  const Matrix3 R = table_base_C_n_t(g).transpose() * C_n_b;
  const std::optional<Vector3> alpha_hint =
      hint ? std::optional<Vector3>(*hint - g.zero_offset) : std::nullopt;

  // Middle angle: a1^T R a3 = cos(alpha2 - lambda).
  const double lambda = std::atan2(a1.dot(a2.cross(a3)), a1.dot(a3));
  // |alpha2 - lambda| from atan2 of the parallel and normal parts of R a3 (acos would lose half the
  // digits near the lock).
  const Vector3 w = R * a3;
  const double spread = std::atan2(a1.cross(w).norm(), a1.dot(w));
  const double candidates[2] = {wrap_pi(lambda + spread), wrap_pi(lambda - spread)};
  const auto distance = [&](double alpha2) {
    return alpha_hint ? std::abs(wrap_pi(alpha2 - (*alpha_hint)(1))) : std::abs(alpha2);
  };
  double alpha2 = candidates[0];
  if (distance(candidates[1]) < distance(candidates[0]) - 1e-15) alpha2 = candidates[1];

  GimbalSolution solution;
  const Matrix3 R2 = axis_rotation(a2, alpha2);
  const Vector3 v = R2 * a3;  // the inner axis in the outer frame
  double alpha1 = 0.0;
  double alpha3 = 0.0;
  if (a1.cross(v).norm() < kGimbalLockSin) {
    // Gimbal lock: keep the hint's inner angle, solve the outer one from a vector normal to a1.
    solution.gimbal_lock = true;
    alpha3 = alpha_hint ? (*alpha_hint)(2) : 0.0;
    const Matrix3 M = R * axis_rotation(a3, alpha3).transpose() * R2.transpose();  // = R1(alpha1)
    alpha1 = angle_about(a1, a2, M * a2);
  } else {
    alpha1 = angle_about(a1, v, R * a3);
    const Vector3 u = R2.transpose() * a1;           // the outer axis in the inner frame
    alpha3 = -angle_about(a3, u, R.transpose() * a1);  // R3(-alpha3) u = R^T a1
  }
  Vector3 alpha(alpha1, alpha2, alpha3);
  if (alpha_hint) {
    for (int k = 0; k < 3; ++k) alpha(k) = unwrap_near(alpha(k), (*alpha_hint)(k));
  } else {
    for (int k = 0; k < 3; ++k) alpha(k) = wrap_pi(alpha(k));
  }
  solution.angles = alpha + g.zero_offset;
  return solution;
}

}  // namespace sinscal
