// The multi-position initial estimate against exact simulated hand sessions (hand_session_scenario.hpp).
#include <catch2/catch.hpp>

#include "hand_session_scenario.hpp"
#include "sinscal/filter/multi_position_fit.hpp"
#include "sinscal/filter/vector_sources.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {

// Without noise every residual is zero at the truth: the fit recovers it to the LM's tolerance
// (relative cost change 1e-12) and the gyro Jacobian's finite differences.
constexpr double kExactTolerance = 1e-7;
// The horizontal Earth rate the bias cannot remove (heading unknown) is Omega cos L at most; its
// mean over positions of random heading is smaller, and its effect on the scale factors and angles
// is of the order of that rate times the motion time over the angle turned (1e-4 over 1.5 s, 1 rad).
constexpr double kEarthRateParameterTolerance = 1e-3;

void check_triad(const TriadErrors& estimate, const TriadErrors& truth, double tolerance) {
  for (int i = 0; i < 3; ++i) {
    CHECK(estimate.scale_factor_error(i) == Approx(truth.scale_factor_error(i)).margin(tolerance));
    for (int j = 0; j < 3; ++j) CHECK(estimate.installation(i, j) == Approx(truth.installation(i, j)).margin(tolerance));
  }
}

}  // namespace

TEST_CASE("multi-position fit recovers MEMS errors from a 30 % off nominal exactly without noise", "[multi_position]") {
  const TriadErrors gyro = mems_gyro_truth();
  const TriadErrors accel = mems_accel_truth();
  HandSessionOptions options;
  options.vertical_earth_rate_only = true;
  options.seed = 7;
  const HandSession s = simulate_hand_session(gyro, accel, options);
  VectorImuSource imu(s.samples);
  const MultiPositionData data = collect_multi_position_data(imu, s.rests);
  REQUIRE(data.positions.size() == kHandPositions);
  REQUIRE(data.motions.size() == kHandPositions - 1);
  // a motion: the turn's samples and the next rest's first one (its increment covers the interval before it)
  for (const PositionMotion& m : data.motions) CHECK(m.dtheta.size() == kHandMotionSamples + 1);
  MultiPositionSettings settings;
  settings.gravity = kHandGravity;
  settings.earth_rate_up = wgs84::kEarthRate * std::sin(kHandLatitude);
  const MultiPositionFit fit = fit_multi_position(data, settings, TriadErrors{}, TriadErrors{});
  for (int i = 0; i < 3; ++i) {
    CHECK(fit.accel.bias(i) == Approx(accel.bias(i)).margin(kExactTolerance));
    CHECK(fit.gyro.bias(i) == Approx(gyro.bias(i)).margin(kExactTolerance));
  }
  check_triad(fit.accel, accel, kExactTolerance);
  check_triad(fit.gyro, gyro, kExactTolerance);
  CHECK(fit.accel_rms_norm_error < kExactTolerance);
  CHECK(fit.gyro_rms_angle < kExactTolerance);
}

TEST_CASE("multi-position fit with the whole Earth rate at the rests stays within its bound", "[multi_position]") {
  const TriadErrors gyro = mems_gyro_truth();
  const TriadErrors accel = mems_accel_truth();
  HandSessionOptions options;
  options.seed = 11;
  const HandSession s = simulate_hand_session(gyro, accel, options);
  VectorImuSource imu(s.samples);
  const MultiPositionData data = collect_multi_position_data(imu, s.rests);
  const double horizontal = wgs84::kEarthRate * std::cos(kHandLatitude);
  MultiPositionSettings settings;
  settings.gravity = kHandGravity;
  settings.earth_rate_up = wgs84::kEarthRate * std::sin(kHandLatitude);
  settings.earth_rate_horizontal = horizontal;
  const MultiPositionFit fit = fit_multi_position(data, settings, TriadErrors{}, TriadErrors{});
  for (int i = 0; i < 3; ++i) {
    // the bias estimate is off by the rests' mean horizontal Earth rate (scaled by up to 1.3)
    CHECK(std::abs(fit.gyro.bias(i) - gyro.bias(i)) <= 1.3 * horizontal);
    CHECK(fit.gyro_sigma.bias(i) == horizontal);
    CHECK(fit.accel.bias(i) == Approx(accel.bias(i)).margin(kExactTolerance));
  }
  check_triad(fit.accel, accel, kExactTolerance);
  check_triad(fit.gyro, gyro, kEarthRateParameterTolerance);
}

TEST_CASE("multi-position fit refuses too few positions and a position without samples", "[multi_position]") {
  MultiPositionData data;
  data.positions.resize(kMinStaticPositions - 1, StaticPosition{Vector3::Zero(), Vector3(0, 0, kHandGravity), 1.0});
  data.motions.resize(kMinStaticPositions - 2);
  CHECK_THROWS_WITH(fit_multi_position(data, MultiPositionSettings{}, TriadErrors{}, TriadErrors{}),
                    Catch::Contains("at least 10 static positions"));
  data.positions.resize(kMinStaticPositions, StaticPosition{Vector3::Zero(), Vector3(0, 0, kHandGravity), 1.0});
  data.motions.resize(kMinStaticPositions - 1);
  data.positions[3].duration = 0.0;
  CHECK_THROWS_WITH(fit_multi_position(data, MultiPositionSettings{}, TriadErrors{}, TriadErrors{}),
                    Catch::Contains("holds no sample"));
}
