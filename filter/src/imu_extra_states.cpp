#include "sinscal/filter/imu_extra_states.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "sinscal/mechanization/units.hpp"

namespace sinscal {

namespace {
using units::kDegPerHour;
using units::kStandardGravity;

// ImuExtraJacobian's rows: the compensated rate omega_ib_b, then the specific force dv_b / dt.
constexpr int kRateRow = 0;
constexpr int kForceRow = 3;
// Offsets of the terms in ImuExtraJacobian's 19 columns.
constexpr int kLeverArmColumn = 0;
constexpr int kQuadraticColumn = 6;
constexpr int kGSensitivityColumn = 9;
constexpr int kTimeOffsetColumn = 18;
constexpr int kAsymmetryColumn = 19;
constexpr int kRateScaleFactorColumn = 22;
constexpr int kCubicColumn = 25;
constexpr int kCrossCouplingColumn = 28;
static_assert(kCrossCouplingColumn + 6 == kImuExtraTermCount, "the columns cover ImuExtraJacobian");
// The off-diagonal entries (i, j) of the cross-coupling matrix in state order.
constexpr int kCrossCouplingEntries[6][2] = {{0, 1}, {0, 2}, {1, 0}, {1, 2}, {2, 0}, {2, 1}};

std::string ij(int i, int j) { return "[" + std::to_string(i) + "][" + std::to_string(j) + "]"; }

struct TermGroup {
  const char* name;
  int column;  // first column in ImuExtraJacobian
  int size;
};
constexpr TermGroup kGroups[] = {{kLeverArmGroup, kLeverArmColumn, 6},
                                 {kQuadraticScaleFactorGroup, kQuadraticColumn, 3},
                                 {kGSensitivityGroup, kGSensitivityColumn, 9},
                                 {kTimeOffsetGroup, kTimeOffsetColumn, 1},
                                 {kScaleFactorAsymmetryGroup, kAsymmetryColumn, 3},
                                 {kRateScaleFactorGroup, kRateScaleFactorColumn, 3},
                                 {kCubicScaleFactorGroup, kCubicColumn, 3},
                                 {kCrossCouplingGroup, kCrossCouplingColumn, 6}};

using TermVector = Eigen::Matrix<double, kImuExtraTermCount, 1>;

// All terms as one vector in column order.
TermVector pack_extra(const ImuExtraErrors& e) {
  TermVector v;
  for (int i = 1; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) v(kLeverArmColumn + 3 * (i - 1) + j) = e.accel_lever_arm(j, i);
  }
  v.segment<3>(kQuadraticColumn) = e.accel_quadratic_scale_factor;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) v(kGSensitivityColumn + 3 * i + j) = e.gyro_g_sensitivity(i, j);
  }
  v(kTimeOffsetColumn) = e.time_offset;
  v.segment<3>(kAsymmetryColumn) = e.gyro_scale_factor_asymmetry;
  v.segment<3>(kRateScaleFactorColumn) = e.gyro_rate_scale_factor;
  v.segment<3>(kCubicColumn) = e.accel_cubic_scale_factor;
  for (int n = 0; n < 6; ++n) v(kCrossCouplingColumn + n) = e.accel_cross_coupling(kCrossCouplingEntries[n][0], kCrossCouplingEntries[n][1]);
  return v;
}

ImuExtraErrors unpack_extra(const TermVector& v) {
  ImuExtraErrors e;
  for (int i = 1; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) e.accel_lever_arm(j, i) = v(kLeverArmColumn + 3 * (i - 1) + j);
  }
  e.accel_quadratic_scale_factor = v.segment<3>(kQuadraticColumn);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) e.gyro_g_sensitivity(i, j) = v(kGSensitivityColumn + 3 * i + j);
  }
  e.time_offset = v(kTimeOffsetColumn);
  e.gyro_scale_factor_asymmetry = v.segment<3>(kAsymmetryColumn);
  e.gyro_rate_scale_factor = v.segment<3>(kRateScaleFactorColumn);
  e.accel_cubic_scale_factor = v.segment<3>(kCubicColumn);
  for (int n = 0; n < 6; ++n) e.accel_cross_coupling(kCrossCouplingEntries[n][0], kCrossCouplingEntries[n][1]) = v(kCrossCouplingColumn + n);
  return e;
}

