#include "sinscal/filter/error_model.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace sinscal {

Matrix3 J_omega_en_v(const EarthTerms& earth) {
  // omega_en_n = (-v_N / (R_M + h), v_E / (R_N + h), v_E tan(L) / (R_N + h)).
  Matrix3 M = Matrix3::Zero();
  M(0, 1) = -1.0 / earth.R_M_h;
  M(1, 0) = 1.0 / earth.R_N_h;
  M(2, 0) = earth.tan_lat / earth.R_N_h;
  return M;
}

TriadJacobian rotated_compensation_jacobian(const Matrix3& C_n_b, const TriadErrors& e, const Vector3& dx_meas,
                                           double dt, double factor) {
  // The columns of compensation_jacobian (out = (I + dC) z, z = (dx - b dt) / (1 + k), SPEC
  // section 2): bias i -(I + dC) e_i dt / (1 + k_i), scale factor i -(I + dC) e_i z_i / (1 + k_i),
  // installation (i, j) e_i z_j; rotated by C_n_b column by column (27 products for C_n_b (I + dC)
  // instead of the 108 of C_n_b J).
  const Vector3 one_plus_k = Vector3::Ones() + e.scale_factor_error;
  const Vector3 z = (dx_meas - e.bias * dt).cwiseQuotient(one_plus_k);
  Matrix3 C_n_b_inst = C_n_b;
  C_n_b_inst.noalias() += C_n_b * e.installation;
  TriadJacobian J;
  for (int i = 0; i < 3; ++i) {
    const double w = -factor / one_plus_k(i);
    J.col(TriadParam::bias + i) = C_n_b_inst.col(i) * (w * dt);
    J.col(TriadParam::scale_factor_error + i) = C_n_b_inst.col(i) * (w * z(i));
  }
  for (std::size_t n = 0; n < kInstallationEntries.size(); ++n) {
    const auto [i, j] = kInstallationEntries[n];
    J.col(TriadParam::installation + static_cast<int>(n)) = C_n_b.col(i) * (factor * z(j));
  }
  return J;
}

ErrorDynamics error_dynamics(const StateLayout& layout, const ErrorModelPoint& point,
                             const TriadErrors& gyro_estimate, const TriadErrors& accel_estimate) {
  ErrorDynamics F;
  const Matrix3 M = J_omega_en_v(point.earth);
  const Vector3 omega_ie2_en_n = 2.0 * point.earth.omega_ie_n + point.earth.omega_en_n;
  F.F_nn.block<3, 3>(NavIdx::att, NavIdx::att) = -skew(point.earth.omega_in_n);
  F.F_nn.block<3, 3>(NavIdx::att, NavIdx::dv) = M;
  F.F_nn.block<3, 3>(NavIdx::dv, NavIdx::att) = skew(point.f_ib_n);
  F.F_nn.block<3, 3>(NavIdx::dv, NavIdx::dv) = -skew(omega_ie2_en_n) + skew(point.v_n) * M;

  const double inv_dt = 1.0 / point.dt;
  const TriadStateBlock& g = layout.gyro();
  const TriadStateBlock& a = layout.accelerometer();
  const int p0 = layout.parameter_offset();
  F.F_np.setZero(NavIdx::size, layout.parameter_size());
  F.att_zero_columns = ZeroColumns{a.offset - p0, a.offset - p0 + a.size};
  F.dv_zero_columns = ZeroColumns{g.offset - p0, g.offset - p0 + g.size};
  // phi_dot = ... - C_n_b domega_ib_b;  dv_dot = ... + C_n_b df_ib_b.
  const TriadJacobian C_J_g = rotated_compensation_jacobian(point.C_n_b, gyro_estimate, point.dtheta_meas, point.dt, -inv_dt);
  const TriadJacobian C_J_a = rotated_compensation_jacobian(point.C_n_b, accel_estimate, point.dv_meas, point.dt, inv_dt);
  // The full model's J_param_state is the identity: skip the product there.
  if (g.size == TriadParam::size) {
    F.F_np.block<3, TriadParam::size>(NavIdx::att, g.offset - p0) = C_J_g;
  } else {
    F.F_np.block(NavIdx::att, g.offset - p0, 3, g.size).noalias() = C_J_g.lazyProduct(g.J_param_state);
  }
  if (a.size == TriadParam::size) {
    F.F_np.block<3, TriadParam::size>(NavIdx::dv, a.offset - p0) = C_J_a;
  } else {
    F.F_np.block(NavIdx::dv, a.offset - p0, 3, a.size).noalias() = C_J_a.lazyProduct(a.J_param_state);
  }
  return F;
}

