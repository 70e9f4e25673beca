#include "sinscal/design/objective.hpp"

#include <Eigen/LU>

#include "sinscal/observability/coupling.hpp"

namespace sinscal::design {

namespace {

// The group of a triad state from its column of J_param_state (a column touches only one kind of
// SPEC parameter, as prior_covariance relies on).
TargetGroup triad_group(const TriadStateBlock& block, int c, bool gyro) {
  const TriadParamVector column = block.J_param_state.col(c);
  if (column.segment<3>(TriadParam::bias).cwiseAbs().maxCoeff() > 0.0) {
    return gyro ? TargetGroup::gyro_bias : TargetGroup::accelerometer_bias;
  }
  if (column.segment<3>(TriadParam::scale_factor_error).cwiseAbs().maxCoeff() > 0.0) {
    return gyro ? TargetGroup::gyro_scale_factor : TargetGroup::accelerometer_scale_factor;
  }
  return gyro ? TargetGroup::gyro_installation : TargetGroup::accelerometer_installation;
}

}  // namespace

const char* to_string(TargetGroup group) {
  switch (group) {
    case TargetGroup::navigation: return "navigation";
    case TargetGroup::gyro_bias: return "gyro bias";
    case TargetGroup::gyro_scale_factor: return "gyro scale factor";
    case TargetGroup::gyro_installation: return "gyro installation";
    case TargetGroup::accelerometer_bias: return "accelerometer bias";
    case TargetGroup::accelerometer_scale_factor: return "accelerometer scale factor";
    case TargetGroup::accelerometer_installation: return "accelerometer installation";
    case TargetGroup::real_data_term: return "real-data term";
  }
  return "unknown";
}

std::vector<TargetGroup> target_groups(const StateLayout& layout) {
  std::vector<TargetGroup> groups(static_cast<std::size_t>(layout.size()), TargetGroup::real_data_term);
  for (int i = 0; i < NavIdx::size; ++i) groups[static_cast<std::size_t>(i)] = TargetGroup::navigation;
  for (int c = 0; c < layout.gyro().size; ++c) {
    groups[static_cast<std::size_t>(layout.gyro().offset + c)] = triad_group(layout.gyro(), c, true);
  }
  for (int c = 0; c < layout.accelerometer().size; ++c) {
    groups[static_cast<std::size_t>(layout.accelerometer().offset + c)] =
        triad_group(layout.accelerometer(), c, false);
  }
  return groups;
}

Score score_prediction(const ScoringModel& model, const Prediction& prediction, const Targets& targets,
                       const Matrix3& C_n_b0) {
  const StateLayout& layout = model.layout;
  const int n = layout.size();
  Score score;
  Eigen::MatrixXd P = prediction.covariance;
  if (model.observe == Observation::velocity) {
    const CouplingSubspace coupling = common_misalignment_directions(layout, C_n_b0);
    if (coupling.representable) {
      Eigen::MatrixXd L(3, n);
      for (int axis = 0; axis < 3; ++axis) {
        L.row(axis) = misalignment_functional(layout, MisalignmentCombination::common, axis).transpose();
      }
      const Eigen::Matrix3d LD = L * coupling.directions;
      const Eigen::MatrixXd Pi =
          Eigen::MatrixXd::Identity(n, n) - coupling.directions * LD.partialPivLu().solve(L);
      P = Pi * P * Pi.transpose();
      score.common_misalignment_removed = true;
    }
  }
  score.sigma = P.diagonal().cwiseMax(0.0).cwiseSqrt();
  score.target = Eigen::VectorXd::Zero(n);
  const std::vector<TargetGroup> groups = target_groups(layout);
  for (int i = 0; i < n; ++i) {
    switch (groups[static_cast<std::size_t>(i)]) {
      case TargetGroup::navigation: break;
      case TargetGroup::gyro_bias: score.target(i) = targets.gyro_bias; break;
      case TargetGroup::accelerometer_bias: score.target(i) = targets.accelerometer_bias; break;
      case TargetGroup::gyro_scale_factor:
      case TargetGroup::accelerometer_scale_factor: score.target(i) = targets.scale_factor; break;
      case TargetGroup::gyro_installation:
      case TargetGroup::accelerometer_installation: score.target(i) = targets.installation; break;
      case TargetGroup::real_data_term:
        score.target(i) = targets.real_data_prior_fraction * model.prior_sigma(i);
        break;
    }
  }
  score.ratio = Eigen::VectorXd::Zero(n);
  for (int i = NavIdx::size; i < n; ++i) {
    score.ratio(i) = score.sigma(i) / score.target(i);
    if (score.worst_state < 0 || score.ratio(i) > score.worst_ratio) {
      score.worst_ratio = score.ratio(i);
      score.worst_state = i;
    }
  }
  return score;
}

Score score_trajectory(const ScoringModel& model, const TurntableTrajectory& trajectory, const Targets& targets,
                       const ScoringOptions& options) {
  const Prediction prediction = predict_covariance(model, trajectory, options);
  return score_prediction(model, prediction, targets, trajectory.at(0.0).C_n_b);
}

}  // namespace sinscal::design
