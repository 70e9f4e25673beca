#include "sinscal/filter/kalman.hpp"

#include <Eigen/Cholesky>
#include <atomic>
#include <cmath>

// x86-64 with GCC or Clang: the AVX2 twin of the Joseph triangle, chosen at run time (wide_kernels).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define SINSCAL_WIDE_KERNELS 1
#endif

namespace sinscal {

namespace {
#ifdef SINSCAL_WIDE_KERNELS
bool cpu_has_avx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
}
std::atomic<bool> g_wide_kernels{cpu_has_avx2()};
#endif
}  // namespace

bool wide_kernels() {
#ifdef SINSCAL_WIDE_KERNELS
  return g_wide_kernels.load(std::memory_order_relaxed);
#else
  return false;
#endif
}

bool use_wide_kernels(bool wide) {
#ifdef SINSCAL_WIDE_KERNELS
  g_wide_kernels.store(wide && cpu_has_avx2(), std::memory_order_relaxed);
#else
  (void)wide;
#endif
  return wide_kernels();
}

ErrorStateKalman::ErrorStateKalman(int state_size)
    : x_(Eigen::VectorXd::Zero(state_size)), P_(Eigen::MatrixXd::Zero(state_size, state_size)) {}

void ErrorStateKalman::set_covariance(const Eigen::MatrixXd& P0) {
  if (P0.rows() != P_.rows() || P0.cols() != P_.cols()) {
    throw std::invalid_argument("set_covariance: wrong size");
  }
  P_ = 0.5 * (P0 + P0.transpose());
  upper_stale_ = false;
}

void ErrorStateKalman::mirror_lower() const {
  if (!upper_stale_) return;
  const Eigen::Index n = P_.rows();
  double* P = P_.data();
  using Pair = Eigen::Vector2d;
  using PairMap = Eigen::Map<const Pair>;
  // Columns j, j + 1 at a time: their rows i, i + 1 below the diagonal block as a 2 x 2 block,
  // transposed into rows j, j + 1 of columns i, i + 1 (two pairs stored instead of four numbers).
  for (Eigen::Index j = 0; j + 1 < n; j += 2) {
    const double* column_0 = P + j * n;
    const double* column_1 = column_0 + n;
    P[(j + 1) * n + j] = column_0[j + 1];
    Eigen::Index i = j + 2;
    for (; i + 1 < n; i += 2) {
      const Pair a = PairMap(column_0 + i);  // rows i, i + 1 of column j
      const Pair b = PairMap(column_1 + i);  // of column j + 1
      Eigen::Map<Pair>(P + i * n + j) = Pair(a(0), b(0));
      Eigen::Map<Pair>(P + (i + 1) * n + j) = Pair(a(1), b(1));
    }
    if (i < n) {
      P[i * n + j] = column_0[i];
      P[i * n + j + 1] = column_1[i];
    }
  }
  upper_stale_ = false;
}

namespace {

// Columns c .. c + Columns - 1 of Pnp' = A Pnp + B Ppp, the sum over k in k order, each column's
// six rows as three pairs held in registers (each B(:, k) loaded once for all the columns). Ppp is
// read from P's lower triangle: Ppp(k, c + m) from column c + m for k >= c + m, else from row c + m.
template <int Columns>
void accumulate_Pnp(const Matrix6& A, const NavParamMatrix& B, const NavParamMatrix& Pnp, const Eigen::MatrixXd& P,
                    Eigen::Index c, NavParamMatrix& Pnp_new) {
  static_assert(Columns == 1 || Columns == 2, "one or two columns at a time");
  using Pair = Eigen::Vector2d;
  using PairMap = Eigen::Map<const Pair>;
  constexpr int nav = NavIdx::size;
  const Eigen::Index np = Pnp.cols();
  const Eigen::Index n = P.rows();
  Pair acc[Columns][3];
  const double* column[Columns];  // column[m][k] = P(nav + k, nav + c + m), k >= c + m
  const double* row[Columns];     // row[m][k * n] = P(nav + c + m, nav + k), k < c + m
  for (int m = 0; m < Columns; ++m) {
    const Vector6 APnp_c = A * Pnp.col(c + m);
    for (int r = 0; r < 3; ++r) acc[m][r] = APnp_c.segment<2>(2 * r);
    column[m] = P.data() + (nav + c + m) * n + nav;
    row[m] = P.data() + nav * n + nav + c + m;
  }
  const auto add = [&](Eigen::Index k, const double (&p)[Columns]) {
    const double* B_k = B.data() + nav * k;
    const Pair B_k_rows[3] = {PairMap(B_k), PairMap(B_k + 2), PairMap(B_k + 4)};
    for (int m = 0; m < Columns; ++m) {
      for (int r = 0; r < 3; ++r) acc[m][r] += B_k_rows[r] * p[m];
    }
  };
  Eigen::Index k = 0;
  if constexpr (Columns == 2) {
    for (; k < c; ++k) add(k, {row[0][k * n], row[1][k * n]});
    add(k, {column[0][k], row[1][k * n]});  // k = c
    for (++k; k < np; ++k) add(k, {column[0][k], column[1][k]});
  } else {
    for (; k < c; ++k) add(k, {row[0][k * n]});
    for (; k < np; ++k) add(k, {column[0][k]});
  }
  for (int m = 0; m < Columns; ++m) Pnp_new.col(c + m) << acc[m][0], acc[m][1], acc[m][2];
}

}  // namespace

