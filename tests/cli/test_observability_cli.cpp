#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/observability/observability.hpp"

using namespace sinscal;
using nlohmann::json;
using test::CommandResult;
using test::run_command;
using test::TemporaryDirectory;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSequences = std::string(SINSCAL_SOURCE_DIR) + "/data/sequences/";
// Unit vectors written with round-trip precision have unit norm to a few ulps.
constexpr double kUnitNorm = 1e-12;
// The unobservable directions equal the analytic coupling directions to 1e-3 rad.
constexpr double kCouplingAngleTolerance = 1e-3;

std::vector<double> to_vector(const json& array) {
  std::vector<double> v;
  for (const json& x : array) v.push_back(x.get<double>());
  return v;
}
}  // namespace

TEST_CASE("observability of imupos19, velocity only: report and JSON agree with the library",
          "[observability_cli]") {
  const TemporaryDirectory dir;
  const std::string out_path = dir.file("observability.json");
  const CommandResult result = run_command({kExe, "observability", kSequences + "imupos19.json", "--observe",
                                            "velocity", "--json", out_path});
  INFO(result.describe());
  REQUIRE(result.exit_status == 0);
  CHECK(result.err.empty());
  CHECK(dir.entries() == std::vector<std::string>{"observability.json"});  // no temporary left

  // The report: both ranks, the coupling verdict, the predicted sigma in engineering units.
  CHECK_THAT(result.out, Catch::Contains("rank 27 of 30"));
  CHECK_THAT(result.out, Catch::Contains("rank 30 of 30"));  // the SOM
  CHECK_THAT(result.out, Catch::Contains("IS the common-misalignment coupling"));
  CHECK_THAT(result.out, Catch::Contains("[zeta about body x]"));
  CHECK_THAT(result.out, Catch::Contains("gap at the rank"));
  CHECK_THAT(result.out, Catch::Contains("deg/h"));
  CHECK_THAT(result.out, Catch::Contains("ug"));
  CHECK_THAT(result.out, Catch::Contains("ppm"));

  // docs/formats.md section 5 shape.
  const json j = json::parse(test::read_text_file(out_path));
  const std::vector<std::string> states = j.at("states").get<std::vector<std::string>>();
  REQUIRE(states.size() == 30);
  CHECK(states.front() == "attitude_error[0]");
  CHECK(states.back() == "accelerometer.installation[2][1]");
  CHECK(j.at("rank").get<int>() == 27);
  CHECK(j.at("singular_values").size() == 30);
  const json& unobservable = j.at("unobservable");
  REQUIRE(unobservable.size() == 3);
  for (const json& direction : unobservable) {
    const std::vector<double> d = to_vector(direction);
    REQUIRE(d.size() == 30);
    double norm2 = 0.0;
    for (const double x : d) norm2 += x * x;
    CHECK(std::abs(std::sqrt(norm2) - 1.0) < kUnitNorm);
  }
  CHECK(j.at("matches_coupling").get<bool>());
  for (const double angle : to_vector(j.at("coupling_principal_angles_si_rad"))) {
    CHECK(angle < kCouplingAngleTolerance);
  }
  CHECK(j.at("pwcs").at("som").at("rank").get<int>() == 30);
  CHECK(j.at("pwcs").at("tom").at("rank").get<int>() == 27);
  CHECK(j.at("pwcs").at("segments").size() == 19);
  CHECK(j.at("settings").at("calibration").at("observe") == "velocity");
  CHECK(j.at("settings").at("calibration").at("model") == "full");

  // The numbers are the library's, bit for bit (round-trip JSON numbers).
  CalibrationConfig config;
  const TurntableTrajectory trajectory = io::load_trajectory(kSequences + "imupos19.json");
  config.observe = Observation::velocity;
  config.site = trajectory.sequence().site;
  config.gravity = trajectory.sequence().gravity;
  const ObservabilityReport report = analyse_observability(trajectory, config);
  const std::vector<double> predicted = to_vector(j.at("predicted_sigma"));
  const std::vector<double> singular = to_vector(j.at("singular_values"));
  for (int i = 0; i < 30; ++i) {
    CHECK(predicted[static_cast<std::size_t>(i)] == report.covariance.predicted_sigma(i));
    CHECK(singular[static_cast<std::size_t>(i)] == report.information.singular_values(i));
    CHECK(to_vector(unobservable[0])[static_cast<std::size_t>(i)] == report.information.unobservable(i, 0));
  }
}

TEST_CASE("observability defaults: velocity + attitude, full model, full rank", "[observability_cli]") {
  const TemporaryDirectory dir;
  const std::string out_path = dir.file("o.json");
  const CommandResult result =
      run_command({kExe, "observability", kSequences + "short.json", "--json", out_path});
  INFO(result.describe());
  REQUIRE(result.exit_status == 0);
  CHECK_THAT(result.out, Catch::Contains("observe velocity+attitude, model full (30 states)"));
  CHECK_THAT(result.out, Catch::Contains("every state is observable"));
  const json j = json::parse(test::read_text_file(out_path));
  CHECK(j.at("rank").get<int>() == 30);
  CHECK(j.at("unobservable").empty());
}