// The names group[0], group[1], group[2].
std::vector<std::string> axis_names(const char* group) {
  std::vector<std::string> names;
  for (int i = 0; i < 3; ++i) names.push_back(std::string(group) + "[" + std::to_string(i) + "]");
  return names;
}
}  // namespace

void add_imu_extra_groups(StateLayout& layout, const ImuExtraTerms& terms, const ImuExtraSigma& prior,
                          const ImuExtraErrors& initial) {
  const TermVector v = pack_extra(initial);
  if (terms.size_effect) {
    std::vector<std::string> names;
    for (int i = 1; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) names.push_back(std::string(kLeverArmGroup) + ij(i, j));
    }
    layout.add_group(kLeverArmGroup, Quantity::lever_arm, names, Eigen::VectorXd::Constant(6, prior.lever_arm), v.segment<6>(kLeverArmColumn));
  }
  if (terms.quadratic_scale_factor) {
    std::vector<std::string> names;
    for (int i = 0; i < 3; ++i) names.push_back(std::string(kQuadraticScaleFactorGroup) + "[" + std::to_string(i) + "]");
    layout.add_group(kQuadraticScaleFactorGroup, Quantity::quadratic_scale_factor, names, Eigen::VectorXd::Constant(3, prior.quadratic_scale_factor),
                     v.segment<3>(kQuadraticColumn));
  }
  if (terms.g_sensitivity) {
    std::vector<std::string> names;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) names.push_back(std::string(kGSensitivityGroup) + ij(i, j));
    }
    layout.add_group(kGSensitivityGroup, Quantity::g_sensitivity, names, Eigen::VectorXd::Constant(9, prior.g_sensitivity),
                     v.segment<9>(kGSensitivityColumn));
  }
  if (terms.time_offset) {
    layout.add_group(kTimeOffsetGroup, Quantity::time_offset, {kTimeOffsetGroup}, Eigen::VectorXd::Constant(1, prior.time_offset),
                     v.segment<1>(kTimeOffsetColumn));
  }
  if (terms.scale_factor_asymmetry) {
    layout.add_group(kScaleFactorAsymmetryGroup, Quantity::scale_factor, axis_names(kScaleFactorAsymmetryGroup),
                     Eigen::VectorXd::Constant(3, prior.scale_factor_asymmetry), v.segment<3>(kAsymmetryColumn));
  }
  if (terms.rate_scale_factor) {
    layout.add_group(kRateScaleFactorGroup, Quantity::rate_scale_factor, axis_names(kRateScaleFactorGroup),
                     Eigen::VectorXd::Constant(3, prior.rate_scale_factor), v.segment<3>(kRateScaleFactorColumn));
  }
  if (terms.cubic_scale_factor) {
    layout.add_group(kCubicScaleFactorGroup, Quantity::cubic_scale_factor, axis_names(kCubicScaleFactorGroup),
                     Eigen::VectorXd::Constant(3, prior.cubic_scale_factor), v.segment<3>(kCubicColumn));
  }
  if (terms.cross_coupling) {
    std::vector<std::string> names;
    for (const auto& entry : kCrossCouplingEntries) names.push_back(std::string(kCrossCouplingGroup) + ij(entry[0], entry[1]));
    layout.add_group(kCrossCouplingGroup, Quantity::quadratic_scale_factor, names, Eigen::VectorXd::Constant(6, prior.cross_coupling),
                     v.segment<6>(kCrossCouplingColumn));
  }
}

