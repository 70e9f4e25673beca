#include "sinscal/filter/imu_extra_states.hpp"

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

std::string ij(int i, int j) { return "[" + std::to_string(i) + "][" + std::to_string(j) + "]"; }

struct TermGroup {
  const char* name;
  int column;  // first column in ImuExtraJacobian
  int size;
};
constexpr TermGroup kGroups[] = {{kLeverArmGroup, kLeverArmColumn, 6},
                                 {kQuadraticScaleFactorGroup, kQuadraticColumn, 3},
                                 {kGSensitivityGroup, kGSensitivityColumn, 9},
                                 {kTimeOffsetGroup, kTimeOffsetColumn, 1}};

// All 19 terms as one vector in column order.
Eigen::Matrix<double, 19, 1> pack_extra(const ImuExtraErrors& e) {
  Eigen::Matrix<double, 19, 1> v;
  for (int i = 1; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) v(kLeverArmColumn + 3 * (i - 1) + j) = e.accel_lever_arm(j, i);
  }
  v.segment<3>(kQuadraticColumn) = e.accel_quadratic_scale_factor;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) v(kGSensitivityColumn + 3 * i + j) = e.gyro_g_sensitivity(i, j);
  }
  v(kTimeOffsetColumn) = e.time_offset;
  return v;
}

ImuExtraErrors unpack_extra(const Eigen::Matrix<double, 19, 1>& v) {
  ImuExtraErrors e;
  for (int i = 1; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) e.accel_lever_arm(j, i) = v(kLeverArmColumn + 3 * (i - 1) + j);
  }
  e.accel_quadratic_scale_factor = v.segment<3>(kQuadraticColumn);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) e.gyro_g_sensitivity(i, j) = v(kGSensitivityColumn + 3 * i + j);
  }
  e.time_offset = v(kTimeOffsetColumn);
  return e;
}
}  // namespace

void add_imu_extra_groups(StateLayout& layout, const ImuExtraTerms& terms, const ImuExtraSigma& prior,
                          const ImuExtraErrors& initial) {
  const Eigen::Matrix<double, 19, 1> v = pack_extra(initial);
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
}

ImuExtraErrors imu_extra_from_state(const StateLayout& layout, const Eigen::VectorXd& state, const ImuExtraErrors& base) {
  Eigen::Matrix<double, 19, 1> v = pack_extra(base);
  for (const TermGroup& term : kGroups) {
    if (const StateGroup* g = layout.find_group(term.name)) v.segment(term.column, term.size) = state.segment(g->offset, g->size);
  }
  return unpack_extra(v);
}

void imu_extra_to_state(const StateLayout& layout, const ImuExtraErrors& extra, Eigen::VectorXd& state) {
  const Eigen::Matrix<double, 19, 1> v = pack_extra(extra);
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

ImuExtraJacobian imu_extra_jacobian(const TriadErrors& accel, const ImuExtraErrors& extra, const CompensatedSample& s,
                                    double dt) {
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
  J.block<3, 1>(kForceRow, kTimeOffsetColumn) = C_a * du_dtau / dt;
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
