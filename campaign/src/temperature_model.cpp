#include "sinscal/campaign/temperature_model.hpp"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <set>
#include <string>

namespace sinscal::campaign {

namespace {

/// The campaign in the fit's units: parameter i divided by its scale s_i, t = (T - T0) / h.
struct ScaledCampaign {
  std::vector<Eigen::VectorXd> y;  // per run, p
  std::vector<Eigen::MatrixXd> P;  // per run, p x p
  std::vector<double> t;           // per run
  int parameters = 0;
};

/// The REML fit of one degree in the fit's units.
struct ScaledFit {
  Eigen::VectorXd beta;        // p q
  Eigen::MatrixXd beta_cov;    // p q square
  Eigen::VectorXd d;           // p: repeatability variances
  Eigen::VectorXd d_sigma;     // p: their 1-sigma (0 where d is on the bound 0)
  int iterations = 0;
  bool converged = false;
};

/// Everything of one evaluation at a given D: the GLS solution, Pi y, the score and information.
struct Evaluation {
  double log_likelihood = 0.0;  // REML, up to a constant
  Eigen::VectorXd beta;
  Eigen::MatrixXd beta_cov;
  Eigen::VectorXd score;        // p
  Eigen::MatrixXd information;  // p x p (expected, Fisher)
};

Eigen::VectorXd basis(double t, int degree) {
  Eigen::VectorXd a(degree + 1);
  double power = 1.0;
  for (int k = 0; k <= degree; ++k) {
    a(k) = power;
    power *= t;
  }
  return a;
}

/// Harville (1977) eqs. 4.1-4.4 at D = diag(d): V_j = P_j + D, M = X^T V^-1 X,
/// Pi = V^-1 - V^-1 X M^-1 X^T V^-1; score and Fisher information of the REML log-likelihood
/// -1/2 (log|V| + log|M| + y^T Pi y).
Evaluation evaluate(const ScaledCampaign& c, int degree, const Eigen::VectorXd& d) {
  const int p = c.parameters;
  const int q = degree + 1;
  const int m = static_cast<int>(c.y.size());
  const int n = m * p;
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);  // V^-1, block diagonal
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, p * q);
  Eigen::VectorXd y(n);
  double log_det_V = 0.0;
  for (int j = 0; j < m; ++j) {
    Eigen::MatrixXd V_j = c.P[j];
    V_j.diagonal() += d;
    const Eigen::LLT<Eigen::MatrixXd> llt(V_j);
    if (llt.info() != Eigen::Success) throw CampaignError("a run's covariance plus the repeatability is not positive definite");
    W.block(j * p, j * p, p, p) = llt.solve(Eigen::MatrixXd::Identity(p, p));
    log_det_V += 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
    const Eigen::VectorXd a = basis(c.t[j], degree);
    for (int i = 0; i < p; ++i) X.block(j * p + i, i * q, 1, q) = a.transpose();
    y.segment(j * p, p) = c.y[j];
  }
  const Eigen::MatrixXd WX = W * X;
  const Eigen::MatrixXd M = X.transpose() * WX;
  const Eigen::LLT<Eigen::MatrixXd> M_llt(M);
  if (M_llt.info() != Eigen::Success) throw CampaignError("the temperature model's normal equations are singular");
  Evaluation e;
  e.beta_cov = M_llt.solve(Eigen::MatrixXd::Identity(p * q, p * q));
  e.beta = e.beta_cov * (WX.transpose() * y);
  const Eigen::MatrixXd Pi = W - WX * e.beta_cov * WX.transpose();
  const Eigen::VectorXd Pi_y = Pi * y;
  e.log_likelihood = -0.5 * (log_det_V + 2.0 * M_llt.matrixL().toDenseMatrix().diagonal().array().log().sum() + y.dot(Pi_y));
  // G_i selects the rows of parameter i: tr(Pi G_i) and y^T Pi G_i Pi y are sums over those rows,
  // tr(Pi G_i Pi G_k) the sum of Pi_ab^2 over rows of i and columns of k.
  e.score = Eigen::VectorXd::Zero(p);
  e.information = Eigen::MatrixXd::Zero(p, p);
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < p; ++i) {
      const int a = j * p + i;
      e.score(i) += -0.5 * Pi(a, a) + 0.5 * Pi_y(a) * Pi_y(a);
    }
  }
  for (int ja = 0; ja < m; ++ja) {
    for (int jb = 0; jb < m; ++jb) {
      e.information += 0.5 * Pi.block(ja * p, jb * p, p, p).cwiseAbs2();
    }
  }
  return e;
}

