// simulator/hand_session.hpp: the generated hand session is a valid program (whole samples, rests and
// angles in their ranges), the same for the same seed, different for another.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "sinscal/mechanization/turntable.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/hand_session.hpp"

using namespace sinscal;
using sinscal::units::kDeg;

namespace {
constexpr double kRateHz = 100.0;
// Durations are sums of whole samples: round-off of a few additions of 0.01.
constexpr double kSampleRoundOff = 1e-9;
}  // namespace

TEST_CASE("hand session: rests, hand-speed turns, whole samples, reproducible from its seed", "[simulator][hand]") {
  HandSessionSpec spec;
  spec.positions = 37;
  const std::vector<TurntableStep> steps = hand_session_steps(spec, kRateHz);
  std::size_t rests = 0;
  std::size_t turns = 0;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const TurntableStep& s = steps[i];
    const double duration = s.kind == TurntableStep::Kind::dwell ? s.duration : rotation_duration(s);
    CHECK(std::abs(duration * kRateHz - std::round(duration * kRateHz)) < kSampleRoundOff * kRateHz);
    if (s.kind == TurntableStep::Kind::dwell) {
      if (rests > 0) {
        CHECK(s.duration >= spec.rest_min - 0.5 / kRateHz);
        CHECK(s.duration <= spec.rest_max + 0.5 / kRateHz);
      }
      ++rests;
    } else {
      ++turns;
      CHECK(std::abs(s.angle) >= 20.0 * kDeg);
      CHECK(std::abs(s.angle) <= 120.0 * kDeg);
      REQUIRE(s.accel);
      // Ramp time rate / accel on the grid and within the spec.
      const double ramp = s.rate / *s.accel;
      CHECK(ramp >= spec.ramp_min - 0.5 / kRateHz);
      CHECK(ramp <= spec.ramp_max + 0.5 / kRateHz);
      // The cruise rate is the drawn one adjusted to whole samples: within a factor 2 of the range.
      CHECK(s.rate >= 0.5 * spec.rate_min);
      CHECK(s.rate <= 2.0 * spec.rate_max);
    }
  }
  CHECK(rests == spec.positions + 1);
  CHECK(turns >= spec.positions);
  CHECK(turns <= 2 * spec.positions);
  // A valid program for the trajectory (every step checked there too).
  TurntableSequence q;
  q.site = Geodetic{45.0 * kDeg, 11.0 * kDeg, 10.0};
  q.rate_hz = kRateHz;
  q.steps = steps;
  CHECK_NOTHROW(TurntableTrajectory(q));

  const std::vector<TurntableStep> again = hand_session_steps(spec, kRateHz);
  REQUIRE(again.size() == steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    CHECK(again[i].duration == steps[i].duration);
    CHECK(again[i].angle == steps[i].angle);
  }
  HandSessionSpec other = spec;
  other.seed = 2;
  const std::vector<TurntableStep> different = hand_session_steps(other, kRateHz);
  CHECK((different.size() != steps.size() || different[1].angle != steps[1].angle));

  HandSessionSpec bad = spec;
  bad.rest_max = 1.0;  // below rest_min
  CHECK_THROWS_AS(hand_session_steps(bad, kRateHz), std::invalid_argument);
}
