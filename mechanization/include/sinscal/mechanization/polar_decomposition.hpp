// Polar decomposition of an installation matrix into misalignment and non-orthogonality
// (docs/formats.md section 3), and the simplified installation models a user would compensate with.
//
//   C = I + dC = R * P,   R = U V^T (proper rotation),   P = V S V^T (symmetric positive definite)
//
// from the SVD C = U S V^T (Higham 2008, "Functions of Matrices", theorem 8.1). C maps the sensor
// frame (g~ or a~) into the body frame b (docs/formats.md section 2), so C = R P reads: first the symmetric
// stretch P of the non-orthogonal sensor axes, then the rigid rotation R of the whole triad.
//
//   misalignment angles   eta = log(R)                       (R ~ I + [eta x])
//   non-orthogonal angles mu  = (P(1,2), P(0,2), P(0,1))     (P ~ I + S(mu))
//
//            [ 0    mu_z mu_y ]
//   S(mu) =  [ mu_z 0    mu_x ]      first-order form: S(mu) = off-diagonal of (dC + dC^T)/2,
//            [ mu_y mu_x 0    ]                        [eta x] = (dC - dC^T)/2.
//
// The exact (SVD) and first-order angles differ at second order in the angles. All angles [rad].
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

/// The angles of one form (exact or first order) of the decomposition, with their norms.
struct DecompositionAngles {
  Vector3 mu = Vector3::Zero();   // non-orthogonal angles (mu_x, mu_y, mu_z) [rad]
  Vector3 eta = Vector3::Zero();  // misalignment angles, a rotation vector (eta_x, eta_y, eta_z) [rad]
  double mu_inf = 0.0;            // L-infinity norm of mu, max_i |mu_i| [rad]
  double mu_l2 = 0.0;             // L2 norm of mu [rad]
  double eta_inf = 0.0;           // L-infinity norm of eta [rad]
  double eta_l2 = 0.0;            // L2 norm of eta [rad]
};

/// The polar factors of C and the angles of both forms.
struct PolarDecomposition {
  Matrix3 R = Matrix3::Identity();  // orthogonal factor, det R = +1 (misalignment)
  Matrix3 P = Matrix3::Identity();  // symmetric positive-definite factor (non-orthogonality)
  DecompositionAngles exact;        // eta = log_so3(R), mu = off-diagonal of P
  DecompositionAngles first_order;  // from the symmetric / antisymmetric parts of dC = C - I
};

/// mu and eta together with their L-infinity and L2 norms.
DecompositionAngles make_decomposition_angles(const Vector3& mu, const Vector3& eta);

/// Polar decomposition of a general C (not necessarily unit diagonal). The first-order form uses
/// only the off-diagonal entries of C - I. Throws std::invalid_argument if C is not finite or
/// det C <= 0 (then no proper R with a positive-definite P exists).
PolarDecomposition polar_decompose(const Matrix3& C);

/// Polar decomposition of the installation matrix C = I + dC (dC of docs/formats.md section 2).
PolarDecomposition decompose_installation(const Matrix3& dC);

/// The first-order form alone: mu from (dC + dC^T)/2, eta = vee((dC - dC^T)/2). Diagonal of dC ignored.
DecompositionAngles first_order_angles(const Matrix3& dC);

/// S(mu): the symmetric zero-diagonal matrix with S(1,2) = mu_x, S(0,2) = mu_y, S(0,1) = mu_z.
Matrix3 symmetric_from_mu(const Vector3& mu);

/// The inverse construction: C = exp([eta x]) * (I + S(mu)). Its exact decomposition returns mu and
/// eta (for I + S(mu) positive definite and |eta| < pi). Note C - I has a second-order diagonal.
Matrix3 compose_polar(const Vector3& mu, const Vector3& eta);

/// The first-order construction: dC = [eta x] + S(mu) (zero diagonal, a valid SPEC dC). Its
/// first-order decomposition returns mu and eta exactly.
Matrix3 first_order_installation(const Vector3& mu, const Vector3& eta);

/// Simplified installation models (docs/formats.md section 3).
enum class InstallationModel {
  full,              // dC_model = dC (all six angles)
  misalignment,      // dC_model = [eta x] with the first-order eta = (dC - dC^T)/2 (three angles)
  lower_triangular,  // dC_model = the entries of dC below the diagonal (three angles)
  // Per triad (a filter model): the gyro triad full, the accelerometer triad lower-triangular.
  // PSINS's model (sysclbt.m: Kg full, Ka lower triangular): the accelerometer triad's x axis and
  // xy plane define the body frame, the natural choice when no reference attitude fixes it.
  gyro_full_accel_lower,
};

/// The model of one triad under `model`: gyro_full_accel_lower resolves to full for the gyro and
/// lower_triangular for the accelerometer; the others apply to both triads.
InstallationModel triad_installation_model(InstallationModel model, bool accelerometer);

inline constexpr std::array<InstallationModel, 3> kInstallationModels = {
    InstallationModel::full, InstallationModel::misalignment, InstallationModel::lower_triangular};

// The models' names on the command line and in files: io/option_names.hpp.

/// dC_model: the installation matrix a user compensating with `model` would apply. Its diagonal is
/// zero except for `full`, which returns dC unchanged. A per-triad model (gyro_full_accel_lower)
/// throws std::invalid_argument: resolve it with triad_installation_model first.
Matrix3 installation_model_matrix(const Matrix3& dC, InstallationModel model);

/// The residual installation error after compensating with `model`: dC - dC_model (first order).
/// full: 0; misalignment: (dC + dC^T)/2, symmetric (= S(mu) of the first-order form for a
/// zero-diagonal dC); lower-triangular: the entries of dC on and above the diagonal.
Matrix3 installation_residual(const Matrix3& dC, InstallationModel model);

}  // namespace sinscal