ScaledFit fit_scaled(const ScaledCampaign& c, int degree, const FitOptions& options) {
  const int p = c.parameters;
  const int m = static_cast<int>(c.y.size());
  const int q = degree + 1;
  // Start: the scatter of the D = 0 fit's residuals beyond the runs' mean variance (a moment estimate).
  Eigen::VectorXd d = Eigen::VectorXd::Zero(p);
  {
    const Evaluation start = evaluate(c, degree, d);
    for (int i = 0; i < p; ++i) {
      double sum_square = 0.0;
      double sum_variance = 0.0;
      for (int j = 0; j < m; ++j) {
        const double residual = c.y[j](i) - basis(c.t[j], degree).dot(start.beta.segment(i * q, q));
        sum_square += residual * residual;
        sum_variance += c.P[j](i, i);
      }
      d(i) = std::max(0.1, sum_square / (m - q) - sum_variance / m);
    }
  }
  ScaledFit fit;
  Evaluation e = evaluate(c, degree, d);
  for (fit.iterations = 1; fit.iterations <= options.max_iterations; ++fit.iterations) {
    // The free components: inside the bound, or on it with the likelihood rising inwards.
    std::vector<int> free;
    for (int i = 0; i < p; ++i) {
      if (d(i) > 0.0 || e.score(i) > 0.0) free.push_back(i);
    }
    if (free.empty()) {
      fit.converged = true;
      break;
    }
    const int f = static_cast<int>(free.size());
    Eigen::MatrixXd F(f, f);
    Eigen::VectorXd s(f);
    for (int a = 0; a < f; ++a) {
      s(a) = e.score(free[a]);
      for (int b = 0; b < f; ++b) F(a, b) = e.information(free[a], free[b]);
    }
    const Eigen::VectorXd step = F.ldlt().solve(s);
    // Projected step, halved until the likelihood does not fall.
    double length = 1.0;
    Eigen::VectorXd d_new = d;
    Evaluation e_new;
    while (true) {
      d_new = d;
      for (int a = 0; a < f; ++a) d_new(free[a]) = std::max(0.0, d(free[a]) + length * step(a));
      e_new = evaluate(c, degree, d_new);
      if (e_new.log_likelihood >= e.log_likelihood - 1e-12 * std::abs(e.log_likelihood) || length < 1e-6) break;
      length *= 0.5;
    }
    const double change = (d_new - d).cwiseAbs().maxCoeff();
    d = d_new;
    e = e_new;
    if (change < options.tolerance) {
      fit.converged = true;
      break;
    }
  }
  fit.iterations = std::min(fit.iterations, options.max_iterations);
  fit.beta = e.beta;
  fit.beta_cov = e.beta_cov;
  fit.d = d;
  // cov(d) = F^-1 over the components inside the bound (Harville 1977, sec. 4).
  fit.d_sigma = Eigen::VectorXd::Zero(p);
  std::vector<int> inside;
  for (int i = 0; i < p; ++i) {
    if (d(i) > 0.0) inside.push_back(i);
  }
  if (!inside.empty()) {
    const int f = static_cast<int>(inside.size());
    Eigen::MatrixXd F(f, f);
    for (int a = 0; a < f; ++a) {
      for (int b = 0; b < f; ++b) F(a, b) = e.information(inside[a], inside[b]);
    }
    const Eigen::MatrixXd F_inverse = F.ldlt().solve(Eigen::MatrixXd::Identity(f, f));
    for (int a = 0; a < f; ++a) fit.d_sigma(inside[a]) = std::sqrt(std::max(0.0, F_inverse(a, a)));
  }
  return fit;
}

