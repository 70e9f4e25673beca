// PSINS's frame of `export --format psins` (to_psins_frame): the accelerometer triad defines it, so
// Ka is lower triangular and a rotation common to both triads, which no run without a reference
// determines, changes nothing; to first order it is the accelerometer frame of the printed table
// (filter/no_reference.hpp, to_accelerometer_frame) written in PSINS's matrices.
#include <catch2/catch.hpp>

#include <random>

#include "sinscal/filter/no_reference.hpp"
#include "sinscal/interop/export_formats.hpp"
#include "sinscal/mechanization/so3.hpp"

using namespace sinscal;
using namespace sinscal::io;
using namespace sinscal::interop;

namespace {

constexpr double kEntrySigma = 1e-4;  // [-], [rad]: 20 arcsec, 100 ppm, a navigation-grade IMU
// QR and the matrix products on entries near 1: round-off.
constexpr double kRoundOff = 1e-14;
// The accelerometer frame is first order in the entries: the two frames differ at second order,
// a few times kEntrySigma^2 (1e-8).
constexpr double kSecondOrder = 2e-7;

ImuParameters random_parameters(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, kEntrySigma);
  ImuParameters p;
  for (TriadErrors* t : {&p.gyro, &p.accelerometer}) {
    t->bias = Vector3(n(rng), n(rng), n(rng));
    t->scale_factor_error = Vector3(n(rng), n(rng), n(rng));
    t->installation << 0, n(rng), n(rng), n(rng), 0, n(rng), n(rng), n(rng), 0;
  }
  return p;
}

ImuParameters turned(const ImuParameters& p, const Matrix3& C) {
  const auto turn = [&](const TriadErrors& e) {
    CompensationMap map = compensation_map(e);
    map.N = C * map.N;
    return triad_errors_from_map(map);
  };
  return {turn(p.gyro), turn(p.accelerometer)};
}

double difference(const PsinsCalibration& a, const PsinsCalibration& b) {
  return std::max({(a.Kg - b.Kg).cwiseAbs().maxCoeff(), (a.Ka - b.Ka).cwiseAbs().maxCoeff(),
                   (a.eb - b.eb).cwiseAbs().maxCoeff(), (a.db - b.db).cwiseAbs().maxCoeff()});
}

}  // namespace

TEST_CASE("PSINS frame: Ka lower triangular, a rotation of Ka, independent of a common rotation of both triads",
          "[export][psins]") {
  std::mt19937_64 rng(29);
  std::normal_distribution<double> angle(0.0, 10.0 * kEntrySigma);
  for (int trial = 0; trial < 20; ++trial) {
    const ImuParameters p = random_parameters(rng);
    const PsinsFrameCalibration frame = to_psins_frame(p, {});
    const PsinsCalibration body = to_psins(p);
    CHECK((frame.C_p_b * frame.C_p_b.transpose() - Matrix3::Identity()).cwiseAbs().maxCoeff() < kRoundOff);
    CHECK(frame.C_p_b.determinant() > 0.0);
    CHECK((frame.C_p_b.transpose() * frame.calibration.Ka - body.Ka).cwiseAbs().maxCoeff() < kRoundOff);
    CHECK(frame.calibration.Ka.diagonal().minCoeff() > 0.0);
    // The gyro relative to the accelerometer is unchanged: Ka^-1 Kg.
    CHECK((frame.calibration.Ka.lu().solve(frame.calibration.Kg) - body.Ka.lu().solve(body.Kg)).cwiseAbs().maxCoeff() <
          kRoundOff);
    // A common rotation of the body frame (both maps C N) gives the same PSINS calibration.
    const Matrix3 C = exp_so3(Vector3(angle(rng), angle(rng), angle(rng)));
    CHECK(difference(to_psins_frame(turned(p, C), {}).calibration, frame.calibration) < kRoundOff);
  }
}

TEST_CASE("PSINS frame: the truth rotated into the accelerometer frame gives the same numbers to second order",
          "[export][psins]") {
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 20; ++trial) {
    const ImuParameters truth = random_parameters(rng);
    const PsinsCalibration first_order = to_psins(to_accelerometer_frame(truth));
    CHECK(difference(to_psins_frame(truth, {}).calibration, first_order) < kSecondOrder);
  }
}
