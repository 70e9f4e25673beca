#include "sinscal/filter/observation_models.hpp"

#include <Eigen/Cholesky>
#include <boost/math/distributions/chi_squared.hpp>

#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/table_lever_arm.hpp"

namespace sinscal {

Eigen::MatrixXd Observation3::whitened_H(int n) const {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, n);
  if (covariance) {
    // R = L L^T: L^-1 H has the information H^T R^-1 H.
    H.middleCols<3>(offset).setIdentity();
    if (block_offset >= 0) H.middleCols<3>(block_offset) = H_block;
    const Eigen::LLT<Matrix3> llt(*covariance);
    return llt.matrixL().solve(H);
  }
  H.middleCols<3>(offset) = Matrix3::Identity() / sigma;
  if (block_offset >= 0) H.middleCols<3>(block_offset) = H_block / sigma;
  return H;
}

Observation3 zero_velocity_observation(const Vector3& v_n, double sigma) {
  Observation3 o;
  o.offset = NavIdx::dv;
  o.residual = v_n;
  o.sigma = sigma;
  return o;
}

Observation3 table_zero_velocity_observation(const Vector3& v_n, const Matrix3& C_n_b, const Vector3& omega_nb_b,
                                             const Vector3& r, const StateGroup* arm_group, double sigma) {
  Observation3 o;
  o.offset = NavIdx::dv;
  o.residual = v_n - table_lever_arm_velocity(C_n_b, omega_nb_b, r);
  o.sigma = sigma;
  if (arm_group != nullptr) {
    o.block_offset = arm_group->offset;
    o.H_block = -table_lever_arm_jacobian(C_n_b, omega_nb_b);
  }
  return o;
}

Observation3 reference_attitude_observation(const Matrix3& C_n_b_reference, const Matrix3& C_n_b_estimate,
                                            double sigma) {
  Observation3 o;
  o.offset = NavIdx::att;
  o.residual = attitude_residual(C_n_b_reference, C_n_b_estimate);
  o.sigma = sigma;
  return o;
}

UpdateResult apply_observation(ErrorStateKalman& kf, const Observation3& o, double gate) {
  if (o.block_offset >= 0) return kf.update_selected_with_block(o.offset, o.block_offset, o.H_block, o.residual, o.R(), gate);
  return kf.update_selected(o.offset, o.residual, o.R(), gate);
}

namespace {
double chi_square_gate(double probability, int dof) {
  if (probability <= 0.0) return 0.0;
  const boost::math::chi_squared_distribution<double> chi2(dof);
  return boost::math::quantile(chi2, probability);
}
}  // namespace

Gate::Gate(double probability, int max_consecutive)
    : gate_(chi_square_gate(probability, 3)), max_consecutive_(static_cast<std::size_t>(max_consecutive)) {}

double Gate::threshold() const { return streak_ >= max_consecutive_ ? 0.0 : gate_; }

void Gate::record(const UpdateResult& update) {
  if (!update.accepted) {
    ++rejected_;
    ++streak_;
    return;
  }
  ++accepted_;
  nis_sum_ += update.nis / 3.0;
  if (streak_ >= max_consecutive_) {
    ++forced_;
    max_forced_nis_ = std::max(max_forced_nis_, update.nis / 3.0);
  }
  streak_ = 0;
}

void Gate::reset() {
  streak_ = 0;
  accepted_ = 0;
  rejected_ = 0;
  forced_ = 0;
  nis_sum_ = 0.0;
  max_forced_nis_ = 0.0;
}

double Gate::nis_mean() const { return accepted_ ? nis_sum_ / static_cast<double>(accepted_) : 0.0; }

}  // namespace sinscal