void ErrorStateKalman::predict(const Matrix6& A, const NavParamMatrix& B, const Matrix6& Qd_nav,
                               const Eigen::VectorXd& q_param) {
  constexpr int nav = NavIdx::size;
  const Eigen::Index np = P_.rows() - nav;
  // P = [[Pnn, Pnp], [Pnp^T, Ppp]]:
  //   Pnp' = A Pnp + B Ppp
  //   Pnn' = (A Pnn + B Pnp^T) A^T + Pnp' B^T
  //   Ppp' = Ppp
  // Column by column with fixed-size 6-vectors (the 6 x n shapes are too small for Eigen's
  // blocked GEMM). P is read from its lower triangle (the upper one may be stale, upper_stale_:
  // Ppp's stays so, the navigation rows and columns are written whole).
  const NavParamMatrix Pnp = P_.bottomLeftCorner(np, nav).transpose();
  const Matrix6 Pnn = P_.topLeftCorner<nav, nav>().selfadjointView<Eigen::Lower>();
  NavParamMatrix Pnp_new(nav, np);
  Eigen::Index c = 0;
  for (; c + 1 < np; c += 2) accumulate_Pnp<2>(A, B, Pnp, P_, c, Pnp_new);
  if (c < np) accumulate_Pnp<1>(A, B, Pnp, P_, c, Pnp_new);
  Matrix6 APnn_BPpn = A * Pnn;
  Matrix6 PnpB_new = Matrix6::Zero();  // Pnp' B^T
  for (Eigen::Index k = 0; k < np; ++k) {
    APnn_BPpn.noalias() += B.col(k) * Pnp.col(k).transpose();
    PnpB_new.noalias() += Pnp_new.col(k) * B.col(k).transpose();
  }
  Matrix6 Pnn_new = APnn_BPpn * A.transpose();
  Pnn_new += PnpB_new;
  Pnn_new += Qd_nav;
  P_.topLeftCorner<nav, nav>() = 0.5 * (Pnn_new + Pnn_new.transpose());
  P_.topRightCorner(nav, np) = Pnp_new;
  P_.bottomLeftCorner(np, nav) = Pnp_new.transpose();
  P_.diagonal().tail(np) += q_param;

  Vector6 x_nav = A * x_.head<nav>();
  for (Eigen::Index k = 0; k < np; ++k) x_nav += B.col(k) * x_(nav + k);
  x_.head<nav>() = x_nav;
}

UpdateResult ErrorStateKalman::update(const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                                      const Eigen::MatrixXd& R, double gate) {
  UpdateResult result;
  mirror_lower();
  const Eigen::MatrixXd HP = H * P_;
  Eigen::MatrixXd S = HP * H.transpose();
  S += R;
  S = 0.5 * (S + S.transpose());
  const Eigen::LDLT<Eigen::MatrixXd> S_ldlt(S);
  if (S_ldlt.info() != Eigen::Success || !S_ldlt.isPositive()) {
    throw FilterDivergence("innovation covariance is not positive definite");
  }
  const Eigen::VectorXd innovation = r - H * x_;
  result.nis = innovation.dot(S_ldlt.solve(innovation));
  if (!std::isfinite(result.nis)) {
    throw FilterDivergence("innovation is not finite");
  }
  if (gate > 0.0 && result.nis > gate) {
    return result;
  }
  // K^T = S^-1 H P (S symmetric).
  const Eigen::MatrixXd K = S_ldlt.solve(HP).transpose();
  x_.noalias() += K * innovation;
  // Joseph form, factored: Y = (I - K H) P;  P = Y (I - K H)^T + K R K^T.
  Eigen::MatrixXd Y = P_;
  Y.noalias() -= K * HP;
  P_ = Y;
  P_.noalias() -= (Y * H.transpose()) * K.transpose();
  P_.noalias() += K * R * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  result.accepted = true;
  return result;
}

