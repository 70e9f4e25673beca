#include "sinscal/filter/multi_position_fit.hpp"

#include <Eigen/Cholesky>
#include <array>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

namespace sinscal {

namespace {

// The accelerometer fit's parameter vector x: bias, scale-factor errors and the installation's three
// lower entries dC(1,0), dC(2,0), dC(2,1) (the upper ones are zero: the body frame is the accelerometer's).
struct AccelFitIdx {
  static constexpr int bias = 0;
  static constexpr int scale_factor_error = 3;
  static constexpr int installation_lower = 6;
  static constexpr int size = 9;
};
static_assert(AccelFitIdx::installation_lower + 3 == AccelFitIdx::size, "three lower installation entries");
// The gyro fit's: scale-factor errors and the six installation entries (the bias comes from the rests).
struct GyroFitIdx {
  static constexpr int scale_factor_error = 0;
  static constexpr int installation = 3;
  static constexpr int size = 9;
};
static_assert(GyroFitIdx::installation + static_cast<int>(kInstallationEntries.size()) == GyroFitIdx::size,
              "all six installation entries");
static_assert(AccelFitIdx::size == GyroFitIdx::size, "both fits share one Levenberg-Marquardt of fixed size");
constexpr int kFitSize = AccelFitIdx::size;

// x(k) is entry fitted[k] of the triad's TriadParam vector.
using FittedEntries = std::array<int, kFitSize>;

constexpr FittedEntries accel_fitted_entries() {
  FittedEntries fitted{};
  for (int a = 0; a < 3; ++a) {
    fitted[AccelFitIdx::bias + a] = TriadParam::bias + a;
    fitted[AccelFitIdx::scale_factor_error + a] = TriadParam::scale_factor_error + a;
  }
  int next = AccelFitIdx::installation_lower;
  for (int e = 0; e < static_cast<int>(kInstallationEntries.size()); ++e) {
    const bool lower = kInstallationEntries[e].second < kInstallationEntries[e].first;
    if (lower) fitted[next++] = TriadParam::installation + e;
  }
  return fitted;
}

constexpr FittedEntries gyro_fitted_entries() {
  FittedEntries fitted{};
  for (int a = 0; a < 3; ++a) fitted[GyroFitIdx::scale_factor_error + a] = TriadParam::scale_factor_error + a;
  for (int e = 0; e < static_cast<int>(kInstallationEntries.size()); ++e) {
    fitted[GyroFitIdx::installation + e] = TriadParam::installation + e;
  }
  return fitted;
}

constexpr FittedEntries kAccelFitted = accel_fitted_entries();
constexpr FittedEntries kGyroFitted = gyro_fitted_entries();

constexpr int kMaxIterations = 200;
constexpr double kRelativeCostTolerance = 1e-12;  // a step that lowers the cost by less ends the fit
constexpr double kRelativeStepTolerance = 1e-10;  // ... or that moves the parameters by less (relative to 1 + |x|)
constexpr double kInitialDamping = 1e-3;          // lambda of the first LM step (relative to diag(J^T J))
// The gyro Jacobian's central-difference step per parameter: scale factors and angles are
// dimensionless, well inside the linear range and far above round-off (O(h^2) ~ 1e-14 relative).
constexpr double kGyroDifferenceStep = 1e-6;

using FitVector = Eigen::Matrix<double, kFitSize, 1>;
using FitMatrix = Eigen::Matrix<double, kFitSize, kFitSize>;
using Residual = std::function<Eigen::VectorXd(const FitVector&, Eigen::MatrixXd*)>;

struct LmResult {
  FitVector x;
  Eigen::VectorXd residual;
  Eigen::MatrixXd J;
  int iterations = 0;
};

/// Levenberg-Marquardt with Marquardt's scaling (Nocedal & Wright 2006, sec. 10.3, eq. 10.39).
LmResult levenberg_marquardt(const Residual& f, const FitVector& x0, const char* what) {
  LmResult lm;
  lm.x = x0;
  lm.residual = f(lm.x, &lm.J);
  double cost = lm.residual.squaredNorm();
  double lambda = kInitialDamping;
  for (lm.iterations = 0; lm.iterations < kMaxIterations; ++lm.iterations) {
    const FitMatrix JtJ = lm.J.transpose() * lm.J;
    const FitVector g = lm.J.transpose() * lm.residual;
    bool improved = false;
    while (lambda < 1e12) {
      FitMatrix A = JtJ;
      A.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-300);
      const FitVector step = -A.ldlt().solve(g);
      const FitVector x_new = lm.x + step;
      Eigen::MatrixXd J_new;
      const Eigen::VectorXd r_new = f(x_new, &J_new);
      const double cost_new = r_new.squaredNorm();
      if (std::isfinite(cost_new) && cost_new < cost) {
        const double decrease = cost - cost_new;
        const bool small_step = step.norm() <= kRelativeStepTolerance * (1.0 + lm.x.norm());
        lm.x = x_new;
        lm.residual = r_new;
        lm.J = J_new;
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
        if (decrease <= kRelativeCostTolerance * cost || small_step) return lm;
        cost = cost_new;
        break;
      }
      lambda *= 10.0;
    }
    if (!improved) return lm;  // no step lowers the cost: at the minimum within round-off
  }
  throw std::invalid_argument(std::string("the multi-position fit of the ") + what + " did not converge in " +
                              std::to_string(kMaxIterations) + " iterations");
}

TriadErrors with_fitted(const TriadErrors& start, const FittedEntries& fitted, const FitVector& x) {
  TriadParamVector p = pack(start);
  for (int k = 0; k < kFitSize; ++k) p(fitted[k]) = x(k);
  return unpack(p);
}

FitVector fitted_of(const TriadErrors& e, const FittedEntries& fitted) {
  const TriadParamVector p = pack(e);
  FitVector x;
  for (int k = 0; k < kFitSize; ++k) x(k) = p(fitted[k]);
  return x;
}

/// (J^T J)^-1's diagonal square roots (the rows are weighted by their sigma), times s = sqrt(sum r^2 /
/// (m - n)) of the data rows when their scatter exceeds the sigma given (s > 1).
FitVector fit_sigma(const LmResult& lm, Eigen::Index data_rows) {
  const double dof = static_cast<double>(data_rows - kFitSize);
  const double s2 = lm.residual.head(data_rows).squaredNorm() / std::max(dof, 1.0);
  const FitMatrix JtJ = lm.J.transpose() * lm.J;
  const FitMatrix cov = JtJ.ldlt().solve(FitMatrix::Identity()) * std::max(s2, 1.0);
  return cov.diagonal().cwiseMax(0.0).cwiseSqrt();
}

/// The prior's 1-sigma of the fitted entries (TriadParam order).
FitVector prior_sigma_of(const TriadSigma& prior, const FittedEntries& fitted) {
  FitVector sigma;
  for (int k = 0; k < kFitSize; ++k) {
    const int i = fitted[k];
    sigma(k) = i < TriadParam::scale_factor_error ? prior.bias
               : i < TriadParam::installation   ? prior.scale_factor_error
                                                : prior.installation;
  }
  return sigma;
}

/// Appends the prior rows (x - x0) / sigma (entries of sigma 0: no prior) to r and J.
void append_prior(const FitVector& x, const FitVector& x0, const FitVector& sigma, Eigen::Index at, Eigen::VectorXd& r,
                  Eigen::MatrixXd* J) {
  for (int k = 0; k < kFitSize; ++k) {
    const double w = sigma(k) > 0.0 ? 1.0 / sigma(k) : 0.0;
    r(at + k) = (x(k) - x0(k)) * w;
    if (J) {
      J->row(at + k).setZero();
      (*J)(at + k, k) = w;
    }
  }
}

}  // namespace

