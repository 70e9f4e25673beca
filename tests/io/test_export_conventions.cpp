// The conversions of mechanization/calibration_conventions.hpp: each tool's own equation, applied
// in its own direction, must reproduce the SPEC model, and converting back must reproduce the SPEC
// compensation map x_meas -> x_b within 1e-12.
#include <Eigen/LU>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "random_triad.hpp"
#include "sinscal/mechanization/calibration_conventions.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using sinscal::test::random_triad;

namespace {

using sinscal::units::kPi;
using sinscal::units::kArcsec;
using sinscal::units::kDegPerHour;
using sinscal::units::kMicroG;

// The requirement for a round trip through another convention: the SPEC compensation map
// (N and the bias) back within 1e-12 (N entries are O(1); the bias relative to its size).
constexpr double kRoundTrip = 1e-12;
// A tool's own equation against the SPEC model for O(1-10) inputs: products of a few O(1) 3x3
// matrices, a handful of ulps of the largest term (~10 rad/s or ~10 m/s^2).
constexpr double kEquationRoundOff = 1e-13;
// Orthonormality and determinant of the factored rotations: Householder QR is backward stable,
// Q^T Q - I is a few ulps.
constexpr double kOrthonormality = 1e-14;

struct Case {
  const char* name;
  ImuParameters parameters;
};

std::vector<Case> cases() {
  std::mt19937_64 rng(20240607);
  std::vector<Case> list;
  list.push_back({"no errors", ImuParameters{}});
  ImuParameters navigation;
  navigation.gyro = random_triad(rng, 0.01 * kDegPerHour, 30e-6, 20 * kArcsec);
  navigation.accelerometer = random_triad(rng, 50 * kMicroG, 30e-6, 20 * kArcsec);
  list.push_back({"navigation grade", navigation});
  for (int k = 0; k < 20; ++k) {
    ImuParameters mems;  // MEMS-sized errors: 1 % scale, 0.5 deg axes, 1 deg/s and 50 mg biases
    mems.gyro = random_triad(rng, 1.0 * kPi / 180.0, 1e-2, 0.5 * kPi / 180.0);
    mems.accelerometer = random_triad(rng, 50e3 * kMicroG, 1e-2, 0.5 * kPi / 180.0);
    list.push_back({"MEMS grade", mems});
  }
  ImuParameters large;  // far outside any real IMU: 20 % scale, 10 deg axes
  large.gyro = random_triad(rng, 0.1, 0.2, 10 * kPi / 180.0);
  large.accelerometer = random_triad(rng, 1.0, 0.2, 10 * kPi / 180.0);
  list.push_back({"large errors", large});
  return list;
}

/// Largest deviation of the compensation maps: N entry-wise, the bias relative to its size.
double map_difference(const TriadErrors& a, const TriadErrors& b) {
  const CompensationMap ma = compensation_map(a);
  const CompensationMap mb = compensation_map(b);
  const double n = (ma.N - mb.N).cwiseAbs().maxCoeff();
  const double scale = std::max(ma.bias.norm(), std::numeric_limits<double>::min());
  const double bias = ma.bias.isZero(0.0) && mb.bias.isZero(0.0) ? 0.0 : (ma.bias - mb.bias).norm() / scale;
  return std::max(n, bias);
}

double imu_map_difference(const ImuParameters& a, const ImuParameters& b) {
  return std::max(map_difference(a.gyro, b.gyro), map_difference(a.accelerometer, b.accelerometer));
}

void check_rotation(const Matrix3& R) {
  CHECK((R.transpose() * R - Matrix3::Identity()).cwiseAbs().maxCoeff() < kOrthonormality);
  CHECK(std::abs(R.determinant() - 1.0) < kOrthonormality);
}

void check_lower(const Matrix3& L) {
  CHECK(L(0, 1) == 0.0);
  CHECK(L(0, 2) == 0.0);
  CHECK(L(1, 2) == 0.0);
  CHECK(L.diagonal().minCoeff() > 0.0);
}

void check_upper(const Matrix3& U) {
  CHECK(U(1, 0) == 0.0);
  CHECK(U(2, 0) == 0.0);
  CHECK(U(2, 1) == 0.0);
  CHECK(U.diagonal().minCoeff() > 0.0);
}

// Test inputs: rates / specific forces of O(1-10) in every direction.
std::vector<Vector3> sample_inputs() {
  return {Vector3(1.0, 0.0, 0.0), Vector3(0.0, -2.0, 0.0), Vector3(0.0, 0.0, 9.8), Vector3(3.0, -4.0, 5.0),
          Vector3(-0.1, 7.0, 0.3)};
}

double scale_of(const Vector3& x) { return std::max(1.0, x.norm()); }

}  // namespace

