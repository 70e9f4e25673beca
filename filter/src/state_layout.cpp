#include "sinscal/filter/state_layout.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sinscal {

namespace {

std::string index_name(int i) { return "[" + std::to_string(i) + "]"; }

// Column of J_param_state for the installation entry (i, j) of dC.
int installation_param_index(int i, int j) {
  for (std::size_t n = 0; n < kInstallationEntries.size(); ++n) {
    if (kInstallationEntries[n].first == i && kInstallationEntries[n].second == j) {
      return TriadParam::installation + static_cast<int>(n);
    }
  }
  throw std::logic_error("not an off-diagonal entry");
}

TriadStateBlock make_block(const std::string& sensor, InstallationModel model, int offset) {
  TriadStateBlock block;
  block.offset = offset;
  std::vector<Eigen::Matrix<double, TriadParam::size, 1>> columns;
  auto add = [&](const std::string& name, Quantity quantity, int param_index, double weight) {
    Eigen::Matrix<double, TriadParam::size, 1> column = Eigen::Matrix<double, TriadParam::size, 1>::Zero();
    column(param_index) = weight;
    columns.push_back(column);
    block.names.push_back(sensor + "." + name);
    block.quantities.push_back(quantity);
  };
  const Quantity bias = sensor == "gyro" ? Quantity::gyro_bias : Quantity::accelerometer_bias;
  for (int i = 0; i < 3; ++i) add("bias" + index_name(i), bias, TriadParam::bias + i, 1.0);
  for (int i = 0; i < 3; ++i) {
    add("scale_factor_error" + index_name(i), Quantity::scale_factor, TriadParam::scale_factor_error + i, 1.0);
  }
  switch (triad_installation_model(model, sensor == "accelerometer")) {
    case InstallationModel::gyro_full_accel_lower:
      throw std::logic_error("a per-triad model resolves to one of the triad models");
    case InstallationModel::full:
      for (const auto& [i, j] : kInstallationEntries) {
        add("installation" + index_name(i) + index_name(j), Quantity::installation, installation_param_index(i, j), 1.0);
      }
      break;
    case InstallationModel::lower_triangular:
      for (const auto& [i, j] : kInstallationEntries) {
        if (i > j) {
          add("installation" + index_name(i) + index_name(j), Quantity::installation, installation_param_index(i, j), 1.0);
        }
      }
      break;
    case InstallationModel::misalignment: {
      // dC = [eta x]: dC(2,1) = eta_x, dC(1,2) = -eta_x, dC(0,2) = eta_y, dC(2,0) = -eta_y,
      // dC(1,0) = eta_z, dC(0,1) = -eta_z.
      for (int k = 0; k < 3; ++k) {
        Eigen::Matrix<double, TriadParam::size, 1> column = Eigen::Matrix<double, TriadParam::size, 1>::Zero();
        const Matrix3 S = skew(Vector3::Unit(k));
        for (const auto& [i, j] : kInstallationEntries) {
          column(installation_param_index(i, j)) = S(i, j);
        }
        columns.push_back(column);
        block.names.push_back(sensor + ".misalignment" + index_name(k));
        block.quantities.push_back(Quantity::installation);
      }
      break;
    }
  }
  block.size = static_cast<int>(columns.size());
  block.J_param_state.resize(TriadParam::size, block.size);
  for (int c = 0; c < block.size; ++c) {
    block.J_param_state.col(c) = columns[static_cast<std::size_t>(c)];
  }
  return block;
}

}  // namespace

StateLayout::StateLayout(InstallationModel model) : model_(model) {
  for (int i = 0; i < 3; ++i) names_.push_back("attitude_error" + index_name(i));
  for (int i = 0; i < 3; ++i) names_.push_back("velocity_error" + index_name(i));
  gyro_ = make_block("gyro", model, NavIdx::size);
  accelerometer_ = make_block("accelerometer", model, gyro_.offset + gyro_.size);
  names_.insert(names_.end(), gyro_.names.begin(), gyro_.names.end());
  names_.insert(names_.end(), accelerometer_.names.begin(), accelerometer_.names.end());
  quantities_.assign(3, Quantity::attitude);
  quantities_.insert(quantities_.end(), 3, Quantity::velocity);
  quantities_.insert(quantities_.end(), gyro_.quantities.begin(), gyro_.quantities.end());
  quantities_.insert(quantities_.end(), accelerometer_.quantities.begin(), accelerometer_.quantities.end());
  size_ = accelerometer_.offset + accelerometer_.size;
}

