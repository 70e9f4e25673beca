#include <catch2/catch.hpp>
#include <cmath>

#include "sinscal/mechanization/turntable.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;

namespace {
using sinscal::units::kDeg;
// Attitudes built from quaternion products and exp: a few ulp of O(1) entries.
constexpr double kRoundOff = 1e-15;
// Central differences of the attitude with h = 1e-5 s: truncation ~h^2 |omega|^3 ~ 1e-12, round-off
// ~eps / h ~ 2e-11.
constexpr double kFdStep = 1e-5;
constexpr double kFdTolerance = 1e-9;
// Profile quantities (ramp times, rates) from a few operations on O(1) numbers, after snapping the
// duration to whole samples (a relative change below 1e-12).
constexpr double kProfileRelative = 1e-12;
// |f| ~ 10 m/s^2 and |omega_ie| ~ 7e-5 rad/s from products of O(1) rotation entries: a few ulp.
constexpr double kGravityRoundOff = 1e-14;   // [m/s^2]
constexpr double kEarthRateRoundOff = 1e-20; // [rad/s]

Geodetic harbin() { return Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0}; }

TurntableSequence base_sequence() {
  TurntableSequence q;
  q.site = harbin();
  q.rate_hz = 100.0;
  return q;
}

Matrix3 rot_x(double a) {
  Matrix3 R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}
Matrix3 rot_z(double a) {
  Matrix3 R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}
}  // namespace

TEST_CASE("a 90 deg body-axis rotation ends exactly at the rotated attitude", "[turntable]") {
  TurntableSequence q = base_sequence();
  q.steps = {TurntableStep::dwell(1.0), TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, 10 * kDeg),
             TurntableStep::dwell(2.0)};
  const TurntableTrajectory trajectory(q);
  REQUIRE(trajectory.segments().size() == 3);
  REQUIRE(trajectory.sample_count() == 100 + 900 + 200);
  CHECK(trajectory.duration() == 12.0);
  const TurntableSegment& rotation = trajectory.segments()[1];
  CHECK(rotation.sample_begin == 100);
  CHECK(rotation.sample_end == 1000);
  Matrix3 expected;
  expected << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // C_n_b = Rx(90 deg): body y -> up
  CHECK((trajectory.at(10.0).C_n_b - expected).cwiseAbs().maxCoeff() < kRoundOff);
  CHECK((trajectory.at(12.0).C_n_b - expected).cwiseAbs().maxCoeff() < kRoundOff);
  CHECK((rotation.q_n_b_end.toRotationMatrix() - expected).cwiseAbs().maxCoeff() < kRoundOff);
  // Half way: 45 deg.
  CHECK((trajectory.at(5.5).C_n_b - rot_x(45 * kDeg)).cwiseAbs().maxCoeff() < kRoundOff);
  // Rates: constant 10 deg/s about body x during the rotation, zero in the dwells.
  CHECK((trajectory.at(3.0).omega_nb_b - Vector3(10 * kDeg, 0, 0)).norm() < kRoundOff);
  CHECK(trajectory.at(0.5).omega_nb_b.norm() == 0.0);
  CHECK(trajectory.at(11.0).omega_nb_b.norm() == 0.0);
  CHECK(trajectory.at(3.0).omega_nb_b_dot.norm() == 0.0);
}

TEST_CASE("a navigation-axis rotation turns the body about the fixed n axis", "[turntable]") {
  TurntableSequence q = base_sequence();
  q.q_n_b0 = Quaternion(Eigen::AngleAxisd(0.3, Vector3(1, 2, 3).normalized()));
  q.steps = {TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, -90 * kDeg, 10 * kDeg)};
  const TurntableTrajectory trajectory(q);
  const Matrix3 C_n_b0 = q.q_n_b0.toRotationMatrix();
  for (const double t : {0.0, 2.5, 4.5, 9.0}) {
    const double theta = -10 * kDeg * t;
    CHECK((trajectory.at(t).C_n_b - rot_z(theta) * C_n_b0).cwiseAbs().maxCoeff() < 4 * kRoundOff);
  }
  // The body rate is the rate about the n axis seen in b: C_n_b omega_nb_b = -10 deg/s e_z.
  const TurntableKinematics k = trajectory.at(3.3);
  CHECK((k.C_n_b * k.omega_nb_b - Vector3(0, 0, -10 * kDeg)).norm() < kRoundOff);
  CHECK(trajectory.segments()[0].axis_n == Vector3::UnitZ());
}