ImuExtraErrors imu_extra_from_state(const StateLayout& layout, const Eigen::VectorXd& state, const ImuExtraErrors& base) {
  TermVector v = pack_extra(base);
  for (const TermGroup& term : kGroups) {
    if (const StateGroup* g = layout.find_group(term.name)) v.segment(term.column, term.size) = state.segment(g->offset, g->size);
  }
  return unpack_extra(v);
}

void imu_extra_to_state(const StateLayout& layout, const ImuExtraErrors& extra, Eigen::VectorXd& state) {
  const TermVector v = pack_extra(extra);
  for (const TermGroup& term : kGroups) {
    if (const StateGroup* g = layout.find_group(term.name)) state.segment(g->offset, g->size) = v.segment(term.column, term.size);
  }
}

bool has_imu_extra_groups(const StateLayout& layout) {
  for (const TermGroup& term : kGroups) {
    if (layout.find_group(term.name) != nullptr) return true;
  }
  return false;
}

bool is_imu_extra_group(const std::string& name) {
  for (const TermGroup& term : kGroups) {
    if (name == term.name) return true;
  }
  return false;
}

ImuExtraJacobian imu_extra_jacobian(const TriadErrors& gyro, const TriadErrors& accel, const ImuExtraErrors& extra,
                                    const CompensatedSample& s, double dt) {
  ImuExtraJacobian J = ImuExtraJacobian::Zero();
  const Matrix3 C_a = Matrix3::Identity() + accel.installation;
  const Vector3 one_plus_k = Vector3::Ones() + accel.scale_factor_error;
  // Size effect: f = f_eff - s, s_i = W(i, :) r_i.
  const Matrix3 S = skew(s.omega_ib_b);
  const Matrix3 W = S * S + skew(s.omega_dot_ib_b);
  for (int i = 1; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) J(kForceRow + i, kLeverArmColumn + 3 * (i - 1) + j) = -W(i, j);
  }
  // Quadratic scale factor: u_i = z_i - q_i z_i^2 / ((1 + k_i) dt), dv_eff = C_a u.
  for (int i = 0; i < 3; ++i) {
    J.block<3, 1>(kForceRow, kQuadraticColumn + i) = -C_a.col(i) * (s.z(i) * s.z(i) / (one_plus_k(i) * dt * dt));
  }
  // g-sensitivity: omega = omega_eff - G f_eff, and through omega the size effect:
  //   d s_i / d omega = omega_i r_i^T + (omega . r_i) e_i^T - 2 r_i(i) omega^T
  // (from [omega x]^2 r = omega (omega . r) - r |omega|^2).
  Matrix3 J_s_omega;
  for (int i = 0; i < 3; ++i) {
    const Vector3 r_i = extra.accel_lever_arm.col(i);
    J_s_omega.row(i) = s.omega_ib_b(i) * r_i.transpose() - 2.0 * r_i(i) * s.omega_ib_b.transpose();
    J_s_omega(i, i) += s.omega_ib_b.dot(r_i);
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      J(kRateRow + i, kGSensitivityColumn + 3 * i + j) = -s.f_eff_b(j);
      J.block<3, 1>(kForceRow, kGSensitivityColumn + 3 * i + j) = J_s_omega.col(i) * s.f_eff_b(j);
    }
  }
  // Time offset: dz/dtau = D ./ (1 + k), du_i/dz_i = 1 - 2 q_i z_i / ((1 + k_i) dt).
  Vector3 du_dtau;
  for (int i = 0; i < 3; ++i) {
    const double du_dz = 1.0 - 2.0 * extra.accel_quadratic_scale_factor(i) * s.z(i) / (one_plus_k(i) * dt);
    du_dtau(i) = du_dz * s.D(i) / one_plus_k(i);
  }
  // The cubic and cross-coupling terms' part of du/dz (zero without them: du_dtau unchanged):
  //   d u_i / d z_i -= (3 K3_i z_i^2 / dt + sum_{j != i} K_ij z_j) / ((1 + k_i) dt),
  //   d u_i / d z_j -= K_ij z_i / ((1 + k_i) dt).
  for (int i = 0; i < 3; ++i) {
    double du_dz_ii = 3.0 * extra.accel_cubic_scale_factor(i) * s.z(i) * s.z(i) / dt;
    double off_diagonal = 0.0;
    for (int j = 0; j < 3; ++j) {
      if (j == i) continue;
      du_dz_ii += extra.accel_cross_coupling(i, j) * s.z(j);
      off_diagonal += extra.accel_cross_coupling(i, j) * s.z(i) * s.D(j) / one_plus_k(j);
    }
    du_dtau(i) -= (du_dz_ii * s.D(i) / one_plus_k(i) + off_diagonal) / (one_plus_k(i) * dt);
  }
  J.block<3, 1>(kForceRow, kTimeOffsetColumn) = C_a * du_dtau / dt;
  // Gyro asymmetry and rate-dependent scale factor (step 1): d u_i = -(|z_i| da_i + z_i |z_i| dc_i / dt) / (1 + k_i),
  // omega = (I + dC_g) u / dt - G f_eff; through omega the size effect, df = -(d s / d omega) domega.
  const Matrix3 C_g = Matrix3::Identity() + gyro.installation;
  const Vector3 one_plus_k_g = Vector3::Ones() + gyro.scale_factor_error;
  for (int i = 0; i < 3; ++i) {
    const double magnitude = std::abs(s.z_gyro(i));
    const Vector3 d_omega_da = -C_g.col(i) * (magnitude / (one_plus_k_g(i) * dt));
    const Vector3 d_omega_dc = -C_g.col(i) * (s.z_gyro(i) * magnitude / (one_plus_k_g(i) * dt * dt));
    J.block<3, 1>(kRateRow, kAsymmetryColumn + i) = d_omega_da;
    J.block<3, 1>(kForceRow, kAsymmetryColumn + i) = -J_s_omega * d_omega_da;
    J.block<3, 1>(kRateRow, kRateScaleFactorColumn + i) = d_omega_dc;
    J.block<3, 1>(kForceRow, kRateScaleFactorColumn + i) = -J_s_omega * d_omega_dc;
  }
  // Cubic and cross-coupling (step 2): d u_i = -(z_i^3 dK3_i / dt + z_i z_j dK_ij) / ((1 + k_i) dt), f = C_a u / dt.
  for (int i = 0; i < 3; ++i) {
    J.block<3, 1>(kForceRow, kCubicColumn + i) = -C_a.col(i) * (s.z(i) * s.z(i) * s.z(i) / (one_plus_k(i) * dt * dt * dt));
  }
  for (int n = 0; n < 6; ++n) {
    const int i = kCrossCouplingEntries[n][0];
    const int j = kCrossCouplingEntries[n][1];
    J.block<3, 1>(kForceRow, kCrossCouplingColumn + n) = -C_a.col(i) * (s.z(i) * s.z(j) / (one_plus_k(i) * dt * dt));
  }
  return J;
}

void add_imu_extra_columns(const StateLayout& layout, const Matrix3& C_n_b, const ImuExtraJacobian& J, ErrorDynamics& F) {
  const int p0 = layout.parameter_offset();
  for (const TermGroup& term : kGroups) {
    const StateGroup* g = layout.find_group(term.name);
    if (g == nullptr) continue;
    // phi_dot = ... - C_n_b domega;  dv_dot = ... + C_n_b df.
    F.F_np.block(NavIdx::att, g->offset - p0, 3, g->size).noalias() = -C_n_b * J.block(kRateRow, term.column, 3, term.size);
    F.F_np.block(NavIdx::dv, g->offset - p0, 3, g->size).noalias() = C_n_b * J.block(kForceRow, term.column, 3, term.size);
  }
}

}  // namespace sinscal
