#include "sinscal/design/objective.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "sinscal/mechanization/earth.hpp"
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
  // With the program reference the commanded body-axis turns observe it (commanded_transition.hpp).
  if (model.observe == Observation::velocity && !model.program_angle_sigma) {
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
  score.duration = prediction.duration;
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

const char* to_string(FloorCause cause) {
  switch (cause) {
    case FloorCause::none: return "none";
    case FloorCause::angle_random_walk: return "angle random walk / sqrt(T)";
    case FloorCause::velocity_random_walk: return "velocity random walk / sqrt(T)";
    case FloorCause::angle_random_walk_level:
      return "angle random walk * sqrt(3 / (T (2 + W T + (W T)^2 / 3))), W the Earth rate (velocity only)";
  }
  return "unknown";
}

bool GroupRatio::at_floor() const { return floor > 0.0 && ratio <= floor * (1.0 + kFloorBand); }

bool Assessment::within_baseline() const { return excess <= allowed_excess + kRatioTie; }

std::vector<GroupRatio> group_ratios(const ScoringModel& model, const Score& score, double duration) {
  const std::vector<TargetGroup> groups = target_groups(model.layout);
  std::vector<GroupRatio> out;
  for (const TargetGroup g : kScoredGroups) {
    GroupRatio r;
    r.group = g;
    bool any = false;
    for (std::size_t i = 0; i < groups.size(); ++i) {
      if (groups[i] != g) continue;
      any = true;
      r.ratio = std::max(r.ratio, score.ratio(static_cast<Eigen::Index>(i)));
    }
    if (!any) continue;
    if (duration > 0.0 && (g == TargetGroup::gyro_bias || g == TargetGroup::accelerometer_bias)) {
      // sigma_i >= noise_i / sqrt(T) per axis (the header), so the group's largest ratio is at least
      // the largest axis bound over the target.
      const bool gyro = g == TargetGroup::gyro_bias;
      const int offset = gyro ? model.layout.gyro().bias_offset() : model.layout.accelerometer().bias_offset();
      const Vector3& noise = gyro ? model.noise.gyro_arw : model.noise.accel_vrw;
      for (int i = 0; i < 3; ++i) {
        r.floor = std::max(r.floor, noise(i) / std::sqrt(duration) / score.target(offset + i));
      }
      r.cause = gyro ? FloorCause::angle_random_walk : FloorCause::velocity_random_walk;
      if (gyro && model.observe == Observation::velocity && !model.program_angle_sigma) {
        // Velocity only, the heading is seen through the Earth rate alone (the header): trace of the
        // information <= T (2 + W T + (W T)^2 / 3) / ARW_min^2 + sum 1 / prior^2, and the largest of
        // three variances is at least 3 / trace.
        const double x = wgs84::kEarthRate * duration;
        double information = duration * (2.0 + x + x * x / 3.0) / (noise.minCoeff() * noise.minCoeff());
        double largest_target = 0.0;
        for (int i = 0; i < 3; ++i) {
          const double prior = model.prior_sigma(offset + i);
          information += 1.0 / (prior * prior);
          largest_target = std::max(largest_target, score.target(offset + i));
        }
        const double level = std::sqrt(3.0 / information) / largest_target;
        if (level > r.floor) {
          r.floor = level;
          r.cause = FloorCause::angle_random_walk_level;
        }
      }
    }
    out.push_back(r);
  }
  return out;
}

Assessment assess(const std::vector<GroupRatio>& groups, const std::vector<GroupRatio>& baseline,
                  double allowed_excess) {
  Assessment a;
  a.allowed_excess = allowed_excess;
  a.groups = groups;
  double log_sum = 0.0;
  a.excess = baseline.empty() ? 0.0 : -1.0;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const GroupRatio& g = groups[k];
    a.minimax = std::max(a.minimax, std::max(g.ratio, (1.0 + kFloorBand) * g.floor));
    log_sum += std::log(g.ratio);
    if (k < baseline.size()) a.excess = std::max(a.excess, g.ratio / baseline[k].ratio - 1.0);
  }
  a.geometric_mean = groups.empty() ? 0.0 : std::exp(log_sum / static_cast<double>(groups.size()));
  return a;
}

bool assessed_better(const Assessment& a, const Assessment& b) {
  const bool a_within = a.within_baseline();
  const bool b_within = b.within_baseline();
  if (a_within != b_within) return a_within;
  if (!a_within && std::abs(a.excess - b.excess) > kRatioTie) return a.excess < b.excess;
  if (a.minimax < b.minimax * (1.0 - kRatioTie)) return true;
  if (a.minimax > b.minimax * (1.0 + kRatioTie)) return false;
  return a.geometric_mean < b.geometric_mean * (1.0 - kRatioTie);
}

Score score_trajectory(const ScoringModel& model, const TurntableTrajectory& trajectory, const Targets& targets,
                       const ScoringOptions& options) {
  const Prediction prediction = predict_covariance(model, trajectory, options);
  return score_prediction(model, prediction, targets, trajectory.at(0.0).C_n_b);
}

}  // namespace sinscal::design
