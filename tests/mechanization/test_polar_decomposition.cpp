#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <stdexcept>

#include "sinscal/mechanization/polar_decomposition.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
// Round-off of O(1) 3x3 products and of a backward-stable SVD of a matrix near I (a few ulps of 1).
constexpr double kRoundOff = 1e-14;
// Near pi the rotation angle comes from atan2 of a small sine: still round-off, a few hundred ulps.
constexpr double kNearPiTolerance = 1e-12;
// The second-order terms of the exact form, -(A S + S A)/2 for eta and -A^2/2 - (A S - S A)/2 for mu
// (A = [eta x], S = S(mu), zero diagonals, entries <= a), have entries at most 3 a^2.
constexpr double kSecondOrderFactor = 4.0;
// Scaling all angles by 10 scales a pure second-order disagreement by 100; the third-order terms
// change that ratio by O(10 a) ~ 0.3 % at a = 10 arcmin, so 5 % is a safe bracket that still
// rejects first-order (ratio 10) or third-order (ratio 1000) behaviour.
constexpr double kQuadraticRatioTolerance = 0.05;
// Third-order remainder of the second-order expansion, for angle entries <= a: the worst of 1e4 random
// samples is 1.3 a^3 (products of three zero-diagonal matrices with coefficients <= 1); 4 a^3 bounds it.
constexpr double kThirdOrderFactor = 4.0;
using sinscal::units::kPi;
constexpr double kArcmin = kPi / (180.0 * 60.0);

Vector3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vector3(n(rng), n(rng), n(rng)).normalized();
}

// A zero-diagonal dC with six independent entries of size ~angle.
Matrix3 random_installation(std::mt19937_64& rng, double angle) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Matrix3 dC = Matrix3::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i != j) dC(i, j) = angle * u(rng);
    }
  }
  return dC;
}

void check_polar_factors(const Matrix3& C, const PolarDecomposition& d) {
  INFO("C =\n" << C);
  CHECK((d.R * d.R.transpose() - Matrix3::Identity()).norm() < kRoundOff);
  CHECK(std::abs(d.R.determinant() - 1.0) < kRoundOff);
  CHECK(d.P == d.P.transpose());
  const Eigen::SelfAdjointEigenSolver<Matrix3> eigen(d.P);
  CHECK(eigen.eigenvalues().minCoeff() > 0.0);
  CHECK((d.R * d.P - C).norm() < kRoundOff * std::max(1.0, C.norm()));
}

double max_abs_difference(const DecompositionAngles& a, const DecompositionAngles& b) {
  return std::max((a.mu - b.mu).lpNorm<Eigen::Infinity>(), (a.eta - b.eta).lpNorm<Eigen::Infinity>());
}
}  // namespace

TEST_CASE("polar factors: R proper orthogonal, P symmetric positive definite, R P = C", "[polar]") {
  std::mt19937_64 rng(11);
  for (const double angle : {0.0, 1e-8, 1e-5, 1e-3, 1e-2, 0.1, 0.5}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Matrix3 C = Matrix3::Identity() + random_installation(rng, angle);
      check_polar_factors(C, polar_decompose(C));
    }
  }
  // Large rotations, up to nearly pi, with a non-orthogonality of a few degrees.
  for (const double eta_size : {1.0, 3.0, kPi - 1e-6}) {
    const Matrix3 C = compose_polar(0.05 * random_unit(rng), eta_size * random_unit(rng));
    check_polar_factors(C, polar_decompose(C));
  }
}

TEST_CASE("the identity decomposes into R = P = I and zero angles, exactly", "[polar]") {
  const PolarDecomposition d = decompose_installation(Matrix3::Zero());
  CHECK(d.R == Matrix3::Identity());
  CHECK(d.P == Matrix3::Identity());
  CHECK(d.exact.mu == Vector3::Zero());
  CHECK(d.exact.eta == Vector3::Zero());
  CHECK(d.first_order.mu == Vector3::Zero());
  CHECK(d.first_order.eta == Vector3::Zero());
}

TEST_CASE("C = I + [eta x] + S(mu): the first-order form returns mu and eta, the exact form agrees "
          "to second order",
          "[polar]") {
  std::mt19937_64 rng(5);
  for (const double angle : {1e-8, 1e-5, 1e-4, 1e-3, 1e-2}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Vector3 mu = angle * random_unit(rng);
      const Vector3 eta = angle * random_unit(rng);
      const Matrix3 dC = first_order_installation(mu, eta);
      CHECK(dC.diagonal() == Vector3::Zero());
      const PolarDecomposition d = decompose_installation(dC);
      INFO("angle " << angle << " mu " << mu.transpose() << " eta " << eta.transpose());
      CHECK((d.first_order.mu - mu).norm() < kRoundOff * angle);
      CHECK((d.first_order.eta - eta).norm() < kRoundOff * angle);
      CHECK(max_abs_difference(d.exact, d.first_order) <
            kSecondOrderFactor * angle * angle + kRoundOff);
    }
  }
}