namespace {
// A segment of the moment accumulation ends where F_nn outside its specific-force block differs
// from the segment's first step by more than this [1/s]: ignoring such a variation inside a
// segment errs by (variation x span) relative, 2.5e-10 at most, below the second-order terms
// (~|f| |omega_ie| T^2 / 2 = 4e-6 relative, kept). On a turntable these blocks move only with
// the velocity error through omega_en (1 mm/s: 1.6e-10 1/s): one segment per filter interval.
constexpr double kMomentSegmentTolerance = 1e-9;
// ... or where the specific force differs from the first step's by more than this [m/s^2]: the
// second-order terms use the mean F_nn, which errs by |df| |omega_ie| T^2 / 2 relative (2e-8 at
// 0.1 m/s^2, T = 0.1 s). Per-sample noise of a navigation-grade accelerometer at 100 Hz is ~5e-4.
constexpr double kMomentSegmentForceTolerance = 0.1;
// ... or where it would last longer than this [s]: B keeps the powers of F_nn up to the second,
// the first omitted term is ~|f|^2 |M| T^3 / 6 (M = d omega_en / d v ~ 1.6e-7 1/(m s)), 4e-9
// relative at 0.25 s; A keeps (F_nn T)^4 / 24.
constexpr double kMomentSegmentSpan = 0.25;
}  // namespace

TransitionAccumulator::TransitionAccumulator(int parameter_size) {
  B_.resize(NavIdx::size, parameter_size);
  S0_.resize(NavIdx::size, parameter_size);
  S1_.resize(NavIdx::size, parameter_size);
  S2_.resize(NavIdx::size, parameter_size);
  W_.resize(3, parameter_size);
  reset();
}

void TransitionAccumulator::reset() {
  A_.setIdentity();
  B_.setZero();
  product_started_ = false;
  segment_steps_ = 0;
  elapsed_ = 0.0;
}

void TransitionAccumulator::open_segment(const Matrix6& F_nn) {
  segment_steps_ = 0;
  segment_span_ = 0.0;
  F_nn_first_ = F_nn;
  integral_F_nn_.setZero();
  E_f_end_.setZero();
  S0_.setZero();
  S1_.setZero();
  S2_.setZero();
  W_.setZero();
}

