#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <limits>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using namespace sinscal::io;

namespace {
using sinscal::units::kDeg;
// Axes of a shipped sequence are horizontal/vertical up to the round-off of rotation products.
constexpr double kAxisRoundOff = 1e-12;

const char* const kValid = R"({
  "site": {"latitude_deg": 45.75, "longitude_deg": 126.63, "height_m": 150.0, "gravity_mps2": null},
  "rate_hz": 100,
  "initial_attitude": {"q_n_b": [1, 0, 0, 0]},
  "steps": [ {"dwell_s": 300},
             {"rotate": {"axis": "x", "frame": "body", "angle_deg": 90, "rate_dps": 10}},
             {"rotate": {"axis": "z", "frame": "navigation", "angle_deg": -90, "rate_dps": 10, "accel_dps2": 10}},
             {"dwell_s": 100} ] })";

// The error message for the valid document with `path` (a JSON pointer) replaced by `value`.
std::string error_with(const std::string& pointer, const nlohmann::json& value, bool remove = false) {
  nlohmann::json doc = nlohmann::json::parse(kValid);
  if (remove) {
    const nlohmann::json::json_pointer p(pointer);
    doc[p.parent_pointer()].erase(p.back());
  } else {
    doc[nlohmann::json::json_pointer(pointer)] = value;
  }
  try {
    read_sequence(JsonView(doc, "seq.json"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("a valid sequence reads into SI", "[sequence_json]") {
  const nlohmann::json doc = nlohmann::json::parse(kValid);
  const TurntableSequence q = read_sequence(JsonView(doc, "seq.json"));
  CHECK(q.site.latitude == 45.75 * kDeg);
  CHECK(q.site.height == 150.0);
  CHECK_FALSE(q.gravity.surveyed_gravity);
  CHECK(q.rate_hz == 100.0);
  REQUIRE(q.steps.size() == 4);
  CHECK(q.steps[0].kind == TurntableStep::Kind::dwell);
  CHECK(q.steps[0].duration == 300.0);
  CHECK(q.steps[1].axis == RotationAxis::x);
  CHECK(q.steps[1].frame == RotationFrame::body);
  CHECK(q.steps[1].angle == 90 * kDeg);
  CHECK(q.steps[1].rate == 10 * kDeg);
  CHECK_FALSE(q.steps[1].accel);
  CHECK(q.steps[2].frame == RotationFrame::navigation);
  CHECK(q.steps[2].angle == -90 * kDeg);
  CHECK(*q.steps[2].accel == 10 * kDeg);
  const TurntableTrajectory trajectory(q);
  CHECK(trajectory.duration() == 300.0 + 9.0 + 10.0 + 100.0);
}

TEST_CASE("sequence errors name the file, the JSON path and what was expected", "[sequence_json]") {
  CHECK(error_with("/steps/1/rotate/axis", "w") ==
        "seq.json: steps[1].rotate.axis: unknown axis \"w\": expected \"x\", \"y\" or \"z\"");
  CHECK(error_with("/steps/1/rotate/frame", "outer") ==
        "seq.json: steps[1].rotate.frame: unknown frame \"outer\": expected \"body\" or \"navigation\"");
  CHECK(error_with("/steps/1/rotate/rate_dps", 0) == "seq.json: steps[1].rotate.rate_dps: expected a positive number, got 0");
  CHECK(error_with("/steps/1/rotate/rate_dps", -5) == "seq.json: steps[1].rotate.rate_dps: expected a positive number, got -5");
  CHECK(error_with("/steps/2/rotate/accel_dps2", 0) == "seq.json: steps[2].rotate.accel_dps2: expected a positive number, got 0");
  CHECK(error_with("/steps/1/rotate/angle_deg", 0) == "seq.json: steps[1].rotate.angle_deg: expected a non-zero angle, got 0");
  CHECK(error_with("/steps/0/dwell_s", 0.015) ==
        "seq.json: steps[0].dwell_s: 0.015 s = 1.5 samples at 100 Hz: expected a whole number of samples");
  CHECK(error_with("/steps/1/rotate/rate_dps", 7) ==
        "seq.json: steps[1].rotate: the rotation lasts 12.85714286 s = 1285.714286 samples at 100 Hz: expected a "
        "whole number of samples");
  CHECK_THAT(error_with("/steps/0/dwell_s", -1), Catch::Contains("steps[0].dwell_s: expected a positive number"));
  CHECK_THAT(error_with("/site/latitude_deg", 91), Catch::Contains("site.latitude_deg: expected a number in [-90, 90], got 91"));
  CHECK_THAT(error_with("/site/latitude_deg", "north"), Catch::Contains("site.latitude_deg: expected a number, got a string"));
  CHECK_THAT(error_with("/site/height_m", nullptr, true), Catch::Contains("site.height_m: missing required member"));
  CHECK_THAT(error_with("/site/gravity_mps2", 98.1), Catch::Contains("site.gravity_mps2: expected a number in [9.7, 9.9]"));
  CHECK(error_with("/site/gravity_mps2", nullptr, true) == "no error");
  CHECK(error_with("/site/gravity_mps2", 9.80665) == "no error");
  CHECK_THAT(error_with("/rate_hz", 0), Catch::Contains("rate_hz: expected a positive number, got 0"));
  CHECK_THAT(error_with("/rate_hz", nullptr, true), Catch::Contains("rate_hz: missing required member"));
  CHECK_THAT(error_with("/steps", nlohmann::json::array()), Catch::Contains("steps: expected a non-empty array of steps"));
  CHECK_THAT(error_with("/steps", nullptr, true), Catch::Contains("steps: missing required member"));
  CHECK_THAT(error_with("/steps/1/rotate/axis", nullptr, true), Catch::Contains("steps[1].rotate.axis: missing required member"));
  CHECK_THAT(error_with("/steps/1/rotate/axis", 1), Catch::Contains("steps[1].rotate.axis: expected \"x\", \"y\" or \"z\", got a number"));
  CHECK_THAT(error_with("/steps/1/rotate/speed", 1), Catch::Contains("steps[1].rotate.speed: unknown member"));
  CHECK_THAT(error_with("/steps/3", nlohmann::json{{"dwell_s", 1}, {"rotate", {}}}),
             Catch::Contains("steps[3]: expected exactly one of \"dwell_s\" and \"rotate\""));
  CHECK_THAT(error_with("/steps/3", 5), Catch::Contains("steps[3]: expected an object"));
  CHECK_THAT(error_with("/initial_attitude/q_n_b", nlohmann::json::array({1, 0, 0})),
             Catch::Contains("initial_attitude.q_n_b: expected an array of 4 numbers"));
  CHECK_THAT(error_with("/initial_attitude/q_n_b", nlohmann::json::array({1, 1, 0, 0})),
             Catch::Contains("initial_attitude.q_n_b: expected a unit quaternion"));
  CHECK(error_with("/initial_attitude", nullptr, true) == "no error");
  CHECK_THAT(error_with("/stepz", 1), Catch::Contains("seq.json: stepz: unknown member"));
}

TEST_CASE("non-finite numbers in a sequence are rejected", "[sequence_json]") {
  // JSON text cannot hold NaN or infinity (nlohmann rejects 1e999 while parsing); a document built
  // in memory can, and the reader rejects it.
  CHECK(error_with("/steps/1/rotate/rate_dps", std::numeric_limits<double>::infinity()) ==
        "seq.json: steps[1].rotate.rate_dps: expected a finite number, got a number");
  CHECK(error_with("/site/height_m", std::numeric_limits<double>::quiet_NaN()) ==
        "seq.json: site.height_m: expected a finite number, got a number");
}

TEST_CASE("sequence files: missing, malformed, library check", "[sequence_json]") {
  CHECK_THROWS_WITH(load_sequence("/nonexistent/seq.json"), Catch::Contains("/nonexistent/seq.json: cannot open"));
  CHECK_THROWS_WITH(load_sequence(std::filesystem::temp_directory_path().string()), Catch::Contains("directory"));
}

TEST_CASE("the shipped sequences are sound calibration programs", "[sequence_json]") {
  const std::string root = std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/";
  for (const std::string name : {"imupos19.json", "three_axis.json", "short.json"}) {
    INFO(name);
    const TurntableTrajectory trajectory = load_trajectory(root + name);
    // Every body axis points up and down in some dwell (each accelerometer flipped through +-g).
    bool up[3][2] = {{false, false}, {false, false}, {false, false}};
    std::size_t dwells = 0;
    for (const TurntableSegment& s : trajectory.segments()) {
      const Matrix3 C_n_b = s.q_n_b_end.toRotationMatrix();
      if (!s.rotating) {
        ++dwells;
        for (int i = 0; i < 3; ++i) {
          if (std::abs(C_n_b(2, i) - 1.0) < kAxisRoundOff) up[i][0] = true;
          if (std::abs(C_n_b(2, i) + 1.0) < kAxisRoundOff) up[i][1] = true;
        }
      } else if (name != "three_axis.json") {
        // imupos19 and short: body-axis rotations about axes that are horizontal at the time.
        CHECK(s.frame == RotationFrame::body);
        CHECK(std::abs(s.axis_n.z()) < kAxisRoundOff);
        CHECK(std::abs(std::abs(s.angle) - 90 * kDeg) < kAxisRoundOff);
      }
    }
    for (int i = 0; i < 3; ++i) {
      CHECK(up[i][0]);
      CHECK(up[i][1]);
    }
    if (name == "imupos19.json") {
      CHECK(dwells == 19);
      CHECK(trajectory.segments().size() == 37);
      CHECK(trajectory.duration() == 2442.0);  // ~40 min
    }
    if (name == "short.json") {
      CHECK(trajectory.duration() < 300.0);
    }
    if (name == "three_axis.json") {
      bool navigation = false;
      for (const TurntableSegment& s : trajectory.segments()) {
        navigation = navigation || (s.rotating && s.frame == RotationFrame::navigation);
        // Navigation rotations about the vertical, body rotations about a horizontal axis.
        if (s.rotating) {
          CHECK(std::abs(s.axis_n.z()) == Approx(s.frame == RotationFrame::navigation ? 1.0 : 0.0).margin(kAxisRoundOff));
        }
      }
      CHECK(navigation);
    }
  }
}

TEST_CASE("site JSON round trip keeps the typed degrees", "[sequence_json]") {
  const nlohmann::json doc = nlohmann::json::parse(R"({"latitude_deg": 45.75, "longitude_deg": 126.63, "height_m": 150.0, "gravity_mps2": 9.8062})");
  const Site site = read_site(JsonView(doc, "s.json"));
  const nlohmann::json back = site_to_json(site);
  CHECK(back["longitude_deg"].get<double>() == 126.63);
  CHECK(back["latitude_deg"].get<double>() == 45.75);
  CHECK(back["gravity_mps2"].get<double>() == 9.8062);
  CHECK(read_site(JsonView(back, "t.json")).position.longitude == site.position.longitude);
}

TEST_CASE("a \"hand_session\" sequence: the shipped one generated, its members checked by JSON path", "[sequence_json][hand]") {
  const TurntableSequence shipped = load_sequence(std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/hand_session.json");
  std::size_t rests = 0;
  for (const TurntableStep& s : shipped.steps) rests += s.kind == TurntableStep::Kind::dwell ? 1 : 0;
  CHECK(rests == 38);  // the first rest and 37 positions
  CHECK(shipped.steps.front().duration == 50.0);
  CHECK_NOTHROW(TurntableTrajectory(shipped));
  const auto error = [](const std::string& text) -> std::string {
    const nlohmann::json doc = nlohmann::json::parse(text);
    try {
      (void)read_sequence(JsonView(doc, "seq.json"));
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  };
  const std::string head = R"({"site": {"latitude_deg": 45, "longitude_deg": 11, "height_m": 0}, "rate_hz": 100, )";
  CHECK(error(head + R"("hand_session": {}})") == "(no error)");
  CHECK_THAT(error(head + R"("hand_session": {}, "steps": [{"dwell_s": 1}]})"),
             Catch::Contains("seq.json: hand_session") && Catch::Contains("not both"));
  CHECK_THAT(error(head + R"("hand_session": {"rest_s": [5, 2]}})"),
             Catch::Contains("hand_session.rest_s") && Catch::Contains("lowest <= highest"));
  CHECK_THAT(error(head + R"("hand_session": {"rests": 3}})"), Catch::Contains("rests"));
  CHECK_THAT(error(head + R"("hand_session": {"positions": 0}})"), Catch::Contains("hand_session.positions"));
}
