// The campaign fit against campaigns drawn from its own model (Monte Carlo: coefficient z, the
// repeatability's mean), a brute-force REML maximisation (one parameter), exact data, the degree checks
// and the input errors.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "sinscal/campaign/temperature_model.hpp"

using sinscal::campaign::CampaignError;
using sinscal::campaign::CampaignRun;
using sinscal::campaign::DegreeCheck;
using sinscal::campaign::fit_temperature_model;
using sinscal::campaign::FitOptions;
using sinscal::campaign::predict;
using sinscal::campaign::TemperatureModel;
using sinscal::campaign::TooFewRunsError;

namespace {

// The campaign: -20 to 60 degC, four runs at 25 degC.
const std::vector<double> kTemperatures = {-20.0, -10.0, 0.0, 10.0, 25.0, 25.0, 25.0, 25.0, 40.0, 50.0, 60.0};

struct Truth {
  Eigen::MatrixXd coefficients;  // p x (N + 1)
  Eigen::VectorXd repeatability; // p
};

/// A random positive-definite covariance with correlations, parameter i's sigma about sigma(i).
Eigen::MatrixXd random_covariance(const Eigen::VectorXd& sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  const Eigen::Index p = sigma.size();
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(p, p);
  for (Eigen::Index i = 0; i < p; ++i) {
    for (Eigen::Index k = 0; k <= i; ++k) L(i, k) = (i == k ? 1.0 : 0.4) * normal(rng);
    L(i, i) = std::abs(L(i, i)) + 0.5;
  }
  const Eigen::MatrixXd C = L * L.transpose();
  const Eigen::VectorXd d = C.diagonal().cwiseSqrt().cwiseInverse();
  return sigma.asDiagonal() * (d.asDiagonal() * C * d.asDiagonal()) * sigma.asDiagonal();
}

std::vector<CampaignRun> draw_campaign(const Truth& truth, const Eigen::VectorXd& sigma, double T0,
                                       std::mt19937_64& rng, const std::vector<double>& temperatures = kTemperatures) {
  std::normal_distribution<double> normal;
  const Eigen::Index p = sigma.size();
  std::vector<CampaignRun> runs;
  for (const double T : temperatures) {
    CampaignRun run;
    run.temperature_c = T;
    run.covariance = random_covariance(sigma, rng);
    const Eigen::MatrixXd L = run.covariance.llt().matrixL();
    Eigen::VectorXd e(p), u(p);
    for (Eigen::Index i = 0; i < p; ++i) e(i) = normal(rng);
    for (Eigen::Index i = 0; i < p; ++i) u(i) = truth.repeatability(i) * normal(rng);
    const Eigen::VectorXd a = sinscal::campaign::polynomial_basis(T, T0, static_cast<int>(truth.coefficients.cols()) - 1);
    run.estimate = truth.coefficients * a + u + L * e;
    runs.push_back(run);
  }
  return runs;
}

/// Parameters of very different sizes (a gyro bias, a scale factor, an accelerometer bias).
Truth three_parameter_truth() {
  Truth truth;
  truth.coefficients.resize(3, 3);
  truth.coefficients << 1e-7, 2e-9, 3e-11,  //
      30e-6, -0.5e-6, 0.02e-6,              //
      5e-4, 1e-5, -2e-7;
  truth.repeatability = Eigen::Vector3d(2e-8, 5e-6, 0.0);
  return truth;
}
const Eigen::Vector3d kSigma(1e-8, 2e-6, 5e-5);

}  // namespace

TEST_CASE("temperature model: coefficients consistent with their sigma, repeatability unbiased (Monte Carlo)", "[campaign]") {
  // 400 campaigns of 11 runs: z^2 of a coefficient has mean 1 up to the repeatability's own uncertainty
  // (8 degrees of freedom: a t-like tail, E z^2 ~ 8/6 at worst); the REML variance is unbiased up to its
  // clamp at 0 (a parameter without repeatability).
  constexpr int kCampaigns = 400;
  constexpr double kMaxMeanZ2 = 1.4;         // t with 8 dof: 8/6 = 1.33, plus the Monte Carlo spread
  constexpr double kMinMeanZ2 = 0.8;         // the sigma must not be inflated either
  constexpr double kVarianceBias = 0.12;     // mean r^2 / r_true^2 within 12 % (its spread over 400: ~4 %)
  const Truth truth = three_parameter_truth();
  std::mt19937_64 rng(31);
  double sum_z2 = 0.0;
  int count = 0;
  Eigen::Vector2d sum_variance_ratio = Eigen::Vector2d::Zero();
  for (int n = 0; n < kCampaigns; ++n) {
    const TemperatureModel model = fit_temperature_model(draw_campaign(truth, kSigma, 25.0, rng));
    REQUIRE(model.converged);
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) {
        const double z = (model.parameters[i].coefficients(k) - truth.coefficients(i, k)) / model.parameters[i].sigma(k);
        sum_z2 += z * z;
        ++count;
      }
    }
    for (int i = 0; i < 2; ++i) {
      sum_variance_ratio(i) += std::pow(model.parameters[i].repeatability / truth.repeatability(i), 2);
    }
  }
  const double mean_z2 = sum_z2 / count;
  CHECK(mean_z2 < kMaxMeanZ2);
  CHECK(mean_z2 > kMinMeanZ2);
  for (int i = 0; i < 2; ++i) CHECK(std::abs(sum_variance_ratio(i) / kCampaigns - 1.0) < kVarianceBias);
}

