// The temperature model of a calibration campaign: m calibrations of one IMU, run j at temperature
// T_j with the parameter estimate x_j (p parameters, one order for every run) and its full
// covariance P_j, fitted as one polynomial of degree N in t = T - T0 per parameter:
//
//   x_j = A_j beta + u_j + e_j,   A_j = I_p (x) [1, t_j, ..., t_j^N],   e_j ~ N(0, P_j),
//   u_j ~ N(0, D), D = diag(r_1^2 .. r_p^2)
//
// beta holds parameter i's coefficients c_i0..c_iN at i (N + 1) + k; u_j is the turn-on draw of run j
// (what the temperature does not explain: the repeatability r_i of parameter i); e_j is run j's
// estimation error, which its covariance describes (correlated across parameters).
//   - D by restricted maximum likelihood (REML, Patterson & Thompson 1971), Fisher scoring with the
//     variance components kept >= 0 (Harville 1977, JASA 72:320, eqs. 4.1-4.4; Searle, Casella &
//     McCulloch, Variance Components (1992), sec. 6.6): with V = blockdiag(P_j + D) and
//     Pi = V^-1 - V^-1 X (X^T V^-1 X)^-1 X^T V^-1 (X the stacked A_j, y the stacked x_j),
//       score_i = -1/2 tr(Pi G_i) + 1/2 y^T Pi G_i Pi y,   F_ik = 1/2 tr(Pi G_i Pi G_k)
//     (G_i selects parameter i in every run); F^-1 at the estimate is the covariance of D.
//   - beta by generalised least squares with V at that D (Aitken; Kariya & Kurata, Generalized Least
//     Squares (2004), ch. 2): beta = (X^T V^-1 X)^-1 X^T V^-1 y, cov(beta) = (X^T V^-1 X)^-1. The
//     repeatability is thereby in the coefficients' sigma; the uncertainty of D itself is not (with few
//     runs the coefficient errors have heavier tails than the normal, a Student-like t).
//   - the degree against the data, per parameter: the residuals' chi-square (with and without the
//     repeatability), the z of the top coefficient c_iN (below significance_z: the degree may be too high
//     for that parameter), and the z of c_i(N+1) in the fit of degree N + 1 when the temperatures allow it
//     (significant: the degree is too low). That test is made at a family-wise false-alarm probability
//     over all p parameters: |z| above the Student t quantile 1 - false_alarm / (2 p) with m - (N + 2)
//     degrees of freedom (Bonferroni; the repeatability is estimated from the same few runs, so z is
//     t-like).
// Parameters are scaled by their typical sigma and t by the half range of the temperatures inside the
// fit (conditioning only; the results are in the callers' units).
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <stdexcept>
#include <vector>

namespace sinscal::campaign {

/// One calibration of the campaign.
struct CampaignRun {
  double temperature_c = 0.0;   // the run's temperature [degC]
  Eigen::VectorXd estimate;     // the p parameter estimates (SI)
  Eigen::MatrixXd covariance;   // their p x p covariance (SI), symmetric positive definite
};

struct FitOptions {
  int degree = 2;                        // polynomial degree N in (T - T0)
  double reference_temperature_c = 25.0; // T0 [degC]
  int max_iterations = 200;              // Fisher scoring iterations at most
  double tolerance = 1e-10;              // convergence: largest change of r_i^2 relative to the scale [-]
  double significance_z = 3.0;           // |top coefficient| / sigma above which it counts [-]
  double false_alarm = 0.05;             // P(some parameter "too low" when the degree suffices) [-]
  bool test_next_degree = true;          // fit degree N + 1 as well (when the temperatures allow it)
};

/// Why a campaign cannot be fitted (what the caller must change: more runs, other temperatures).
class CampaignError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};
/// Fewer runs or distinct temperatures than the degree needs.
class TooFewRunsError : public CampaignError {
 public:
  using CampaignError::CampaignError;
};

/// The degree judged for one parameter.
enum class DegreeCheck {
  adequate,        // the top coefficient is significant and the next one (if tested) is not
  too_low,         // the next coefficient, in the fit of degree N + 1, is significant
  not_significant  // the top coefficient is not significant: a lower degree describes this parameter
};

struct ParameterFit {
  Eigen::VectorXd coefficients;       // c_0..c_N, c_k multiplying (T - T0)^k (units per degC^k)
  Eigen::VectorXd sigma;              // their 1-sigma (estimation errors and repeatability)
  double repeatability = 0.0;         // r: run-to-run 1-sigma beyond each run's own sigma (units)
  double repeatability_sigma = 0.0;   // its 1-sigma from the REML information (units; 0 when r = 0)
  double chi_square = 0.0;            // sum_j res_j^2 / (P_j,ii + r^2) of the fit (marginal)
  double chi_square_own_sigma = 0.0;  // sum_j res_j^2 / P_j,ii: the scatter against the runs' own sigma
  int degrees_of_freedom = 0;         // m - (N + 1)
  double top_z = 0.0;                 // c_N / sigma_N (0 for degree 0)
  std::optional<double> next_z;       // c_(N+1) / sigma_(N+1) of the degree N + 1 fit, if tested
  DegreeCheck degree_check = DegreeCheck::adequate;
};

struct TemperatureModel {
  double reference_temperature_c = 0.0;   // T0 [degC]
  int degree = 0;                         // N
  double min_temperature_c = 0.0;         // the range of the runs' temperatures [degC]
  double max_temperature_c = 0.0;
  int distinct_temperatures = 0;
  std::vector<ParameterFit> parameters;   // in the runs' parameter order
  Eigen::MatrixXd coefficient_covariance; // cov(beta), p (N + 1) square, beta ordered as above
  double too_low_threshold_z = 0.0;       // |next coefficient| / sigma beyond which the degree is too low
  int iterations = 0;                     // Fisher scoring iterations used
  bool converged = false;
};

/// The fit. Throws TooFewRunsError for fewer distinct temperatures than N + 1 or fewer runs than
/// N + 2 (no degree of freedom left for the repeatability), CampaignError for runs of different
/// sizes, a non-finite value, a covariance that is not symmetric positive definite, a negative degree.
TemperatureModel fit_temperature_model(const std::vector<CampaignRun>& runs, const FitOptions& options = {});

/// The model at a temperature: the parameter values and their covariance.
struct Prediction {
  Eigen::VectorXd value;               // sum_k c_ik (T - T0)^k
  Eigen::MatrixXd covariance;          // of the model's value: A cov(beta) A^T
  Eigen::MatrixXd turn_on_covariance;  // of one new turn-on's parameters: A cov(beta) A^T + D
};
Prediction predict(const TemperatureModel& model, double temperature_c);

/// The basis row [1, t, ..., t^N] at t = T - T0.
Eigen::VectorXd polynomial_basis(double temperature_c, double reference_temperature_c, int degree);

}  // namespace sinscal::campaign