void TransitionAccumulator::add_step(const ErrorDynamics& F, double dt) {
  constexpr int att = NavIdx::att;
  constexpr int dv = NavIdx::dv;
  if (segment_steps_ > 0) {
    // The blocks assumed constant within a segment: the attitude rows and the velocity block.
    const double other_change = std::max((F.F_nn.middleRows<3>(att) - F_nn_first_.middleRows<3>(att)).cwiseAbs().maxCoeff(),
                                         (F.F_nn.block<3, 3>(dv, dv) - F_nn_first_.block<3, 3>(dv, dv)).cwiseAbs().maxCoeff());
    const double force_change =
        (F.F_nn.block<3, 3>(dv, att) - F_nn_first_.block<3, 3>(dv, att)).cwiseAbs().maxCoeff();
    if (other_change > kMomentSegmentTolerance || force_change > kMomentSegmentForceTolerance ||
        segment_span_ + dt > kMomentSegmentSpan) {
      close_segment();
    }
  }
  if (segment_steps_ == 0) open_segment(F.F_nn);
  if (F.F_np.cols() != S0_.cols()) {
    throw std::invalid_argument("TransitionAccumulator::add_step: F_np has the wrong number of columns");
  }

  const double s = segment_span_ + 0.5 * dt;  // the step's midpoint from the segment start
  // Variation of the specific-force block about the first step's: E at the step midpoint.
  const Matrix3 df_dt = (F.F_nn.block<3, 3>(dv, att) - F_nn_first_.block<3, 3>(dv, att)) * dt;
  const Matrix3 E_mid = E_f_end_ + 0.5 * df_dt;
  // S_j += s^j F_np dt; W += E_mid F_np(att rows) dt, over the columns of each row block that
  // F declares possibly nonzero (a zero column adds nothing).
  const double w0 = dt;
  const double w1 = s * dt;
  const double w2 = s * s * dt;
  const Matrix3 E_mid_dt = E_mid * dt;
  const Eigen::Index np = S0_.cols();
  const double* E = E_mid_dt.data();  // column-major
  // The specific-force block is [f_n x] (error_dynamics): E_mid has a zero diagonal.
  const bool E_diagonal_zero = E[0] == 0.0 && E[4] == 0.0 && E[8] == 0.0;
  for (const auto& [row, zero] : {std::pair<int, ZeroColumns>{att, F.att_zero_columns}, {dv, F.dv_zero_columns}}) {
    for (const auto& [begin, end] : {std::pair<Eigen::Index, Eigen::Index>{0, zero.begin}, {std::max(zero.begin, zero.end), np}}) {
      for (Eigen::Index c = begin; c < end; ++c) {
        // The block's three rows as a pair and a single (SIMD width two).
        const double* f = F.F_np.data() + NavIdx::size * c + row;
        const Eigen::Vector2d f01 = Eigen::Map<const Eigen::Vector2d>(f);
        const double f2 = f[2];
        for (const auto& [S, w_j] : {std::pair<NavParamMatrix*, double>{&S0_, w0}, {&S1_, w1}, {&S2_, w2}}) {
          double* s_j = S->data() + NavIdx::size * c + row;
          Eigen::Map<Eigen::Vector2d>(s_j) += w_j * f01;
          s_j[2] += w_j * f2;
        }
        if (row == att) {
          double* w = W_.data() + 3 * c;
          if (E_diagonal_zero) {
            // The products with the zero diagonal left out (the same sums).
            w[0] += E[3] * f[1] + E[6] * f[2];
            w[1] += E[1] * f[0] + E[7] * f[2];
            w[2] += E[2] * f[0] + E[5] * f[1];
          } else {
            for (int i = 0; i < 3; ++i) w[i] += E[i] * f[0] + E[3 + i] * f[1] + E[6 + i] * f[2];
          }
        }
      }
    }
  }
  E_f_end_ += df_dt;
  integral_F_nn_ += F.F_nn * dt;
  segment_span_ += dt;
  ++segment_steps_;
  elapsed_ += dt;
}

void TransitionAccumulator::close_segment() const {
  if (segment_steps_ == 0) return;
  constexpr int att = NavIdx::att;
  constexpr int dv = NavIdx::dv;
  const double T = segment_span_;
  const Matrix6& X = integral_F_nn_;  // N T, N the mean F_nn
  const Matrix6 N = X / T;
  // A_seg = exp(X) by Horner to X^4 / 24.
  Matrix6 A_seg = Matrix6::Identity() + X * 0.25;
  A_seg = Matrix6::Identity() + (X * (1.0 / 3.0)) * A_seg;
  A_seg = Matrix6::Identity() + (X * 0.5) * A_seg;
  A_seg = Matrix6::Identity() + X * A_seg;
  // B_seg = S0 + N (T S0 - S1) + N^2 (T^2 S0 - 2 T S1 + S2) / 2 - (dv rows) sum_k E_k F_np,k dt,
  // E_k about the mean: E_k(first) - (mean - first) s_k, so the last sum is W - D S1(att rows).
  const Eigen::Index np = S0_.cols();
  const Matrix3 D = E_f_end_ / T;  // mean minus first of the specific-force block
  NavParamMatrix B_seg(NavIdx::size, np);
  for (Eigen::Index c = 0; c < np; ++c) {
    const Vector6 S0_c = S0_.col(c);
    const Vector6 S1_c = S1_.col(c);
    const Vector6 S1_tau = T * S0_c - S1_c;                            // sum tau F_np dt
    const Vector6 S2_tau = (T * T) * S0_c - (2.0 * T) * S1_c + S2_.col(c);  // sum tau^2 F_np dt
    Vector6 inner = S1_tau;
    inner.noalias() += (0.5 * N) * S2_tau;
    Vector6 column = S0_c;
    column.noalias() += N * inner;
    column.segment<3>(dv) -= W_.col(c);
    column.segment<3>(dv).noalias() += D * S1_c.segment<3>(att);
    B_seg.col(c) = column;
  }
  if (!product_started_) {
    // The first segment of the interval: A = I, B = 0 before it.
    A_ = A_seg;
    B_ = B_seg;
    product_started_ = true;
  } else {
    for (Eigen::Index c = 0; c < np; ++c) {
      const Vector6 B_c = B_.col(c);
      B_.col(c) = B_seg.col(c) + A_seg * B_c;
    }
    const Matrix6 A_new = A_seg * A_;
    A_ = A_new;
  }
  segment_steps_ = 0;
}