TEST_CASE("temperature model: one parameter, the REML maximum agrees with a brute-force search", "[campaign]") {
  // Scalar REML log-likelihood written out directly (Patterson & Thompson 1971):
  //   -1/2 [sum log v_j + log det(X^T W X) + sum w_j res_j^2],  v_j = P_j + d, w_j = 1 / v_j,
  // maximised by golden-section search over d.
  constexpr double kAgreement = 1e-4;  // relative, on r (the search stops at 1e-9 of the bracket)
  Truth truth;
  truth.coefficients.resize(1, 3);
  truth.coefficients << 2.0, 0.1, -0.003;
  truth.repeatability = Eigen::VectorXd::Constant(1, 1.5);
  std::mt19937_64 rng(7);
  const std::vector<CampaignRun> runs = draw_campaign(truth, Eigen::VectorXd::Constant(1, 0.7), 25.0, rng);
  const TemperatureModel model = fit_temperature_model(runs);
  const auto reml = [&runs](double d) {
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    double log_v = 0.0;
    for (const CampaignRun& run : runs) {
      const double v = run.covariance(0, 0) + d;
      const Eigen::Vector3d a = sinscal::campaign::polynomial_basis(run.temperature_c, 25.0, 2);
      M += a * a.transpose() / v;
      b += a * run.estimate(0) / v;
      log_v += std::log(v);
    }
    const Eigen::Vector3d c = M.ldlt().solve(b);
    double weighted = 0.0;
    for (const CampaignRun& run : runs) {
      const double res = run.estimate(0) - sinscal::campaign::polynomial_basis(run.temperature_c, 25.0, 2).dot(c);
      weighted += res * res / (run.covariance(0, 0) + d);
    }
    return -0.5 * (log_v + std::log(M.determinant()) + weighted);
  };
  double lo = 0.0, hi = 100.0;
  const double golden = (std::sqrt(5.0) - 1.0) / 2.0;
  while (hi - lo > 1e-9 * 100.0) {
    const double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo);
    if (reml(x1) > reml(x2)) hi = x2; else lo = x1;
  }
  CHECK(model.parameters[0].repeatability == Approx(std::sqrt(0.5 * (lo + hi))).epsilon(kAgreement));
}

TEST_CASE("temperature model: exact data give the polynomial exactly and no repeatability", "[campaign]") {
  constexpr double kRoundOff = 1e-9;  // relative, on coefficients of a well-conditioned fit
  const Truth truth = three_parameter_truth();
  std::mt19937_64 rng(3);
  std::vector<CampaignRun> runs = draw_campaign(truth, kSigma, 25.0, rng);
  for (CampaignRun& run : runs) {
    run.estimate = truth.coefficients * sinscal::campaign::polynomial_basis(run.temperature_c, 25.0, 2);
  }
  const TemperatureModel model = fit_temperature_model(runs);
  for (int i = 0; i < 3; ++i) {
    CHECK(model.parameters[i].repeatability == 0.0);
    for (int k = 0; k < 3; ++k) {
      CHECK(std::abs(model.parameters[i].coefficients(k) - truth.coefficients(i, k)) <=
            kRoundOff * std::abs(truth.coefficients(i, k)));
    }
  }
  CHECK(model.min_temperature_c == -20.0);
  CHECK(model.max_temperature_c == 60.0);
  CHECK(model.distinct_temperatures == 8);
  // The prediction at 25 degC is c_0; a new turn-on adds the repeatability (zero here) to the variance.
  const sinscal::campaign::Prediction at_t0 = predict(model, 25.0);
  for (int i = 0; i < 3; ++i) {
    CHECK(at_t0.value(i) == Approx(truth.coefficients(i, 0)).epsilon(kRoundOff));
    CHECK(at_t0.covariance(i, i) == Approx(std::pow(model.parameters[i].sigma(0), 2)).epsilon(kRoundOff));
  }
}