TEST_CASE("C = exp([eta x]) (I + S(mu)): the exact form returns mu and eta, also near pi", "[polar]") {
  std::mt19937_64 rng(17);
  for (const double angle : {1e-8, 1e-5, 1e-3, 1e-2, 0.1}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Vector3 mu = angle * random_unit(rng);
      const Vector3 eta = angle * random_unit(rng);
      const PolarDecomposition d = polar_decompose(compose_polar(mu, eta));
      INFO("angle " << angle);
      CHECK((d.exact.mu - mu).norm() < kRoundOff);
      CHECK((d.exact.eta - eta).norm() < kRoundOff);
      CHECK(max_abs_difference(d.exact, d.first_order) <
            kSecondOrderFactor * angle * angle + kRoundOff);
    }
  }
  // Rotations far from I: the exact form does not rely on small angles (the first-order one does).
  for (const double eta_size : {1.0, 3.0, kPi - 1e-6}) {
    const Vector3 mu = 0.05 * random_unit(rng);
    const Vector3 eta = eta_size * random_unit(rng);
    const PolarDecomposition d = polar_decompose(compose_polar(mu, eta));
    INFO("eta size " << eta_size);
    CHECK((d.exact.mu - mu).norm() < kRoundOff);
    CHECK((d.exact.eta - eta).norm() < kNearPiTolerance);
  }
}

TEST_CASE("angles of 1e-8 rad: exact and first-order forms agree to round-off", "[polar]") {
  // Absolute round-off of the SVD of a matrix near I (~1e-16) is far above the second-order
  // disagreement (~1e-16 as well) and far below the angles themselves.
  constexpr double kTinyAbsolute = 1e-15;
  const Vector3 mu(1e-8, -2e-8, 0.5e-8);
  const Vector3 eta(-1.5e-8, 0.7e-8, 2e-8);
  const PolarDecomposition d = decompose_installation(first_order_installation(mu, eta));
  CHECK((d.exact.mu - mu).lpNorm<Eigen::Infinity>() < kTinyAbsolute);
  CHECK((d.exact.eta - eta).lpNorm<Eigen::Infinity>() < kTinyAbsolute);
  CHECK(max_abs_difference(d.exact, d.first_order) < kTinyAbsolute);
  CHECK(d.exact.eta.norm() > 1e-8);  // the angles survived: not flushed to zero by the log
}

TEST_CASE("exact - first-order disagreement shrinks quadratically with the angle size", "[polar]") {
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 5; ++trial) {
    const Vector3 mu_direction = random_unit(rng);
    const Vector3 eta_direction = random_unit(rng);
    const auto disagreement = [&](double angle) {
      const PolarDecomposition d =
          decompose_installation(first_order_installation(angle * mu_direction, angle * eta_direction));
      return std::pair<double, double>((d.exact.mu - d.first_order.mu).lpNorm<Eigen::Infinity>(),
                                       (d.exact.eta - d.first_order.eta).lpNorm<Eigen::Infinity>());
    };
    const auto [mu_small, eta_small] = disagreement(1.0 * kArcmin);
    const auto [mu_large, eta_large] = disagreement(10.0 * kArcmin);
    INFO("mu: " << mu_small << " -> " << mu_large << ", eta: " << eta_small << " -> " << eta_large);
    CHECK(std::abs(mu_large / mu_small / 100.0 - 1.0) < kQuadraticRatioTolerance);
    CHECK(std::abs(eta_large / eta_small / 100.0 - 1.0) < kQuadraticRatioTolerance);
  }
}

TEST_CASE("the exact form matches its second-order expansion to third order", "[polar]") {
  // dC = A + S with A = [eta x], S = S(mu): eta_exact = eta - vee(A S + S A)/2 + O(3) and
  // P = I + S - A^2/2 - (A S - S A)/2 + O(3) (expand exp(E) (I + M) = I + A + S to second order).
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const double angle : {1e-4, 1e-3, 1e-2}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Vector3 mu = angle * Vector3(u(rng), u(rng), u(rng));
      const Vector3 eta = angle * Vector3(u(rng), u(rng), u(rng));
      const Matrix3 A = skew(eta);
      const Matrix3 S = symmetric_from_mu(mu);
      const PolarDecomposition d = decompose_installation(A + S);
      const Vector3 eta_second_order = eta - vee(A * S + S * A) * 0.5;
      const Matrix3 P_second_order = Matrix3::Identity() + S - A * A * 0.5 - (A * S - S * A) * 0.5;
      const Vector3 mu_second_order(P_second_order(1, 2), P_second_order(0, 2), P_second_order(0, 1));
      INFO("angle " << angle);
      const double bound = kThirdOrderFactor * angle * angle * angle + kRoundOff * angle;
      CHECK((d.exact.eta - eta_second_order).lpNorm<Eigen::Infinity>() < bound);
      CHECK((d.exact.mu - mu_second_order).lpNorm<Eigen::Infinity>() < bound);
    }
  }
}