void validate(const std::vector<CampaignRun>& runs, const FitOptions& options) {
  if (options.degree < 0) throw CampaignError("the degree must be >= 0, got " + std::to_string(options.degree));
  if (!std::isfinite(options.reference_temperature_c)) throw CampaignError("the reference temperature is not finite");
  if (runs.empty()) throw TooFewRunsError("no runs");
  const Eigen::Index p = runs.front().estimate.size();
  if (p == 0) throw CampaignError("run 0 has no parameters");
  for (std::size_t j = 0; j < runs.size(); ++j) {
    const CampaignRun& run = runs[j];
    const std::string which = "run " + std::to_string(j);
    if (run.estimate.size() != p || run.covariance.rows() != p || run.covariance.cols() != p) {
      throw CampaignError(which + ": " + std::to_string(run.estimate.size()) + " parameters and a " +
                          std::to_string(run.covariance.rows()) + "x" + std::to_string(run.covariance.cols()) +
                          " covariance, expected " + std::to_string(p) + " and " + std::to_string(p) + "x" +
                          std::to_string(p) + " as run 0");
    }
    if (!std::isfinite(run.temperature_c) || !run.estimate.allFinite() || !run.covariance.allFinite()) {
      throw CampaignError(which + ": a temperature, estimate or covariance entry is not finite");
    }
    const double asymmetry = (run.covariance - run.covariance.transpose()).cwiseAbs().maxCoeff();
    if (asymmetry > 1e-9 * run.covariance.cwiseAbs().maxCoeff()) throw CampaignError(which + ": the covariance is not symmetric");
    if (Eigen::LLT<Eigen::MatrixXd>(run.covariance).info() != Eigen::Success) {
      throw CampaignError(which + ": the covariance is not positive definite");
    }
  }
}

}  // namespace

Eigen::VectorXd polynomial_basis(double temperature_c, double reference_temperature_c, int degree) {
  return basis(temperature_c - reference_temperature_c, degree);
}

namespace {

// The distinct temperatures of the runs; TooFewRunsError when they cannot fit degree N and a repeatability.
std::set<double> distinct_temperatures(const std::vector<CampaignRun>& runs, int N) {
  const int m = static_cast<int>(runs.size());
  const int q = N + 1;
  std::set<double> temperatures;
  for (const CampaignRun& run : runs) temperatures.insert(run.temperature_c);
  const int distinct = static_cast<int>(temperatures.size());
  if (distinct < q) {
    throw TooFewRunsError("degree " + std::to_string(N) + " needs at least " + std::to_string(q) +
                          " distinct temperatures, the runs have " + std::to_string(distinct));
  }
  if (m < q + 1) {
    throw TooFewRunsError("degree " + std::to_string(N) + " needs at least " + std::to_string(q + 1) +
                          " runs (one more than the coefficients, for the repeatability), got " + std::to_string(m));
  }
  return temperatures;
}

// The runs scaled for the fit: each parameter by its rms own sigma (`scale`), the temperatures by
// their largest distance from T0 (`h`, at least 1 degC).
ScaledCampaign scaled_campaign(const std::vector<CampaignRun>& runs, const FitOptions& options,
                               Eigen::VectorXd& scale, double& h) {
  const int m = static_cast<int>(runs.size());
  const int p = static_cast<int>(runs.front().estimate.size());
  scale = Eigen::VectorXd::Zero(p);
  for (const CampaignRun& run : runs) scale += run.covariance.diagonal();
  scale = (scale / m).cwiseSqrt();
  h = 1.0;
  for (const CampaignRun& run : runs) h = std::max(h, std::abs(run.temperature_c - options.reference_temperature_c));
  ScaledCampaign c;
  c.parameters = p;
  const Eigen::VectorXd inverse_scale = scale.cwiseInverse();
  for (const CampaignRun& run : runs) {
    c.y.push_back(run.estimate.cwiseProduct(inverse_scale));
    c.P.push_back(inverse_scale.asDiagonal() * run.covariance * inverse_scale.asDiagonal());
    c.t.push_back((run.temperature_c - options.reference_temperature_c) / h);
  }
  return c;
}

// Parameter i of the model: coefficients `beta` (callers' units), repeatability, chi-square and the
// degree check against the fit of the next degree (`next`, if made).
ParameterFit parameter_fit(int i, const std::vector<CampaignRun>& runs, const FitOptions& options,
                           const TemperatureModel& model, const Eigen::VectorXd& beta, const ScaledFit& fit,
                           const Eigen::VectorXd& scale, const std::optional<TemperatureModel>& next) {
  const int m = static_cast<int>(runs.size());
  const int N = options.degree;
  const int q = N + 1;
  ParameterFit parameter;
  parameter.coefficients = beta.segment(i * q, q);
  parameter.sigma = model.coefficient_covariance.diagonal().segment(i * q, q).cwiseSqrt();
  parameter.repeatability = scale(i) * std::sqrt(fit.d(i));
  parameter.repeatability_sigma =
      fit.d(i) > 0.0 ? scale(i) * fit.d_sigma(i) / (2.0 * std::sqrt(fit.d(i))) : 0.0;  // d(sqrt d) = dd / (2 sqrt d)
  const double r2 = parameter.repeatability * parameter.repeatability;
  for (const CampaignRun& run : runs) {
    const double residual =
        run.estimate(i) - polynomial_basis(run.temperature_c, options.reference_temperature_c, N).dot(parameter.coefficients);
    parameter.chi_square += residual * residual / (run.covariance(i, i) + r2);
    parameter.chi_square_own_sigma += residual * residual / run.covariance(i, i);
  }
  parameter.degrees_of_freedom = m - q;
  if (N >= 1) parameter.top_z = parameter.coefficients(N) / parameter.sigma(N);
  if (next) {
    const ParameterFit& higher = next->parameters[static_cast<std::size_t>(i)];
    parameter.next_z = higher.coefficients(N + 1) / higher.sigma(N + 1);
  }
  if (parameter.next_z && std::abs(*parameter.next_z) > model.too_low_threshold_z) {
    parameter.degree_check = DegreeCheck::too_low;
  } else if (N >= 1 && std::abs(parameter.top_z) < options.significance_z) {
    parameter.degree_check = DegreeCheck::not_significant;
  }
  return parameter;
}

}  // namespace