namespace {
using ColumnsN3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::ColMajor, kMaxStates, 3>;

// The columns of the Joseph triangle's rank-6 update: K and G = 2 P H^T - K S (joseph_update_3).
struct TriangleTerms {
  const double* K[3];
  const double* G[3];
};

// Column j, rows i >= j: P_ij -= sum_c K_ic G_jc / 2 + G_ic K_jc / 2, in pairs of rows from an even
// row (aligned): an odd diagonal row j takes the element above it along, which the mirror
// overwrites (it is not read: column j is read from row j on).
void joseph_triangle(double* P, Eigen::Index n, const TriangleTerms& t) {
  const double* __restrict K0 = t.K[0];
  const double* __restrict K1 = t.K[1];
  const double* __restrict K2 = t.K[2];
  const double* __restrict G0 = t.G[0];
  const double* __restrict G1 = t.G[1];
  const double* __restrict G2 = t.G[2];
  using Pair = Eigen::Vector2d;
  using PairMap = Eigen::Map<const Pair>;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double a0 = 0.5 * G0[j], a1 = 0.5 * G1[j], a2 = 0.5 * G2[j];
    const double b0 = 0.5 * K0[j], b1 = 0.5 * K1[j], b2 = 0.5 * K2[j];
    double* __restrict P_j = P + j * n;
    Eigen::Index i = j - j % 2;
    for (; i + 1 < n; i += 2) {
      Eigen::Map<Pair>(P_j + i) -= PairMap(K0 + i) * a0 + PairMap(K1 + i) * a1 + PairMap(K2 + i) * a2 +
                                   PairMap(G0 + i) * b0 + PairMap(G1 + i) * b1 + PairMap(G2 + i) * b2;
    }
    if (i < n) P_j[i] -= K0[i] * a0 + K1[i] * a1 + K2[i] * a2 + G0[i] * b0 + G1[i] * b1 + G2[i] * b2;
  }
}

#ifdef SINSCAL_WIDE_KERNELS
// joseph_triangle four rows at a time (AVX2, without FMA: each element by the same multiplications
// and additions in the same order, so the same bits), from the same first row, the rest one by one.
__attribute__((target("avx2"))) void joseph_triangle_avx2(double* P, Eigen::Index n, const TriangleTerms& t) {
  // Four doubles, loaded and stored unaligned, aliasing the doubles they are read from.
  typedef double Quad __attribute__((vector_size(32), aligned(8), __may_alias__));
  const double* __restrict K0 = t.K[0];
  const double* __restrict K1 = t.K[1];
  const double* __restrict K2 = t.K[2];
  const double* __restrict G0 = t.G[0];
  const double* __restrict G1 = t.G[1];
  const double* __restrict G2 = t.G[2];
  typedef const Quad* QuadPtr;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double a0 = 0.5 * G0[j], a1 = 0.5 * G1[j], a2 = 0.5 * G2[j];
    const double b0 = 0.5 * K0[j], b1 = 0.5 * K1[j], b2 = 0.5 * K2[j];
    double* __restrict P_j = P + j * n;
    Eigen::Index i = j - j % 2;
    for (; i + 3 < n; i += 4) {
      *reinterpret_cast<Quad*>(P_j + i) -= *QuadPtr(K0 + i) * a0 + *QuadPtr(K1 + i) * a1 + *QuadPtr(K2 + i) * a2 +
                                           *QuadPtr(G0 + i) * b0 + *QuadPtr(G1 + i) * b1 + *QuadPtr(G2 + i) * b2;
    }
    for (; i < n; ++i) P_j[i] -= K0[i] * a0 + K1[i] * a1 + K2[i] * a2 + G0[i] * b0 + G1[i] * b1 + G2[i] * b2;
  }
}
#endif