TEST_CASE("norms of mu and eta", "[polar]") {
  const DecompositionAngles a = make_decomposition_angles(Vector3(3.0, -4.0, 0.0), Vector3(1.0, -2.0, 2.0));
  CHECK(a.mu_inf == 4.0);
  CHECK(a.mu_l2 == 5.0);
  CHECK(a.eta_inf == 2.0);
  CHECK(a.eta_l2 == 3.0);
  const PolarDecomposition d = decompose_installation(first_order_installation(
      Vector3(1e-3, -3e-3, 2e-3), Vector3(-4e-3, 1e-3, 0.5e-3)));
  for (const DecompositionAngles* form : {&d.exact, &d.first_order}) {
    CHECK(form->mu_inf == form->mu.cwiseAbs().maxCoeff());
    CHECK(form->mu_l2 == form->mu.norm());
    CHECK(form->eta_inf == form->eta.cwiseAbs().maxCoeff());
    CHECK(form->eta_l2 == form->eta.norm());
  }
  CHECK(std::abs(d.first_order.mu_inf - 3e-3) < kRoundOff * 1e-3);
  CHECK(std::abs(d.first_order.eta_inf - 4e-3) < kRoundOff * 1e-3);
}

TEST_CASE("simplified installation models and their residuals", "[polar]") {
  std::mt19937_64 rng(29);
  for (int trial = 0; trial < 20; ++trial) {
    const Matrix3 dC = random_installation(rng, 1e-3);
    const double scale = dC.norm();

    SECTION("full: the model is dC, the residual zero") {
      CHECK(installation_model_matrix(dC, InstallationModel::full) == dC);
      CHECK(installation_residual(dC, InstallationModel::full) == Matrix3::Zero());
    }
    SECTION("misalignment: antisymmetric model, symmetric residual = S(first-order mu)") {
      const Matrix3 model = installation_model_matrix(dC, InstallationModel::misalignment);
      CHECK(model == -model.transpose());
      CHECK(vee(model) == first_order_angles(dC).eta);
      const Matrix3 residual = installation_residual(dC, InstallationModel::misalignment);
      CHECK((residual - residual.transpose()).norm() < kRoundOff * scale);
      CHECK((residual - symmetric_from_mu(first_order_angles(dC).mu)).norm() < kRoundOff * scale);
      CHECK(residual.norm() > 0.0);
    }
    SECTION("lower-triangular: strictly lower model, strictly upper residual") {
      const Matrix3 model = installation_model_matrix(dC, InstallationModel::lower_triangular);
      const Matrix3 residual = installation_residual(dC, InstallationModel::lower_triangular);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          INFO("entry (" << i << ", " << j << ")");
          if (i > j) {
            CHECK(model(i, j) == dC(i, j));
            CHECK(residual(i, j) == 0.0);
          } else if (i < j) {
            CHECK(model(i, j) == 0.0);
            CHECK(residual(i, j) == dC(i, j));
            CHECK(residual(i, j) != 0.0);
          } else {
            CHECK(model(i, j) == 0.0);
            CHECK(residual(i, j) == 0.0);
          }
        }
      }
    }
  }
}

TEST_CASE("matrices without a proper polar decomposition are rejected", "[polar]") {
  const Matrix3 reflection = Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal();
  CHECK_THROWS_AS(polar_decompose(reflection), std::invalid_argument);
  const Matrix3 minus_two = -2.0 * Matrix3::Identity();
  CHECK_THROWS_AS(decompose_installation(minus_two), std::invalid_argument);  // C = -I, det -1
  Matrix3 singular = Matrix3::Identity();
  singular(2, 2) = 0.0;
  CHECK_THROWS_AS(polar_decompose(singular), std::invalid_argument);
  Matrix3 not_finite = Matrix3::Identity();
  not_finite(0, 1) = std::nan("");
  CHECK_THROWS_AS(polar_decompose(not_finite), std::invalid_argument);
}
