// The glitch pre-scan's sources and config (io/glitch_scan.hpp): spikes replaced at their samples
// only, bad rows skipped, every rewind the same; config members checked.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <vector>

#include "sinscal/filter/vector_sources.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/glitch_scan.hpp"

using namespace sinscal;

TEST_CASE("RepairedImuSource replaces the spikes at their samples on every pass", "[io][glitch]") {
  std::vector<ImuSample> samples(6);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].t = 0.01 * static_cast<double>(k + 1);
    samples[k].dtheta = Vector3::Constant(static_cast<double>(k));
    samples[k].dv = Vector3::Constant(-static_cast<double>(k));
  }
  VectorImuSource raw(samples);
  Glitch spike;
  spike.index = 3;
  spike.channel = 4;  // dv_y
  spike.replacement = 42.0;
  Glitch row;  // another kind: ignored by the IMU source
  row.kind = GlitchKind::reference_row;
  row.index = 1;
  io::RepairedImuSource repaired(raw, {spike, row});
  for (int pass = 0; pass < 2; ++pass) {
    repaired.rewind();
    ImuSample s;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      REQUIRE(repaired.next(s));
      CHECK(s.dv.y() == (k == 3 ? 42.0 : -static_cast<double>(k)));
      CHECK(s.dtheta == samples[k].dtheta);
    }
    CHECK_FALSE(repaired.next(s));
  }
}

TEST_CASE("ExcludingReferenceSource skips the excluded rows on every pass", "[io][glitch]") {
  std::vector<ReferenceSample> rows(5);
  for (std::size_t k = 0; k < rows.size(); ++k) rows[k].t = static_cast<double>(k);
  VectorReferenceSource raw(rows);
  Glitch bad;
  bad.kind = GlitchKind::reference_row;
  bad.action = GlitchAction::excluded;
  bad.index = 2;
  io::ExcludingReferenceSource kept(raw, {bad});
  for (int pass = 0; pass < 2; ++pass) {
    kept.rewind();
    std::vector<double> times;
    ReferenceSample s;
    while (kept.next(s)) times.push_back(s.t);
    CHECK(times == std::vector<double>{0.0, 1.0, 3.0, 4.0});
  }
}

TEST_CASE("the range and glitch-detection config members", "[io][glitch]") {
  GlitchConfig config;
  const nlohmann::json good = nlohmann::json::parse(
      R"({"imu_range": {"gyro": "400 deg/s", "accelerometer": "20 g"},
          "glitch_detection": {"threshold_sigma": 30, "max_lever_arm_m": 0.2, "enabled": false}})");
  io::apply_glitch_config(io::JsonView(good, "cal.json"), config);
  CHECK(config.range.max_rate == Approx(400.0 * 3.14159265358979323846 / 180.0));
  CHECK(config.range.max_specific_force == Approx(20.0 * 9.80665));
  CHECK(config.spike_threshold_sigma == 30.0);
  CHECK(config.max_lever_arm == 0.2);
  CHECK_FALSE(config.enabled);
  const nlohmann::json typo = nlohmann::json::parse(R"({"imu_range": {"gyros": "400 deg/s"}})");
  CHECK_THROWS_WITH(io::apply_glitch_config(io::JsonView(typo, "cal.json"), config),
                    Catch::Contains("cal.json") && Catch::Contains("gyros"));
  const nlohmann::json zero = nlohmann::json::parse(R"({"imu_range": {"gyro": 0}})");
  CHECK_THROWS_WITH(io::apply_glitch_config(io::JsonView(zero, "cal.json"), config),
                    Catch::Contains("expected positive ranges"));
}