TEST_CASE("compensation map: N = (I + dC)(I + K)^-1 reproduces compensate() and inverts exactly",
          "[conventions]") {
  for (const Case& c : cases()) {
    INFO(c.name);
    for (const TriadErrors* e : {&c.parameters.gyro, &c.parameters.accelerometer}) {
      const CompensationMap map = compensation_map(*e);
      for (const Vector3& x : sample_inputs()) {
        CHECK((map.N * (x - map.bias) - compensate(*e, x)).norm() < kEquationRoundOff * scale_of(x));
      }
      const TriadErrors back = triad_errors_from_map(map);
      CHECK(back.installation.diagonal().isZero(0.0));
      CHECK(map_difference(*e, back) < kRoundTrip);
    }
  }
}

TEST_CASE("triad_errors_from_map rejects maps that are no SPEC triad", "[conventions]") {
  CompensationMap map;
  map.N(1, 1) = 0.0;
  CHECK_THROWS_AS(triad_errors_from_map(map), std::invalid_argument);
  map.N(1, 1) = -1.0;
  CHECK_THROWS_AS(triad_errors_from_map(map), std::invalid_argument);
  map.N(1, 1) = std::nan("");
  CHECK_THROWS_AS(triad_errors_from_map(map), std::invalid_argument);
}

TEST_CASE("QR and QL with a positive triangular diagonal", "[conventions]") {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    Matrix3 M;
    for (int i = 0; i < 9; ++i) M.data()[i] = n(rng);
    if (M.determinant() < 0.0) M.col(0) = -M.col(0);
    const QrFactors qr = qr_positive(M);
    check_rotation(qr.Q);
    check_upper(qr.R);
    CHECK((qr.Q * qr.R - M).cwiseAbs().maxCoeff() < kEquationRoundOff * M.norm());
    const QlFactors ql = ql_positive(M);
    check_rotation(ql.Q);
    check_lower(ql.L);
    CHECK((ql.Q * ql.L - M).cwiseAbs().maxCoeff() < kEquationRoundOff * M.norm());
  }
  SECTION("a triangular matrix is its own factor (unique factorisation)") {
    Matrix3 U;
    U << 1.1, 0.2, -0.3, 0.0, 0.9, 0.4, 0.0, 0.0, 1.2;
    const QrFactors qr = qr_positive(U);
    CHECK((qr.Q - Matrix3::Identity()).cwiseAbs().maxCoeff() < kOrthonormality);
    CHECK((qr.R - U).cwiseAbs().maxCoeff() < kEquationRoundOff);
    const QlFactors ql = ql_positive(Matrix3(U.transpose()));
    CHECK((ql.Q - Matrix3::Identity()).cwiseAbs().maxCoeff() < kOrthonormality);
    CHECK((ql.L - U.transpose()).cwiseAbs().maxCoeff() < kEquationRoundOff);
  }
  SECTION("no proper rotation for det <= 0") {
    Matrix3 reflection = Matrix3::Identity();
    reflection(2, 2) = -1.0;
    CHECK_THROWS_AS(qr_positive(reflection), std::invalid_argument);
    CHECK_THROWS_AS(ql_positive(reflection), std::invalid_argument);
    CHECK_THROWS_AS(qr_positive(Matrix3::Zero()), std::invalid_argument);
  }
}