int StateLayout::add_group(const std::string& name, Quantity quantity, const std::vector<std::string>& state_names,
                           const Eigen::VectorXd& prior_sigma, const Eigen::VectorXd& initial) {
  if (name.empty()) throw std::invalid_argument("state group: empty name");
  if (find_group(name) != nullptr) throw std::invalid_argument("state group " + name + ": added twice");
  const int size = static_cast<int>(state_names.size());
  if (size == 0) throw std::invalid_argument("state group " + name + ": no states");
  if (prior_sigma.size() != size || (initial.size() != 0 && initial.size() != size)) {
    throw std::invalid_argument("state group " + name + ": " + std::to_string(size) +
                                " state names but a prior or initial value of another size");
  }
  for (int i = 0; i < size; ++i) {
    if (!(std::isfinite(prior_sigma(i)) && prior_sigma(i) > 0.0)) {
      throw std::invalid_argument("state group " + name + ": prior 1-sigma of " + state_names[static_cast<std::size_t>(i)] +
                                  " must be positive and finite");
    }
  }
  for (const std::string& state : state_names) {
    if (std::find(names_.begin(), names_.end(), state) != names_.end()) {
      throw std::invalid_argument("state group " + name + ": state name " + state + " is already used");
    }
  }
  if (size_ + size > kMaxStates) {
    throw std::invalid_argument("state group " + name + ": the layout would have " + std::to_string(size_ + size) +
                                " states, more than the " + std::to_string(kMaxStates) +
                                " the filter holds: estimate fewer of the optional terms together (the four nonlinear "
                                "terms have 15 states, the temperature coefficients 12, the real-data terms 19, the "
                                "table lever arm 3)");
  }
  StateGroup group;
  group.name = name;
  group.quantity = quantity;
  group.offset = size_;
  group.size = size;
  group.names = state_names;
  group.prior_sigma = prior_sigma;
  group.initial = initial.size() == 0 ? Eigen::VectorXd::Zero(size) : initial;
  names_.insert(names_.end(), state_names.begin(), state_names.end());
  quantities_.insert(quantities_.end(), static_cast<std::size_t>(size), quantity);
  size_ += size;
  groups_.push_back(std::move(group));
  return groups_.back().offset;
}

const StateGroup* StateLayout::find_group(const std::string& name) const {
  for (const StateGroup& group : groups_) {
    if (group.name == name) return &group;
  }
  return nullptr;
}

Eigen::VectorXd misalignment_functional(const StateLayout& layout, MisalignmentCombination combination,
                                        int axis) {
  // eta_axis = vee((dC - dC^T) / 2)_axis = sum over the off-diagonal (i, j) of [e_axis x](i, j) dC(i, j) / 2.
  const Matrix3 S = skew(Vector3::Unit(axis));
  TriadParamVector w = TriadParamVector::Zero();
  for (std::size_t n = 0; n < kInstallationEntries.size(); ++n) {
    const auto [i, j] = kInstallationEntries[n];
    w(TriadParam::installation + static_cast<int>(n)) = S(i, j) / 2.0;
  }
  const bool common = combination == MisalignmentCombination::common;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(layout.size());
  c.segment(layout.gyro().offset, layout.gyro().size) =
      (common ? 0.5 : 1.0) * (layout.gyro().J_param_state.transpose() * w);
  c.segment(layout.accelerometer().offset, layout.accelerometer().size) =
      (common ? 0.5 : -1.0) * (layout.accelerometer().J_param_state.transpose() * w);
  return c;
}

namespace {
// Relative residual below which the projection onto the model is exact (round-off of a 12 x k QR
// with O(1) entries).
constexpr double kRepresentableTolerance = 1e-12;
}  // namespace