// The Joseph-form update of a 3-dof observation from P H^T and H P H^T (update_selected and
// update_selected_with_block share it): P's lower triangle only (the caller marks the upper one stale).
UpdateResult joseph_update_3(Eigen::MatrixXd& P_full, Eigen::VectorXd& x, const ColumnsN3& PHt, const Matrix3& HPHt,
                             const Vector3& Hx, const Vector3& r, const Matrix3& R, double gate) {
  UpdateResult result;
  const Eigen::Index n = P_full.rows();
  Matrix3 S = HPHt + R;
  S = 0.5 * (S + S.transpose()).eval();
  const Eigen::LDLT<Matrix3> S_ldlt(S);
  if (S_ldlt.info() != Eigen::Success || !S_ldlt.isPositive()) {
    throw FilterDivergence("innovation covariance is not positive definite");
  }
  const Vector3 innovation = r - Hx;
  result.nis = innovation.dot(S_ldlt.solve(innovation));
  if (!std::isfinite(result.nis)) {
    throw FilterDivergence("innovation is not finite");
  }
  if (gate > 0.0 && result.nis > gate) {
    return result;
  }
  // K = P H^T S^-1 (S^-1 column by column from the 3 x 3 LDLT factorisation, S symmetric;
  // vector right-hand sides avoid Eigen's general triangular-matrix solver).
  Matrix3 S_inv;
  for (int c = 0; c < 3; ++c) S_inv.col(c) = S_ldlt.solve(Vector3::Unit(c));
  const ColumnsN3 K = PHt * S_inv;
  x.noalias() += K * innovation;
  // Joseph form (I - K H) P (I - K H)^T + K R K^T = P - K (P H^T)^T - (P H^T) K^T + K S K^T for
  // any K (S = H P H^T + R), written as the symmetric rank-6 update P - (K G^T + G K^T) / 2 with
  // G = 2 P H^T - K S: only the lower triangle is computed, then mirrored. (Symmetrising the
  // factored Joseph update Y (I - K H)^T + K R K^T, Y = (I - K H) P, gives the same matrix.)
  ColumnsN3 G = 2.0 * PHt;
  G.noalias() -= K * S;
  // Column j, rows i >= j: P_ij -= sum_c K_ic G_jc / 2 + G_ic K_jc / 2.
  const TriangleTerms terms{{K.col(0).data(), K.col(1).data(), K.col(2).data()},
                            {G.col(0).data(), G.col(1).data(), G.col(2).data()}};
#ifdef SINSCAL_WIDE_KERNELS
  if (wide_kernels()) {
    joseph_triangle_avx2(P_full.data(), n, terms);
  } else {
    joseph_triangle(P_full.data(), n, terms);
  }
#else
  joseph_triangle(P_full.data(), n, terms);
#endif
  result.accepted = true;
  return result;
}
}  // namespace

UpdateResult ErrorStateKalman::update_selected(int offset, const Vector3& r, const Matrix3& R, double gate) {
  // P H^T = columns offset..offset+2 of P (P symmetric, so H P = (P H^T)^T), read from P's lower
  // triangle (column k's rows above k from row k: the values the mirror would copy there).
  const Eigen::Index n = P_.rows();
  ColumnsN3 PHt(n, 3);
  for (int c = 0; c < 3; ++c) {
    const Eigen::Index k = offset + c;
    for (Eigen::Index i = 0; i < k; ++i) PHt(i, c) = P_(k, i);
    PHt.col(c).tail(n - k) = P_.col(k).tail(n - k);
  }
  const Matrix3 HPHt = PHt.middleRows<3>(offset);
  const UpdateResult result = joseph_update_3(P_, x_, PHt, HPHt, x_.segment<3>(offset), r, R, gate);
  if (result.accepted) upper_stale_ = true;
  return result;
}

UpdateResult ErrorStateKalman::update_selected_with_block(int offset, int block_offset, const Matrix3& H_block,
                                                          const Vector3& r, const Matrix3& R, double gate) {
  // H = [.. I at offset .. H_b at block_offset ..]: P H^T = P_:,o + P_:,b H_b^T,
  // H P H^T = P_oo + H_b P_bo + P_ob H_b^T + H_b P_bb H_b^T.
  mirror_lower();
  ColumnsN3 PHt = P_.middleCols<3>(offset);
  PHt.noalias() += P_.middleCols<3>(block_offset) * H_block.transpose();
  const Matrix3 HPHt = PHt.middleRows<3>(offset) + H_block * PHt.middleRows<3>(block_offset);
  const Vector3 Hx = x_.segment<3>(offset) + H_block * x_.segment<3>(block_offset);
  const UpdateResult result = joseph_update_3(P_, x_, PHt, HPHt, Hx, r, R, gate);
  if (result.accepted) upper_stale_ = true;
  return result;
}

FilterHealth ErrorStateKalman::health() const {
  mirror_lower();
  FilterHealth h;
  h.finite = P_.allFinite() && x_.allFinite();
  h.min_diagonal = P_.diagonal().minCoeff();
  if (h.finite) {
    const Eigen::LLT<Eigen::MatrixXd> llt(P_);
    h.positive_definite = llt.info() == Eigen::Success && h.min_diagonal > 0.0;
  } else {
    h.positive_definite = false;
  }
  return h;
}

void ErrorStateKalman::require_healthy(const std::string& context) const {
  const FilterHealth h = health();
  if (!h.finite) {
    throw FilterDivergence(context + ": covariance or state is not finite");
  }
  if (!h.positive_definite) {
    throw FilterDivergence(context + ": covariance lost positive definiteness (min diagonal " +
                           std::to_string(h.min_diagonal) + ")");
  }
}

}  // namespace sinscal
