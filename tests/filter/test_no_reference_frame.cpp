// The accelerometer frame of a run without a reference attitude: removing the rotation common to
// both triads (no_reference.hpp, to_accelerometer_frame).
#include <catch2/catch.hpp>

#include <random>

#include "calibration_scenario.hpp"
#include "sinscal/filter/no_reference.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {

// The map is linear and applied as matrix products of entries of 1e-4 rad: round-off.
constexpr double kRoundOff = 1e-18;  // [rad]

ImuParameters random_parameters(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1e-4);
  ImuParameters p;
  for (TriadErrors* t : {&p.gyro, &p.accelerometer}) {
    t->bias = Vector3(n(rng), n(rng), n(rng));
    t->scale_factor_error = Vector3(n(rng), n(rng), n(rng));
    for (const auto& [i, j] : kInstallationEntries) t->installation(i, j) = n(rng);
  }
  return p;
}

ImuParamVector packed(const ImuParameters& p) {
  ImuParamVector v;
  v << pack(p.gyro), pack(p.accelerometer);
  return v;
}

}  // namespace

TEST_CASE("accelerometer frame: Ka lower triangular, independent of a common rotation of both triads",
          "[no_reference]") {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> angle(0.0, 1e-4);
  for (int trial = 0; trial < 20; ++trial) {
    const ImuParameters p = random_parameters(rng);
    const ImuParameters q = to_accelerometer_frame(p);
    // The accelerometer's entries above the diagonal vanish; those below and every bias and scale
    // factor keep their difference to the gyro's (a rotation of b changes both installations alike).
    CHECK(std::abs(q.accelerometer.installation(0, 1)) <= kRoundOff);
    CHECK(std::abs(q.accelerometer.installation(0, 2)) <= kRoundOff);
    CHECK(std::abs(q.accelerometer.installation(1, 2)) <= kRoundOff);
    CHECK((q.gyro.installation - q.accelerometer.installation - (p.gyro.installation - p.accelerometer.installation))
              .cwiseAbs()
              .maxCoeff() <= kRoundOff);
    CHECK(q.gyro.bias == p.gyro.bias);
    CHECK(q.accelerometer.scale_factor_error == p.accelerometer.scale_factor_error);
    // A common rotation delta of the body frame, dC -> dC + [delta x] for both triads, is removed.
    const Vector3 delta(angle(rng), angle(rng), angle(rng));
    ImuParameters turned = p;
    turned.gyro.installation += skew(delta);
    turned.accelerometer.installation += skew(delta);
    CHECK((packed(to_accelerometer_frame(turned)) - packed(q)).cwiseAbs().maxCoeff() <= kRoundOff);
    // The map as a matrix gives the same.
    CHECK((accelerometer_frame_map() * packed(p) - packed(q)).cwiseAbs().maxCoeff() <= kRoundOff);
  }
  // A lower-triangular accelerometer (PSINS's model) is already in its frame.
  std::mt19937_64 rng2(3);
  ImuParameters lower = random_parameters(rng2);
  lower.accelerometer.installation.triangularView<Eigen::StrictlyUpper>().setZero();
  CHECK(packed(to_accelerometer_frame(lower)) == packed(lower));
  CHECK(accelerometer_frame_rotation(lower.accelerometer.installation) == Vector3::Zero());
}

TEST_CASE("accelerometer frame: the covariance T P T^T agrees with the spread of transformed samples",
          "[no_reference]") {
  // Monte Carlo: samples p ~ N(0, P) with a full P; the sample covariance of T p converges to T P T^T.
  constexpr int kSamples = 20000;
  // The sample covariance's entries have a relative standard error of about sqrt(2 / N) = 1 % of the
  // diagonal; 5 % is 5 of them.
  constexpr double kMonteCarloTolerance = 0.05;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  ImuParamMatrix A;
  for (int i = 0; i < A.rows(); ++i)
    for (int j = 0; j < A.cols(); ++j) A(i, j) = 1e-5 * n(rng);
  const ImuParamMatrix P = A * A.transpose();
  const ImuParamMatrix T = accelerometer_frame_map();
  const ImuParamMatrix P_frame = T * P * T.transpose();
  ImuParamMatrix sum = ImuParamMatrix::Zero();
  for (int s = 0; s < kSamples; ++s) {
    ImuParamVector w;
    for (int i = 0; i < w.size(); ++i) w(i) = n(rng);
    const ImuParamVector p = A * w;
    ImuParameters params;
    params.gyro = unpack(p.head<TriadParam::size>());
    params.accelerometer = unpack(p.tail<TriadParam::size>());
    const ImuParamVector q = packed(to_accelerometer_frame(params));
    sum += q * q.transpose();
  }
  const ImuParamMatrix sample = sum / kSamples;
  const double scale = P_frame.diagonal().maxCoeff();
  CHECK((sample - P_frame).cwiseAbs().maxCoeff() <= kMonteCarloTolerance * scale);
  // The accelerometer's upper entries have no variance left.
  for (const auto& [i, j] : kInstallationEntries) {
    if (i >= j) continue;
    int index = TriadParam::size + TriadParam::installation;
    for (std::size_t e = 0; e < kInstallationEntries.size(); ++e) {
      if (kInstallationEntries[e] == std::make_pair(i, j)) index += static_cast<int>(e);
    }
    CHECK(P_frame(index, index) == 0.0);
  }
}

TEST_CASE("accelerometer frame of a result: the parameter covariance through the layout, sigma from T P T^T",
          "[no_reference]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const InstallationModel model : {InstallationModel::full, InstallationModel::gyro_full_accel_lower}) {
    CalibrationResult result;
    result.layout = StateLayout(model);
    const int size = result.layout.size();
    Eigen::MatrixXd A(size, size);
    for (int i = 0; i < size; ++i)
      for (int j = 0; j < size; ++j) A(i, j) = 1e-5 * n(rng);
    result.covariance = A * A.transpose();
    result.estimate = random_parameters(rng);
    const ImuParameters truth = random_parameters(rng);
    const ImuParamMatrix P = parameter_covariance(result);
    // Entry by entry: the covariance of SPEC parameters a and b is that of their states (each
    // parameter is one state in these layouts), zero for an entry not estimated.
    const auto state_of = [&](int parameter) -> int {
      const TriadStateBlock& block = parameter < TriadParam::size ? result.layout.gyro() : result.layout.accelerometer();
      const int p = parameter % TriadParam::size;
      for (int c = 0; c < block.size; ++c) {
        if (block.J_param_state(p, c) == 1.0) return block.offset + c;
      }
      return -1;
    };
    for (int a = 0; a < 2 * TriadParam::size; ++a) {
      for (int b = 0; b < 2 * TriadParam::size; ++b) {
        const int sa = state_of(a);
        const int sb = state_of(b);
        CHECK(P(a, b) == ((sa < 0 || sb < 0) ? 0.0 : result.covariance(sa, sb)));
      }
    }
    const AccelerometerFrameComparison frame = in_accelerometer_frame(result, truth);
    const ImuParamMatrix T = accelerometer_frame_map();
    const ImuParamVector sigma = (T * P * T.transpose()).diagonal().cwiseSqrt();
    CHECK((packed(frame.sigma) - sigma).cwiseAbs().maxCoeff() <= 1e-12 * sigma.maxCoeff());
    REQUIRE(frame.truth.has_value());
    CHECK(packed(*frame.truth) == packed(to_accelerometer_frame(truth)));
    CHECK(packed(frame.estimate) == packed(to_accelerometer_frame(result.estimate)));
  }
}