TEST_CASE("observability --model and --config are applied", "[observability_cli]") {
  const TemporaryDirectory dir;
  const std::string config_path = dir.file("cal.json");
  test::write_text_file(config_path, R"({"filter_rate_hz": 5, "noise": {"attitude_observation": "4 arcsec"}})");
  const std::string out_path = dir.file("o.json");
  const CommandResult result =
      run_command({kExe, "observability", kSequences + "short.json", "--model", "lower-triangular", "--observe",
                   "velocity", "--config", config_path, "--json", out_path});
  INFO(result.describe());
  REQUIRE(result.exit_status == 0);
  const json j = json::parse(test::read_text_file(out_path));
  CHECK(j.at("states").size() == 24);
  CHECK(j.at("rank").get<int>() == 24);  // the lower-triangular model cannot hold the coupling
  CHECK_FALSE(j.at("coupling").at("representable").get<bool>());
  CHECK(j.at("settings").at("calibration").at("filter_rate_hz").get<double>() == 5.0);
  CHECK(j.at("settings").at("epochs").get<std::size_t>() == 1320);  // 264 s at 5 Hz
}

TEST_CASE("observability input errors: exit status and a message naming the file", "[observability_cli]") {
  const TemporaryDirectory dir;
  SECTION("missing sequence") {
    const CommandResult r = run_command({kExe, "observability", dir.file("none.json")});
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("none.json"));
  }
  SECTION("a step with a bad rate") {
    const std::string path = dir.file("bad.json");
    test::write_text_file(path, R"({"site": {"latitude_deg": 45, "longitude_deg": 126, "height_m": 0},
      "rate_hz": 100, "steps": [{"dwell_s": 10}, {"rotate": {"axis": "x", "frame": "body", "angle_deg": 90,
      "rate_dps": 0}}]})");
    const CommandResult r = run_command({kExe, "observability", path});
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("bad.json: steps[1].rotate.rate_dps"));
  }
  SECTION("a config with an unknown member") {
    const std::string config_path = dir.file("cal.json");
    test::write_text_file(config_path, R"({"filter_rate": 5})");
    const CommandResult r = run_command({kExe, "observability", kSequences + "short.json", "--config", config_path});
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("cal.json"));
  }
  SECTION("a filter rate above the IMU rate") {
    const std::string config_path = dir.file("cal.json");
    test::write_text_file(config_path, R"({"filter_rate_hz": 1000})");
    const CommandResult r = run_command({kExe, "observability", kSequences + "short.json", "--config", config_path});
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("filter rate"));
  }
  SECTION("bad usage") {
    const CommandResult r = run_command({kExe, "observability", kSequences + "short.json", "--observe", "attitude"});
    INFO(r.describe());
    CHECK(r.exit_status == 2);
    const CommandResult none = run_command({kExe, "observability"});
    CHECK(none.exit_status == 2);
  }
  SECTION("an unwritable --json leaves nothing behind") {
    const std::string out_path = dir.file("no/such/folder/o.json");
    const CommandResult r = run_command({kExe, "observability", kSequences + "short.json", "--json", out_path});
    INFO(r.describe());
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("o.json"));
    CHECK(dir.entries().empty());
  }
  SECTION("--help") {
    const CommandResult r = run_command({kExe, "observability", "--help"});
    CHECK(r.exit_status == 0);
    CHECK_THAT(r.out, Catch::Contains("--observe"));
    CHECK_THAT(r.out, Catch::Contains("--json"));
  }
}

TEST_CASE("observability --terms and the config's terms add the real-data terms' states", "[observability_cli][terms]") {
  const TemporaryDirectory dir;
  const std::string out_path = dir.file("o.json");
  // short.json's rotations change the specific force in b: the time offset is observable.
  const CommandResult with = run_command({kExe, "observability", kSequences + "short.json", "--terms", "time-offset",
                                          "--json", out_path});
  INFO(with.describe());
  REQUIRE(with.exit_status == 0);
  CHECK_THAT(with.out, Catch::Contains("real-data terms: time-offset"));
  CHECK_THAT(with.out, Catch::Contains("rank 31 of 31"));
  CHECK_THAT(with.out, Catch::Contains("time_offset"));
  CHECK_THAT(with.out, Catch::Contains(" ms "));
  const json j = json::parse(test::read_text_file(out_path));
  const std::vector<std::string> states = j.at("states").get<std::vector<std::string>>();
  REQUIRE(states.size() == 31);
  CHECK(states.back() == "time_offset");
  CHECK(j.at("predicted_sigma").size() == 31);
  CHECK(j.at("settings").at("calibration").at("terms") == "time-offset");

  // The same from the config file's "terms"; --terms none replaces it.
  const std::string config_path = dir.file("cal.json");
  test::write_text_file(config_path, R"({"terms": ["size-effect", "time-offset"]})");
  const CommandResult from_config = run_command({kExe, "observability", kSequences + "short.json", "--config", config_path});
  INFO(from_config.describe());
  REQUIRE(from_config.exit_status == 0);
  CHECK_THAT(from_config.out, Catch::Contains("real-data terms: size-effect,time-offset"));
  CHECK_THAT(from_config.out, Catch::Contains("of 37"));
  const CommandResult none =
      run_command({kExe, "observability", kSequences + "short.json", "--config", config_path, "--terms", "none"});
  REQUIRE(none.exit_status == 0);
  CHECK_THAT(none.out, !Catch::Contains("real-data terms"));
  CHECK_THAT(none.out, Catch::Contains("rank 30 of 30"));

  const CommandResult bad = run_command({kExe, "observability", kSequences + "short.json", "--terms", "size-efect"});
  CHECK(bad.exit_status == 2);
  CHECK_THAT(bad.err, Catch::Contains("unknown term 'size-efect'"));
}