TEST_CASE("temperature model: the degree checked against the data", "[campaign]") {
  std::mt19937_64 rng(11);
  const Eigen::VectorXd sigma = Eigen::VectorXd::Constant(2, 1.0);
  SECTION("a cubic temperature dependence fitted with degree 2 is too low, degree 3 adequate") {
    Truth truth;
    truth.coefficients.resize(2, 4);
    // Parameter 0: a cubic term of 5e-4 per degC^3 (60 units at 60 degC, against sigma 1); parameter 1 linear.
    truth.coefficients << 0.0, 1.0, 0.01, 5e-4,  //
        0.0, 1.0, 0.0, 0.0;
    truth.repeatability = Eigen::VectorXd::Constant(2, 0.5);
    const std::vector<CampaignRun> runs = draw_campaign(truth, sigma, 25.0, rng);
    FitOptions options;
    options.degree = 2;
    const TemperatureModel quadratic = fit_temperature_model(runs, options);
    CHECK(quadratic.parameters[0].degree_check == DegreeCheck::too_low);
    CHECK(quadratic.parameters[1].degree_check == DegreeCheck::not_significant);
    // The unmodelled cubic shows as scatter far beyond the runs' own sigma.
    CHECK(quadratic.parameters[0].chi_square_own_sigma > 10.0 * quadratic.parameters[0].degrees_of_freedom);
    options.degree = 3;
    const TemperatureModel cubic = fit_temperature_model(runs, options);
    CHECK(cubic.parameters[0].degree_check == DegreeCheck::adequate);
    CHECK(std::abs(cubic.parameters[0].coefficients(3) - 5e-4) < 4.0 * cubic.parameters[0].sigma(3));
  }
  SECTION("a linear dependence fitted with degree 1 is adequate") {
    Truth truth;
    truth.coefficients.resize(2, 2);
    truth.coefficients << 3.0, 0.5,  //
        -1.0, 0.2;
    truth.repeatability = Eigen::VectorXd::Constant(2, 0.5);
    FitOptions options;
    options.degree = 1;
    const TemperatureModel linear = fit_temperature_model(draw_campaign(truth, sigma, 25.0, rng), options);
    for (const auto& parameter : linear.parameters) {
      CHECK(parameter.degree_check == DegreeCheck::adequate);
      REQUIRE(parameter.next_z.has_value());
    }
  }
}

TEST_CASE("temperature model: too few runs and bad runs are refused", "[campaign]") {
  const Truth truth = three_parameter_truth();
  std::mt19937_64 rng(5);
  SECTION("fewer distinct temperatures than coefficients") {
    const std::vector<CampaignRun> runs = draw_campaign(truth, kSigma, 25.0, rng, {25.0, 25.0, 40.0, 40.0, 40.0});
    CHECK_THROWS_AS(fit_temperature_model(runs), TooFewRunsError);
    CHECK_THROWS_WITH(fit_temperature_model(runs), Catch::Contains("needs at least 3 distinct temperatures, the runs have 2"));
  }
  SECTION("no run left for the repeatability") {
    const std::vector<CampaignRun> runs = draw_campaign(truth, kSigma, 25.0, rng, {0.0, 25.0, 40.0});
    CHECK_THROWS_WITH(fit_temperature_model(runs), Catch::Contains("needs at least 4 runs"));
  }
  SECTION("runs of different sizes, a covariance that is not positive definite, a NaN") {
    std::vector<CampaignRun> runs = draw_campaign(truth, kSigma, 25.0, rng);
    std::vector<CampaignRun> shorter = runs;
    shorter[4].estimate = shorter[4].estimate.head(2).eval();
    CHECK_THROWS_WITH(fit_temperature_model(shorter), Catch::Contains("run 4: 2 parameters"));
    std::vector<CampaignRun> singular = runs;
    singular[2].covariance.row(1).setZero();
    singular[2].covariance.col(1).setZero();
    CHECK_THROWS_WITH(fit_temperature_model(singular), Catch::Contains("run 2: the covariance is not positive definite"));
    std::vector<CampaignRun> nan = runs;
    nan[0].estimate(0) = std::nan("");
    CHECK_THROWS_AS(fit_temperature_model(nan), CampaignError);
    FitOptions negative;
    negative.degree = -1;
    CHECK_THROWS_AS(fit_temperature_model(runs, negative), CampaignError);
  }
}