TriadParamVector body_rotation_derivative(const TriadErrors& e, const Vector3& zeta) {
  // (I + dC')(I + K')^-1 = (I + [zeta x])(I + dC)(I + K)^-1 with dC' zero on the diagonal: with
  // A = [zeta x](I + dC), (I + dC + A) = (I + dC')(I + E), E = diag(A), to first order in zeta
  //   dC'_ij = dC_ij + A_ij - dC_ij A_jj,   (1 + k'_i) = (1 + k_i) / (1 + A_ii).
  const Matrix3 A = skew(zeta) * (Matrix3::Identity() + e.installation);
  TriadErrors d;
  d.bias.setZero();
  for (int i = 0; i < 3; ++i) d.scale_factor_error(i) = -(1.0 + e.scale_factor_error(i)) * A(i, i);
  d.installation.setZero();
  for (const auto& [i, j] : kInstallationEntries) d.installation(i, j) = A(i, j) - e.installation(i, j) * A(j, j);
  return pack(d);
}

TriadErrors rotate_body_frame(const TriadErrors& e, const Matrix3& C_bnew_b) {
  // (I + dC')(I + K')^-1 = C_bnew_b (I + dC)(I + K)^-1, dC' zero on the diagonal: column j of the
  // left side is (e_j + dC'_j) / (1 + k'_j), so 1 + k'_j = 1 / M'_jj and dC'_ij = M'_ij / M'_jj.
  const Matrix3 M = C_bnew_b * (Matrix3::Identity() + e.installation) *
                    (Vector3::Ones() + e.scale_factor_error).cwiseInverse().asDiagonal();
  TriadErrors rotated;
  rotated.bias = e.bias;  // in the sensor's own axes: no frame
  for (int j = 0; j < 3; ++j) {
    rotated.scale_factor_error(j) = 1.0 / M(j, j) - 1.0;
    for (int i = 0; i < 3; ++i) rotated.installation(i, j) = i == j ? 0.0 : M(i, j) / M(j, j);
  }
  return rotated;
}

CouplingSubspace common_misalignment_directions(const StateLayout& layout, const Matrix3& C_n_b0) {
  // At zero errors body_rotation_derivative is exactly [zeta x] in the installation, zero elsewhere.
  return common_misalignment_directions(layout, C_n_b0, ImuParameters{});
}

CouplingSubspace common_misalignment_directions(const StateLayout& layout, const Matrix3& C_n_b0,
                                                const ImuParameters& at) {
  return CommonMisalignmentBasis(layout).at(C_n_b0, at);
}

CommonMisalignmentBasis::CommonMisalignmentBasis(const StateLayout& layout)
    : layout_(&layout), gyro_qr_(layout.gyro().J_param_state), accel_qr_(layout.accelerometer().J_param_state) {}

CouplingSubspace CommonMisalignmentBasis::at(const Matrix3& C_n_b0, const ImuParameters& at) const {
  CouplingSubspace result;
  result.directions = Eigen::MatrixXd::Zero(layout_->size(), 3);
  result.representable = true;
  for (int k = 0; k < 3; ++k) {
    const Vector3 zeta = Vector3::Unit(k);
    result.directions.col(k).segment<3>(NavIdx::att) = C_n_b0 * zeta;
    for (const bool gyro : {true, false}) {
      const TriadStateBlock& block = gyro ? layout_->gyro() : layout_->accelerometer();
      // The parameter change of the triad whose body frame is rotated by zeta (at zero errors the
      // installation error [zeta x]), and the states of the model that produce exactly these
      // parameters (dp = J_param_state dx).
      const TriadParamVector p = body_rotation_derivative(gyro ? at.gyro : at.accelerometer, zeta);
      const Eigen::VectorXd states = (gyro ? gyro_qr_ : accel_qr_).solve(p);
      const TriadParamVector reproduced = block.J_param_state * states;
      if ((reproduced - p).norm() > kRepresentableTolerance * p.norm()) result.representable = false;
      result.directions.col(k).segment(block.offset, block.size) = states;
    }
  }
  if (!result.representable) result.directions.resize(layout_->size(), 0);
  return result;
}

}  // namespace sinscal