Matrix3 integrate_motion(const TriadErrors& gyro, const PositionMotion& motion) {
  Matrix3 C = Matrix3::Identity();
  for (std::size_t k = 0; k < motion.dtheta.size(); ++k) {
    C = C * exp_so3(compensate_increment(gyro, motion.dtheta[k], motion.dt[k]));
  }
  return C;
}

MultiPositionData collect_multi_position_data(ImuSource& imu, const std::vector<RestInterval>& rests) {
  MultiPositionData data;
  data.positions.resize(rests.size());
  if (rests.size() > 1) data.motions.resize(rests.size() - 1);
  std::vector<Vector3> dtheta_sum(rests.size(), Vector3::Zero());
  std::vector<Vector3> dv_sum(rests.size(), Vector3::Zero());
  imu.rewind();
  ImuSample sample;
  bool have_previous = false;
  double t_prev = 0.0;
  std::size_t i = 0;  // the rest at or after the sample
  while (imu.next(sample)) {
    const double dt = sample.t - t_prev;
    const bool counted = have_previous;
    have_previous = true;
    t_prev = sample.t;
    if (!counted) continue;  // the first sample has no interval (docs/formats.md section 11, item 5)
    while (i < rests.size() && sample.t > rests[i].t_end) ++i;
    if (i == rests.size()) break;
    if (sample.t > rests[i].t_begin) {
      dtheta_sum[i] += sample.dtheta;
      dv_sum[i] += sample.dv;
      data.positions[i].duration += dt;
    } else if (i > 0) {
      data.motions[i - 1].dtheta.push_back(sample.dtheta);
      data.motions[i - 1].dt.push_back(dt);
    }
  }
  imu.rewind();
  for (std::size_t k = 0; k < rests.size(); ++k) {
    const double T = data.positions[k].duration;
    if (T > 0.0) {
      data.positions[k].omega_meas = dtheta_sum[k] / T;
      data.positions[k].f_meas = dv_sum[k] / T;
    }
  }
  return data;
}

