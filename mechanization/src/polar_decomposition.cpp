#include "sinscal/mechanization/polar_decomposition.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <stdexcept>

namespace sinscal {

namespace {
// R * P reproduces C to a few ulps of |C| for any finite C (backward-stable SVD); a larger
// mismatch means the SVD failed and is reported instead of returned.
constexpr double kReconstructionTolerance = 1e-12;

Vector3 mu_from_off_diagonal(const Matrix3& M) { return Vector3(M(1, 2), M(0, 2), M(0, 1)); }
}  // namespace

DecompositionAngles make_decomposition_angles(const Vector3& mu, const Vector3& eta) {
  DecompositionAngles angles;
  angles.mu = mu;
  angles.eta = eta;
  angles.mu_inf = mu.lpNorm<Eigen::Infinity>();
  angles.mu_l2 = mu.norm();
  angles.eta_inf = eta.lpNorm<Eigen::Infinity>();
  angles.eta_l2 = eta.norm();
  return angles;
}

DecompositionAngles first_order_angles(const Matrix3& dC) {
  const Matrix3 symmetric_part = (dC + dC.transpose()) * 0.5;
  return make_decomposition_angles(mu_from_off_diagonal(symmetric_part), vee(dC));
}

PolarDecomposition polar_decompose(const Matrix3& C) {
  if (!C.allFinite()) {
    throw std::invalid_argument("polar_decompose: the matrix has non-finite entries");
  }
  // C = U S V^T. Higham (2008) theorem 8.1: R = U V^T, P = V S V^T = R^T C. det(U V^T) has the
  // sign of det C, so for det C > 0 R is proper and P positive definite without any sign fix. For
  // det C < 0 the usual fix (flip the smallest singular direction, R = U diag(1,1,-1) V^T) keeps
  // R proper but makes P indefinite: no decomposition of the SPEC's kind exists, so reject C.
  if (!(C.determinant() > 0.0)) {
    throw std::invalid_argument(
        "polar_decompose: det C <= 0 (singular or a reflection): no proper rotation R with a "
        "positive-definite P");
  }
  const Eigen::JacobiSVD<Matrix3> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  PolarDecomposition result;
  result.R = svd.matrixU() * svd.matrixV().transpose();
  if (!(result.R.determinant() > 0.0)) {
    // Only reachable when det C > 0 is round-off of a numerically singular C.
    throw std::invalid_argument("polar_decompose: C is numerically singular");
  }
  // P = R^T C = V S V^T, symmetrised so that P == P^T exactly rather than to round-off.
  const Matrix3 P = result.R.transpose() * C;
  result.P = (P + P.transpose()) * 0.5;

  const double mismatch = (result.R * result.P - C).norm();
  if (!(mismatch <= kReconstructionTolerance * std::max(1.0, C.norm()))) {
    throw std::runtime_error("polar_decompose: SVD failed to reproduce the matrix (R P != C)");
  }

  result.exact = make_decomposition_angles(mu_from_off_diagonal(result.P), log_so3(result.R));
  result.first_order = first_order_angles(C - Matrix3::Identity());
  return result;
}

PolarDecomposition decompose_installation(const Matrix3& dC) {
  return polar_decompose(Matrix3::Identity() + dC);
}

Matrix3 symmetric_from_mu(const Vector3& mu) {
  Matrix3 S;
  S << 0.0, mu.z(), mu.y(),  //
      mu.z(), 0.0, mu.x(),   //
      mu.y(), mu.x(), 0.0;
  return S;
}

Matrix3 compose_polar(const Vector3& mu, const Vector3& eta) {
  return exp_so3(eta) * (Matrix3::Identity() + symmetric_from_mu(mu));
}

Matrix3 first_order_installation(const Vector3& mu, const Vector3& eta) {
  return skew(eta) + symmetric_from_mu(mu);
}

InstallationModel triad_installation_model(InstallationModel model, bool accelerometer) {
  if (model != InstallationModel::gyro_full_accel_lower) return model;
  return accelerometer ? InstallationModel::lower_triangular : InstallationModel::full;
}

Matrix3 installation_model_matrix(const Matrix3& dC, InstallationModel model) {
  switch (model) {
    case InstallationModel::full:
      return dC;
    case InstallationModel::misalignment:
      // First-order eta: the residual dC - [eta x] is then exactly the symmetric part, the
      // non-orthogonality the model leaves out (docs/formats.md section 3 defines the residual to first order).
      return skew(vee(dC));
    case InstallationModel::lower_triangular: {
      Matrix3 lower = Matrix3::Zero();
      lower.triangularView<Eigen::StrictlyLower>() = dC;
      return lower;
    }
    case InstallationModel::gyro_full_accel_lower:
      throw std::invalid_argument("installation_model_matrix: gyro-full-accel-lower is a model per triad "
                                  "(triad_installation_model)");
  }
  throw std::invalid_argument("installation_model_matrix: unknown model");
}

Matrix3 installation_residual(const Matrix3& dC, InstallationModel model) {
  return dC - installation_model_matrix(dC, model);
}

}  // namespace sinscal