TEST_CASE("omega_nb_b is the rate of the attitude (central differences), trapezoid included", "[turntable]") {
  TurntableSequence q = base_sequence();
  q.q_n_b0 = Quaternion(Eigen::AngleAxisd(1.0, Vector3(0.2, -1, 0.5).normalized()));
  // 90 deg at 7 deg/s with 6.125 deg/s^2 ramps: T = 90/7 + 7/6.125 = 14 s, ramps of 8/7 s that end
  // between samples.
  q.steps = {TurntableStep::rotate(RotationAxis::y, RotationFrame::body, 90 * kDeg, 7 * kDeg, 6.125 * kDeg)};
  const TurntableTrajectory trajectory(q);
  REQUIRE(trajectory.sample_count() == 1400);
  const std::vector<double> kinks = trajectory.breakpoints(0);
  REQUIRE(kinks.size() == 2);
  CHECK(kinks[0] == Approx(8.0 / 7.0).epsilon(kProfileRelative));
  CHECK(kinks[1] == Approx(14.0 - 8.0 / 7.0).epsilon(kProfileRelative));
  CHECK(trajectory.segments()[0].peak_rate == Approx(7 * kDeg).epsilon(kProfileRelative));
  for (const double t : {0.3, 1.0, 5.0, 13.5}) {
    const TurntableKinematics k = trajectory.at(t);
    const Matrix3 C_dot = (trajectory.at(t + kFdStep).C_n_b - trajectory.at(t - kFdStep).C_n_b) / (2 * kFdStep);
    // C_n_b_dot = C_n_b [omega_nb_b x] (Groves 2013 eq. 2.56).
    CHECK((C_dot - k.C_n_b * skew(k.omega_nb_b)).cwiseAbs().maxCoeff() < kFdTolerance);
    const Vector3 omega_dot =
        (trajectory.at(t + kFdStep).omega_nb_b - trajectory.at(t - kFdStep).omega_nb_b) / (2 * kFdStep);
    CHECK((omega_dot - k.omega_nb_b_dot).norm() < kFdTolerance);
  }
  // Rate continuous at the kinks, ramps reach the cruise rate, angle exact at the end.
  CHECK(trajectory.at(kinks[0]).omega_nb_b.y() == Approx(7 * kDeg).epsilon(kProfileRelative));
  CHECK(trajectory.at_segment(0, 14.0).omega_nb_b.norm() < kRoundOff);
  CHECK((trajectory.at(14.0).C_n_b - q.q_n_b0.toRotationMatrix() * exp_so3(Vector3(0, 90 * kDeg, 0)))
            .cwiseAbs()
            .maxCoeff() < 4 * kRoundOff);
}

TEST_CASE("a small angle with ramps becomes a triangle profile", "[turntable]") {
  TurntableSequence q = base_sequence();
  q.steps = {TurntableStep::rotate(RotationAxis::x, RotationFrame::body, -1 * kDeg, 10 * kDeg, 1 * kDeg)};
  const TurntableTrajectory trajectory(q);
  CHECK(trajectory.duration() == 2.0);
  CHECK(trajectory.breakpoints(0).size() == 1);
  CHECK(trajectory.at(1.0).omega_nb_b.x() == Approx(-1 * kDeg).epsilon(kProfileRelative));
  CHECK(trajectory.at(2.0).theta == Approx(-1 * kDeg).epsilon(kRoundOff));
}

TEST_CASE("Earth rate and gravity in the static body frame", "[turntable]") {
  TurntableSequence q = base_sequence();
  q.steps = {TurntableStep::dwell(1.0)};
  const TurntableTrajectory level(q);
  const TurntableKinematics k = level.at(0.5);
  const double g = normal_gravity(q.site.latitude, q.site.height);
  // Level, body = ENU: f = (0, 0, g), omega = (0, Omega cos L, Omega sin L).
  CHECK((k.f_ib_b - Vector3(0, 0, g)).norm() < kGravityRoundOff);
  CHECK((k.omega_ib_b - Vector3(0, wgs84::kEarthRate * std::cos(q.site.latitude),
                                wgs84::kEarthRate * std::sin(q.site.latitude)))
            .norm() < kEarthRateRoundOff);
  q.gravity.surveyed_gravity = 9.8;
  CHECK(TurntableTrajectory(q).at(0.1).f_ib_b.z() == 9.8);
}