namespace {

void check_multi_position_data(const MultiPositionData& data) {
  const std::size_t n = data.positions.size();
  if (n < kMinStaticPositions) {
    throw std::invalid_argument("the multi-position fit needs at least " + std::to_string(kMinStaticPositions) +
                                " static positions, the data hold " + std::to_string(n));
  }
  if (data.motions.size() + 1 != n) throw std::invalid_argument("the multi-position data need one motion between each two positions");
  for (const StaticPosition& p : data.positions) {
    if (!(p.duration > 0.0)) throw std::invalid_argument("a static position of the multi-position fit holds no sample");
  }
  for (const PositionMotion& m : data.motions) {
    if (m.dtheta.empty()) throw std::invalid_argument("a motion of the multi-position fit holds no sample");
  }
}

// 1. Accelerometer: r_i = (|compensate(a, f_i)| - g) / sigma_i, J_i = u_i^T J_comp_p / sigma_i
// (analytic), sigma_i = hypot(VRW / sqrt(T_i), floor); then the prior rows.
void fit_accelerometer(const MultiPositionData& data, const MultiPositionSettings& settings,
                       const TriadErrors& accel_start, MultiPositionFit& fit) {
  const std::size_t n = data.positions.size();
  const Eigen::Index rows = static_cast<Eigen::Index>(n);
  const double g = settings.gravity;
  TriadErrors accel0 = accel_start;
  for (const auto& [r, c] : kInstallationEntries) {
    if (c > r) accel0.installation(r, c) = 0.0;
  }
  const FitVector accel_x0 = fitted_of(accel0, kAccelFitted);
  const FitVector accel_prior = prior_sigma_of(settings.accel_prior, kAccelFitted);
  std::vector<double> accel_sigma(n);
  for (std::size_t i = 0; i < n; ++i) {
    accel_sigma[i] = std::hypot(settings.accel_vrw / std::sqrt(data.positions[i].duration), settings.position_floor);
  }
  const Residual accel_residual = [&](const FitVector& x, Eigen::MatrixXd* J) {
    const TriadErrors a = with_fitted(accel0, kAccelFitted, x);
    Eigen::VectorXd r(rows + kFitSize);
    if (J) J->resize(rows + kFitSize, kFitSize);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Index row = static_cast<Eigen::Index>(i);
      const Vector3 f = compensate(a, data.positions[i].f_meas);
      const double norm = f.norm();
      r(row) = (norm - g) / accel_sigma[i];
      if (J) {
        const TriadJacobian J_comp = compensation_jacobian(a, data.positions[i].f_meas, 1.0);
        const Eigen::Matrix<double, 1, TriadParam::size> J_row = (f / norm).transpose() * J_comp / accel_sigma[i];
        for (int k = 0; k < kFitSize; ++k) (*J)(row, k) = J_row(kAccelFitted[k]);
      }
    }
    append_prior(x, accel_x0, accel_prior, rows, r, J);
    return r;
  };
  const LmResult accel_lm = levenberg_marquardt(accel_residual, accel_x0, "accelerometer");
  fit.accel = with_fitted(accel0, kAccelFitted, accel_lm.x);
  fit.accel_sigma = with_fitted(TriadErrors{}, kAccelFitted, fit_sigma(accel_lm, rows));
  fit.accel_iterations = accel_lm.iterations;
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = compensate(fit.accel, data.positions[i].f_meas).norm() - g;
    sum_sq += e * e;
  }
  fit.accel_rms_norm_error = std::sqrt(sum_sq / static_cast<double>(n));
}