const Matrix6& TransitionAccumulator::A() const {
  close_segment();
  return A_;
}

const NavParamMatrix& TransitionAccumulator::B() const {
  close_segment();
  return B_;
}

StepwiseTransitionAccumulator::StepwiseTransitionAccumulator(int parameter_size) {
  B_.resize(NavIdx::size, parameter_size);
  reset();
}

void StepwiseTransitionAccumulator::reset() {
  A_.setIdentity();
  B_.setZero();
  elapsed_ = 0.0;
}

void StepwiseTransitionAccumulator::add_step(const ErrorDynamics& F, double dt) {
  // Phi_k = I + F dt + F^2 dt^2 / 2 with F = [[F_nn, F_np], [0, 0]]:
  //   A_k = I + F_nn dt + F_nn^2 dt^2 / 2,   B_k = (I + F_nn dt / 2) F_np dt.
  // Phi <- Phi_k Phi:  A <- A_k A,  B <- A_k B + B_k. (Lazy products: 6 x 6 times 6 x n is too
  // small for Eigen's blocked GEMM to pay off.)
  const Matrix6 F_nn_dt = F.F_nn * dt;
  Matrix6 A_k = Matrix6::Identity() + F_nn_dt;
  A_k.noalias() += 0.5 * F_nn_dt * F_nn_dt;
  const Matrix6 G_k = Matrix6::Identity() + 0.5 * F_nn_dt;
  const NavParamMatrix F_np_dt = F.F_np * dt;
  NavParamMatrix B_new = A_k.lazyProduct(B_);
  B_new.noalias() += G_k.lazyProduct(F_np_dt);
  B_ = B_new;
  const Matrix6 A_new = A_k * A_;
  A_ = A_new;
  elapsed_ += dt;
}

bool is_isotropic(const NavProcessNoise& noise) {
  const auto equal_axes = [](const Vector3& v) { return v.x() == v.y() && v.y() == v.z(); };
  return equal_axes(noise.gyro_arw) && equal_axes(noise.accel_vrw);
}

Matrix6 nav_process_noise(const Matrix3& C_n_b, const NavProcessNoise& noise) {
  Matrix6 Q = Matrix6::Zero();
  const Vector3 q_g = noise.gyro_arw.cwiseProduct(noise.gyro_arw);
  const Vector3 q_a = noise.accel_vrw.cwiseProduct(noise.accel_vrw);
  Q.block<3, 3>(NavIdx::att, NavIdx::att) = C_n_b * q_g.asDiagonal() * C_n_b.transpose();
  Q.block<3, 3>(NavIdx::dv, NavIdx::dv) = C_n_b * q_a.asDiagonal() * C_n_b.transpose();
  return Q;
}

Vector3 attitude_residual(const Matrix3& C_n_b_ref, const Matrix3& C_n_b_est) {
  return log_so3(C_n_b_ref * C_n_b_est.transpose());
}

}  // namespace sinscal
