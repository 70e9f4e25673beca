#include "sinscal/mechanization/coarse_alignment.hpp"

#include <stdexcept>

namespace sinscal {

namespace {
// Smallest |sin| of the angle between f and omega: below it the heading is undefined (at the poles
// omega_ie_n is vertical; 1e-3 is 0.06 deg from a pole).
constexpr double kMinSinAngle = 1e-3;

Matrix3 triad(const Vector3& primary, const Vector3& secondary) {
  const Vector3 r1 = primary.normalized();
  const Vector3 r2 = primary.cross(secondary).normalized();
  Matrix3 R;
  R.col(0) = r1;
  R.col(1) = r2;
  R.col(2) = r1.cross(r2);
  return R;
}
}  // namespace

Matrix3 coarse_alignment(const Vector3& f_ib_b, const Vector3& omega_ib_b, const EarthTerms& earth) {
  const Vector3 f_ib_n = -earth.g_n;  // at rest: f = -g (Groves eq. 5.101)
  const Vector3& omega_ie_n = earth.omega_ie_n;
  const double sin_n = f_ib_n.cross(omega_ie_n).norm() / (f_ib_n.norm() * omega_ie_n.norm());
  if (!(f_ib_b.norm() > 0.0) || !(omega_ib_b.norm() > 0.0)) {
    throw std::invalid_argument("coarse alignment: the mean specific force or rate is zero");
  }
  const double sin_b = f_ib_b.cross(omega_ib_b).norm() / (f_ib_b.norm() * omega_ib_b.norm());
  if (!(sin_n >= kMinSinAngle) || !(sin_b >= kMinSinAngle)) {
    throw std::invalid_argument(
        "coarse alignment: the specific force and the Earth rate are (nearly) parallel (at a pole, or a "
        "gyro bias as large as the Earth rate): the heading is undefined");
  }
  // C_n_b = R_n R_b^T (TRIAD, Shuster & Oh 1981).
  const Matrix3 R_n = triad(f_ib_n, omega_ie_n);
  const Matrix3 R_b = triad(f_ib_b, omega_ib_b);
  return R_n * R_b.transpose();
}

}  // namespace sinscal