// 2. Gyro bias: the rests' mean rate less Earth rate's vertical component. At rest omega_ib_b =
// C_b_n omega_ie_n, whose component along up is Omega_ie sin L; the bias acts before the
// scale factors and the installation, which at the start estimate are applied to it.
Vector3 gyro_bias_from_rests(const MultiPositionData& data, const MultiPositionSettings& settings,
                             const std::vector<Vector3>& u, const TriadErrors& gyro0) {
  Vector3 sum = Vector3::Zero();
  double T = 0.0;
  for (std::size_t i = 0; i < data.positions.size(); ++i) {
    const StaticPosition& p = data.positions[i];
    // omega_meas = bias + (I + K)(I + dC)^-1 omega_b at the start's scale and installation
    const Vector3 earth_meas = measure(TriadErrors{Vector3::Zero(), gyro0.scale_factor_error, gyro0.installation},
                                       settings.earth_rate_up * u[i]);
    sum += (p.omega_meas - earth_meas) * p.duration;
    T += p.duration;
  }
  return sum / T;
}

// Each motion's 1-sigma: hypot(ARW sqrt(T_motion), level noise of both rests, floor).
std::vector<double> motion_sigmas(const MultiPositionData& data, const MultiPositionSettings& settings) {
  const std::size_t n = data.positions.size();
  const double g = settings.gravity;
  std::vector<double> gyro_sigma(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    double T = 0.0;
    for (double dt : data.motions[i].dt) T += dt;
    const double level_i = settings.accel_vrw / (g * std::sqrt(data.positions[i].duration));
    const double level_j = settings.accel_vrw / (g * std::sqrt(data.positions[i + 1].duration));
    gyro_sigma[i] = std::sqrt(settings.gyro_arw * settings.gyro_arw * T + level_i * level_i + level_j * level_j +
                              settings.direction_floor * settings.direction_floor);
  }
  return gyro_sigma;
}