TEST_CASE("Kalibr scale-misalignment: its measurement equation is the SPEC model, round trip", "[conventions]") {
  for (const Case& c : cases()) {
    INFO(c.name);
    const KalibrScaleMisalignment k = to_kalibr(c.parameters);
    check_rotation(k.C_i_b);
    check_rotation(k.C_gyro_i);
    check_lower(k.M_accel);
    check_lower(k.M_gyro);
    for (const Vector3& x_b : sample_inputs()) {
      // a_meas = M_accel C_i_b f_b + b_a;  w_meas = M_gyro C_gyro_i C_i_b w_b + b_g (IccSensors.py).
      CHECK((k.M_accel * k.C_i_b * x_b + k.accel_bias - measure(c.parameters.accelerometer, x_b)).norm() <
            kEquationRoundOff * scale_of(x_b));
      CHECK((k.M_gyro * k.C_gyro_i * k.C_i_b * x_b + k.gyro_bias - measure(c.parameters.gyro, x_b)).norm() <
            kEquationRoundOff * scale_of(x_b));
    }
    CHECK(imu_map_difference(c.parameters, from_kalibr(k)) < kRoundTrip);
  }
}

TEST_CASE("OpenVINS kalibr and rpng models: the propagator's correction is the SPEC compensation",
          "[conventions]") {
  for (const OpenVinsModel model : {OpenVinsModel::kalibr, OpenVinsModel::rpng}) {
    for (const Case& c : cases()) {
      INFO(c.name << (model == OpenVinsModel::kalibr ? " (kalibr)" : " (rpng)"));
      const OpenVinsIntrinsics o = to_openvins(c.parameters, model);
      check_rotation(o.C_I_b);
      check_rotation(o.R_IMUtoGYRO);
      check_rotation(o.R_IMUtoACC);
      // OpenVINS reads Tw, Ta and inverts them: Dw = Tw^-1, Da = Ta^-1 (VioManagerOptions.h).
      const Matrix3 Dw = o.Tw.inverse();
      const Matrix3 Da = o.Ta.inverse();
      if (model == OpenVinsModel::kalibr) {
        check_lower(o.Tw);
        check_lower(o.Ta);
        CHECK(o.R_IMUtoACC == Matrix3::Identity());
      } else {
        check_upper(o.Tw);
        check_upper(o.Ta);
        CHECK(o.R_IMUtoGYRO == Matrix3::Identity());
      }
      CHECK(o.Tg.isZero(0.0));
      for (const Vector3& x_m : sample_inputs()) {
        // a_I = R_ACCtoIMU Da (a_m - b_a), w_I = R_GYROtoIMU Dw (w_m - b_g - Tg a_I) (Propagator.cpp).
        const Vector3 a_I = o.R_IMUtoACC.transpose() * Da * (x_m - o.accel_bias);
        const Vector3 w_I = o.R_IMUtoGYRO.transpose() * Dw * (x_m - o.gyro_bias - o.Tg * a_I);
        CHECK((a_I - o.C_I_b * compensate(c.parameters.accelerometer, x_m)).norm() <
              kEquationRoundOff * scale_of(x_m));
        CHECK((w_I - o.C_I_b * compensate(c.parameters.gyro, x_m)).norm() < kEquationRoundOff * scale_of(x_m));
      }
      CHECK(imu_map_difference(c.parameters, from_openvins(o)) < kRoundTrip);
    }
  }
}

TEST_CASE("OpenVINS kalibr model and Kalibr are the same factorisation (Tw = M_gyro, R_IMUtoGYRO = C_gyro_i)",
          "[conventions]") {
  for (const Case& c : cases()) {
    INFO(c.name);
    const KalibrScaleMisalignment k = to_kalibr(c.parameters);
    const OpenVinsIntrinsics o = to_openvins(c.parameters, OpenVinsModel::kalibr);
    CHECK((o.Tw - k.M_gyro).cwiseAbs().maxCoeff() < kEquationRoundOff);
    CHECK((o.Ta - k.M_accel).cwiseAbs().maxCoeff() < kEquationRoundOff);
    CHECK((o.R_IMUtoGYRO - k.C_gyro_i).cwiseAbs().maxCoeff() < kEquationRoundOff);
    CHECK((o.C_I_b - k.C_i_b).cwiseAbs().maxCoeff() < kEquationRoundOff);
  }
}