TemperatureModel fit_temperature_model(const std::vector<CampaignRun>& runs, const FitOptions& options) {
  validate(runs, options);
  const int m = static_cast<int>(runs.size());
  const int p = static_cast<int>(runs.front().estimate.size());
  const int N = options.degree;
  const int q = N + 1;
  const std::set<double> temperatures = distinct_temperatures(runs, N);
  const int distinct = static_cast<int>(temperatures.size());
  Eigen::VectorXd scale;
  double h = 1.0;
  const ScaledCampaign c = scaled_campaign(runs, options, scale, h);
  const ScaledFit fit = fit_scaled(c, N, options);

  TemperatureModel model;
  model.reference_temperature_c = options.reference_temperature_c;
  model.degree = N;
  model.min_temperature_c = *temperatures.begin();
  model.max_temperature_c = *temperatures.rbegin();
  model.distinct_temperatures = distinct;
  model.iterations = fit.iterations;
  model.converged = fit.converged;
  // Back to the callers' units: c_ik = s_i c'_ik / h^k.
  Eigen::VectorXd unscale(p * q);
  for (int i = 0; i < p; ++i) {
    for (int k = 0; k < q; ++k) unscale(i * q + k) = scale(i) / std::pow(h, k);
  }
  const Eigen::VectorXd beta = fit.beta.cwiseProduct(unscale);
  model.coefficient_covariance = unscale.asDiagonal() * fit.beta_cov * unscale.asDiagonal();

  // The fit of degree N + 1, for the next coefficient's z.
  std::optional<TemperatureModel> next;
  if (options.test_next_degree && distinct >= q + 1 && m >= q + 2) {
    FitOptions next_options = options;
    next_options.degree = N + 1;
    next_options.test_next_degree = false;
    next = fit_temperature_model(runs, next_options);
    if (!(options.false_alarm > 0.0 && options.false_alarm < 1.0)) {
      throw CampaignError("the false-alarm probability must be in (0, 1)");
    }
    const boost::math::students_t t(static_cast<double>(m - (q + 1)));
    model.too_low_threshold_z = boost::math::quantile(t, 1.0 - options.false_alarm / (2.0 * p));
  }
  for (int i = 0; i < p; ++i) model.parameters.push_back(parameter_fit(i, runs, options, model, beta, fit, scale, next));
  return model;
}

Prediction predict(const TemperatureModel& model, double temperature_c) {
  const int p = static_cast<int>(model.parameters.size());
  const int q = model.degree + 1;
  const Eigen::VectorXd a = polynomial_basis(temperature_c, model.reference_temperature_c, model.degree);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(p, p * q);
  Prediction prediction;
  prediction.value.resize(p);
  Eigen::VectorXd repeatability_variance(p);
  for (int i = 0; i < p; ++i) {
    A.block(i, i * q, 1, q) = a.transpose();
    prediction.value(i) = a.dot(model.parameters[static_cast<std::size_t>(i)].coefficients);
    const double r = model.parameters[static_cast<std::size_t>(i)].repeatability;
    repeatability_variance(i) = r * r;
  }
  prediction.covariance = A * model.coefficient_covariance * A.transpose();
  prediction.covariance = 0.5 * (prediction.covariance + prediction.covariance.transpose());
  prediction.turn_on_covariance = prediction.covariance;
  prediction.turn_on_covariance.diagonal() += repeatability_variance;
  return prediction;
}

}  // namespace sinscal::campaign