// 3. Gyro scale factors and installation: r_i = (C_bi_bj^T u_i - u_j) / sigma_i, J by central
// differences; the prior rows.
LmResult fit_gyro_rotation(const MultiPositionData& data, const MultiPositionSettings& settings,
                           const std::vector<Vector3>& u, const std::vector<double>& gyro_sigma,
                           const TriadErrors& gyro0, const FitVector& gyro_prior_centre) {
  const std::size_t n = data.positions.size();
  const Eigen::Index motion_rows = 3 * static_cast<Eigen::Index>(n - 1);
  const FitVector gyro_x0 = fitted_of(gyro0, kGyroFitted);
  const FitVector gyro_prior = prior_sigma_of(settings.gyro_prior, kGyroFitted);
  const auto motion_residuals = [&](const FitVector& x) {
    const TriadErrors gyro = with_fitted(gyro0, kGyroFitted, x);
    Eigen::VectorXd r(motion_rows);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const Matrix3 C = integrate_motion(gyro, data.motions[i]);
      r.segment<3>(3 * static_cast<Eigen::Index>(i)) = (C.transpose() * u[i] - u[i + 1]) / gyro_sigma[i];
    }
    return r;
  };
  const Residual gyro_residual = [&](const FitVector& x, Eigen::MatrixXd* J) {
    Eigen::VectorXd r(motion_rows + kFitSize);
    r.head(motion_rows) = motion_residuals(x);
    if (J) {
      J->resize(motion_rows + kFitSize, kFitSize);
      for (int k = 0; k < kFitSize; ++k) {
        FitVector xp = x;
        FitVector xm = x;
        xp(k) += kGyroDifferenceStep;
        xm(k) -= kGyroDifferenceStep;
        J->block(0, k, motion_rows, 1) = (motion_residuals(xp) - motion_residuals(xm)) / (2.0 * kGyroDifferenceStep);
      }
    }
    append_prior(x, gyro_prior_centre, gyro_prior, motion_rows, r, J);
    return r;
  };
  return levenberg_marquardt(gyro_residual, gyro_x0, "gyro");
}

}  // namespace

MultiPositionFit fit_multi_position(const MultiPositionData& data, const MultiPositionSettings& settings,
                                    const TriadErrors& gyro_start, const TriadErrors& accel_start) {
  check_multi_position_data(data);
  const std::size_t n = data.positions.size();
  MultiPositionFit fit;
  fit_accelerometer(data, settings, accel_start, fit);

  // The gravity direction of each rest (up in b: f_ib_b at rest is -g).
  std::vector<Vector3> u(n);
  for (std::size_t i = 0; i < n; ++i) u[i] = compensate(fit.accel, data.positions[i].f_meas).normalized();

  // Two rounds of 2. and 3.: Earth rate's vertical component enters the rests' mean rate through the
  // scale factors and installation, known only after step 3; the second round removes it with the fitted ones.
  TriadErrors gyro0 = gyro_start;
  const FitVector gyro_prior_centre = fitted_of(gyro_start, kGyroFitted);
  const Eigen::Index motion_rows = 3 * static_cast<Eigen::Index>(n - 1);
  const std::vector<double> gyro_sigma = motion_sigmas(data, settings);
  LmResult gyro_lm;
  for (int round = 0; round < 2; ++round) {
    gyro0.bias = gyro_bias_from_rests(data, settings, u, gyro0);
    gyro_lm = fit_gyro_rotation(data, settings, u, gyro_sigma, gyro0, gyro_prior_centre);
    fit.gyro = with_fitted(gyro0, kGyroFitted, gyro_lm.x);
    fit.gyro_sigma = with_fitted(TriadErrors{}, kGyroFitted, fit_sigma(gyro_lm, motion_rows));
    gyro0.scale_factor_error = fit.gyro.scale_factor_error;
    gyro0.installation = fit.gyro.installation;
  }
  // The bias's uncertainty: the horizontal Earth rate not removed, averaged over the rests at best.
  fit.gyro_sigma.bias.setConstant(settings.earth_rate_horizontal);
  // The angle of each motion's misfit (the residual is a chord of the unit sphere: 2 asin(|r| / 2)).
  double sum_sq = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double chord = gyro_lm.residual.segment<3>(3 * static_cast<Eigen::Index>(i)).norm() * gyro_sigma[i];
    const double angle = 2.0 * std::asin(std::min(1.0, chord / 2.0));
    sum_sq += angle * angle;
  }
  fit.gyro_rms_angle = std::sqrt(sum_sq / static_cast<double>(n - 1));
  fit.gyro_iterations = gyro_lm.iterations;  // of the second round
  return fit;
}

}  // namespace sinscal