TEST_CASE("OpenVINS rejects a gravity sensitivity on the way back", "[conventions]") {
  OpenVinsIntrinsics o = to_openvins(ImuParameters{}, OpenVinsModel::kalibr);
  o.Tg(0, 1) = 1e-4;
  CHECK_THROWS_AS(from_openvins(o), std::invalid_argument);
}

TEST_CASE("imu_tk T K (X - B): unit-diagonal T, upper triangular for the accelerometer, round trip",
          "[conventions]") {
  for (const Case& c : cases()) {
    INFO(c.name);
    const ImuTkCalibration t = to_imu_tk(c.parameters);
    check_rotation(t.C_t_b);
    CHECK(t.accelerometer.T.diagonal() == Vector3::Ones());
    CHECK(t.gyro.T.diagonal() == Vector3::Ones());
    CHECK(t.accelerometer.T(1, 0) == 0.0);
    CHECK(t.accelerometer.T(2, 0) == 0.0);
    CHECK(t.accelerometer.T(2, 1) == 0.0);
    CHECK(t.accelerometer.scale.minCoeff() > 0.0);
    CHECK(t.gyro.scale.minCoeff() > 0.0);
    for (const Vector3& X : sample_inputs()) {
      // X' = T K (X - B) (imu_tk calibration.h unbiasNormalize), in imu_tk's frame t.
      const Vector3 a_t = t.accelerometer.T * t.accelerometer.scale.asDiagonal() * (X - t.accelerometer.bias);
      const Vector3 w_t = t.gyro.T * t.gyro.scale.asDiagonal() * (X - t.gyro.bias);
      CHECK((a_t - t.C_t_b * compensate(c.parameters.accelerometer, X)).norm() < kEquationRoundOff * scale_of(X));
      CHECK((w_t - t.C_t_b * compensate(c.parameters.gyro, X)).norm() < kEquationRoundOff * scale_of(X));
    }
    CHECK(imu_map_difference(c.parameters, from_imu_tk(t)) < kRoundTrip);
  }
}

TEST_CASE("PSINS imuclbt wm = Kg wm - eb ts on increments is the SPEC compensation, round trip",
          "[conventions]") {
  constexpr double ts = 0.01;  // [s] a 100 Hz sample
  for (const Case& c : cases()) {
    INFO(c.name);
    const PsinsCalibration p = to_psins(c.parameters);
    for (const Vector3& x : sample_inputs()) {
      const Vector3 increment = x * ts;
      CHECK((p.Kg * increment - p.eb * ts - compensate_increment(c.parameters.gyro, increment, ts)).norm() <
            kEquationRoundOff * scale_of(x) * ts);
      CHECK((p.Ka * increment - p.db * ts - compensate_increment(c.parameters.accelerometer, increment, ts)).norm() <
            kEquationRoundOff * scale_of(x) * ts);
    }
    CHECK(imu_map_difference(c.parameters, from_psins(p)) < kRoundTrip);
  }
}

TEST_CASE("the factored frame rotations are of the size of the installation errors", "[conventions]") {
  // To first order N = I + dC - K and the rotation Q = I + [phi x] of a QL (QR) factorisation must
  // produce the strictly upper (lower) part of N alone, so |phi| is the norm of three dC entries:
  // at most sqrt(3) times the largest (navigation grade, 20 arcsec), plus second-order terms.
  const Case navigation = cases()[1];
  const double largest = std::max(navigation.parameters.gyro.installation.cwiseAbs().maxCoeff(),
                                  navigation.parameters.accelerometer.installation.cwiseAbs().maxCoeff());
  constexpr double kFirstOrderBound = 1.8;  // sqrt(3) = 1.73 and a margin for second order (1e-4 rad)
  const auto angle = [](const Matrix3& R) { return Eigen::AngleAxisd(R).angle(); };
  CHECK(angle(to_kalibr(navigation.parameters).C_i_b) < kFirstOrderBound * largest);
  CHECK(angle(to_openvins(navigation.parameters, OpenVinsModel::rpng).C_I_b) < kFirstOrderBound * largest);
  CHECK(angle(to_imu_tk(navigation.parameters).C_t_b) < kFirstOrderBound * largest);
  CHECK(angle(to_kalibr(ImuParameters{}).C_i_b) == 0.0);
}