TEST_CASE("segments tile the time line and locate samples", "[turntable]") {
  TurntableSequence q = base_sequence();
  q.rate_hz = 200.0;
  q.steps = {TurntableStep::dwell(0.5), TurntableStep::rotate(RotationAxis::z, RotationFrame::body, 180 * kDeg, 90 * kDeg),
             TurntableStep::dwell(0.25)};
  const TurntableTrajectory trajectory(q);
  REQUIRE(trajectory.sample_count() == 100 + 400 + 50);
  CHECK(trajectory.segment_of_sample(1) == 0);
  CHECK(trajectory.segment_of_sample(100) == 0);
  CHECK(trajectory.segment_of_sample(101) == 1);
  CHECK(trajectory.segment_of_sample(500) == 1);
  CHECK(trajectory.segment_of_sample(550) == 2);
  CHECK_THROWS_AS(trajectory.segment_of_sample(0), std::out_of_range);
  CHECK_THROWS_AS(trajectory.segment_of_sample(551), std::out_of_range);
  CHECK(trajectory.segment_index(0.5) == 1);
  CHECK(trajectory.segment_index(0.4999) == 0);
  CHECK(trajectory.segment_index(100.0) == 2);
  for (std::size_t i = 1; i < trajectory.segments().size(); ++i) {
    CHECK(trajectory.segments()[i].t_start == trajectory.segments()[i - 1].t_end);
    CHECK(trajectory.segments()[i].q_n_b_start.coeffs() == trajectory.segments()[i - 1].q_n_b_end.coeffs());
  }
}

TEST_CASE("invalid sequences are rejected with the step named", "[turntable]") {
  const auto message_of = [](const TurntableSequence& q) {
    try {
      TurntableTrajectory trajectory(q);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  TurntableSequence q = base_sequence();
  q.steps = {TurntableStep::dwell(1.0), TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, 7 * kDeg)};
  CHECK_THAT(message_of(q), Catch::Contains("step 1 (rotate)") && Catch::Contains("not a whole number of samples"));
  q.steps = {TurntableStep::dwell(0.005)};
  CHECK_THAT(message_of(q), Catch::Contains("step 0 (dwell)") && Catch::Contains("not a whole number"));
  q.steps = {TurntableStep::dwell(0.0)};
  CHECK_THAT(message_of(q), Catch::Contains("duration must be positive"));
  q.steps = {TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, 0.0)};
  CHECK_THAT(message_of(q), Catch::Contains("rate must be positive"));
  q.steps = {TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, -1.0)};
  CHECK_THAT(message_of(q), Catch::Contains("rate must be positive"));
  q.steps = {TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 0.0, 1.0)};
  CHECK_THAT(message_of(q), Catch::Contains("angle must be non-zero"));
  q.steps = {TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 1.0, 1.0, 0.0)};
  CHECK_THAT(message_of(q), Catch::Contains("accel must be positive"));
  q.steps = {TurntableStep::dwell(std::nan(""))};
  CHECK_THAT(message_of(q), Catch::Contains("positive and finite"));
  q.steps = {};
  CHECK_THAT(message_of(q), Catch::Contains("at least one step"));
  q.steps = {TurntableStep::dwell(1.0)};
  q.site.latitude = 2.0;
  CHECK_THAT(message_of(q), Catch::Contains("latitude"));
  q.site = harbin();
  q.q_n_b0 = Quaternion(1, 0.1, 0, 0);
  CHECK_THAT(message_of(q), Catch::Contains("unit quaternion"));
  q.q_n_b0 = Quaternion::Identity();
  q.rate_hz = 0.0;
  CHECK_THAT(message_of(q), Catch::Contains("rate_hz"));
}

TEST_CASE("whole_samples accepts round-off and rejects fractions", "[turntable]") {
  CHECK(whole_samples(90 * kDeg / (10 * kDeg), 100.0) == std::optional<std::size_t>(900));
  CHECK(whole_samples(0.01, 100.0) == std::optional<std::size_t>(1));
  CHECK_FALSE(whole_samples(0.015, 100.0));
  CHECK_FALSE(whole_samples(0.0, 100.0));
  CHECK_FALSE(whole_samples(std::numeric_limits<double>::infinity(), 100.0));
}
