// Reference kinds of a run: quaternions, the turntable's gimbal angles, none.
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

#include "run_command.hpp"

using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
const std::string kShort = kSource + "/data/sequences/short.json";
const std::string kNavigationImu = kSource + "/data/imus/navigation_grade.json";

// A table that is not the identity: outer vertical, middle about -y, inner about x, zero offsets,
// turned 30 deg east and tilted by arcseconds.
const char* const kGimbalConfig = R"({"turntable": {
  "axes": {"outer": "z", "middle": "-y", "inner": "x"},
  "zero_offsets": {"outer": "0.25 deg", "middle": "-0.1 deg", "inner": "1.5 deg"},
  "azimuth": "30 deg", "level": {"x": "20 arcsec", "y": "-12 arcsec"}}}
)";

// Converting the reference from angles (shortest round-trip decimals) to q_n_b differs from the
// quaternion file by ~1e-16 rad per sample; against sigmas of 1e-8..1e-6 in SI units, the two
// calibrations agree far below their sigma.
constexpr double kAgreementSigma = 1e-6;

nlohmann::json load(const std::string& path) { return nlohmann::json::parse(read_text_file(path)); }

void check_agree(const nlohmann::json& a, const nlohmann::json& b, const nlohmann::json& sigma, const std::string& path) {
  if (a.is_array()) {
    for (std::size_t k = 0; k < a.size(); ++k) check_agree(a[k], b[k], sigma[k], path + "[" + std::to_string(k) + "]");
    return;
  }
  const double s = sigma.get<double>();
  INFO(path << ": " << a << " vs " << b << ", sigma " << s);
  CHECK(std::abs(a.get<double>() - b.get<double>()) <= kAgreementSigma * s);
}
}  // namespace

TEST_CASE("calibrating from gimbal angles agrees with calibrating from quaternions", "[cli][reference][gimbal]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("cal.json"), kGimbalConfig);
  const auto sim_q = run_command({kExe, "simulate", kShort, "--imu", kNavigationImu, "--out", dir.file("q"), "--seed", "3", "--quiet"});
  const auto sim_g = run_command({kExe, "simulate", kShort, "--imu", kNavigationImu, "--out", dir.file("g"), "--seed", "3",
                                  "--quiet", "--gimbal-angles", dir.file("cal.json")});
  INFO(sim_q.describe() << sim_g.describe());
  REQUIRE(sim_q.exit_status == 0);
  REQUIRE(sim_g.exit_status == 0);
  CHECK(read_text_file(dir.file("q/imu.csv")) == read_text_file(dir.file("g/imu.csv")));
  const std::string gimbal = read_text_file(dir.file("g/reference.csv"));
  CHECK(gimbal.rfind("t,outer,middle,inner\n", 0) == 0);
  CHECK(load(dir.file("g/run.json"))["reference_kind"] == "gimbal_angles");
  CHECK(load(dir.file("q/run.json"))["reference_kind"] == "quaternion");

  const auto cal_q = run_command({kExe, "calibrate", dir.file("q/run.json"), "--out", dir.file("rq.json"), "--quiet"});
  const auto cal_g = run_command({kExe, "calibrate", dir.file("g/run.json"), "--out", dir.file("rg.json"), "--config",
                                  dir.file("cal.json"), "--quiet"});
  INFO(cal_q.describe() << cal_g.describe());
  REQUIRE(cal_q.exit_status == 0);
  REQUIRE(cal_g.exit_status == 0);
  const nlohmann::json rq = load(dir.file("rq.json"));
  const nlohmann::json rg = load(dir.file("rg.json"));
  for (const char* sensor : {"gyro", "accelerometer"}) {
    for (const char* term : {"bias", "scale_factor_error", "installation"}) {
      check_agree(rq[sensor][term], rg[sensor][term], rq["sigma"][sensor][term], std::string(sensor) + "." + term);
    }
  }
  CHECK(rg["reference"]["kind"] == "gimbal_angles");
  CHECK(rg["settings"]["turntable"]["axes"]["middle"] == "-y");

  // Without the geometry the gimbal run is refused, naming what is missing.
  const auto no_geometry = run_command({kExe, "calibrate", dir.file("g/run.json"), "--out", dir.file("x.json"), "--quiet"});
  CHECK(no_geometry.exit_status == 1);
  CHECK_THAT(no_geometry.err, Catch::Contains("g/run.json: reference_kind: the run's reference is gimbal angles"));
  CHECK_FALSE(std::filesystem::exists(dir.file("x.json")));
}

TEST_CASE("a run without a reference attitude: coarse alignment, rest detection, the unobservable directions stated",
          "[cli][reference][no_reference]") {
  const TemporaryDirectory dir;
  const auto sim = run_command({kExe, "simulate", kShort, "--imu", kNavigationImu, "--out", dir.file("run"), "--seed", "3",
                                "--quiet", "--no-reference"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  CHECK_FALSE(std::filesystem::exists(dir.file("run/reference.csv")));
  const nlohmann::json manifest = load(dir.file("run/run.json"));
  CHECK(manifest["reference_kind"] == "none");
  CHECK_FALSE(manifest.contains("reference"));

  const auto cal = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--truth",
                                dir.file("run/truth.json")});
  INFO(cal.describe());
  REQUIRE(cal.exit_status == 0);
  CHECK_THAT(cal.out, Catch::Contains("no reference attitude: 19 rest intervals detected"));
  CHECK_THAT(cal.out, Catch::Contains("rest detection (thresholds from the data)") &&
                          Catch::Contains("ends trimmed by 0.21 s"));
  CHECK_THAT(cal.out, Catch::Contains("unobservable (> 0.5 or in the null space): common misalignment x ("));
  // Compared in the accelerometer frame (the common rotation removed): the accelerometer's three
  // upper installation entries are zero there and not compared.
  CHECK_THAT(cal.out, Catch::Contains("installation in the accelerometer frame"));
  CHECK_THAT(cal.out, Catch::Contains("21 of 21 parameters within 3 sigma of the truth"));
  const nlohmann::json r = load(dir.file("r.json"));
  CHECK(r["settings"]["observe"] == "velocity");
  CHECK(r["reference"]["kind"] == "none");
  CHECK(r["reference"]["rest_intervals"].size() == 19);
  const auto& unobservable = r["observability"]["unobservable"];
  for (const char* name : {"common misalignment x", "common misalignment y", "common misalignment z"}) {
    CHECK(std::find(unobservable.begin(), unobservable.end(), name) != unobservable.end());
  }
  // The differential misalignment is learned (ratio <= 0.1); biases and scale factors are learned
  // at least partly (on this 264 s run the x gyro bias shrinks to 0.12 of its prior: "weak").
  for (const auto& d : r["observability"]["directions"]) {
    const std::string name = d["name"];
    INFO(name << " " << d["posterior_over_prior"]);
    if (name.rfind("differential", 0) == 0) CHECK(d["verdict"] == "observable");
    if (name.find(".bias") != std::string::npos || name.find(".scale_factor_error") != std::string::npos) {
      CHECK(d["verdict"] != "unobservable");
    }
  }
  CHECK(r["observability"].contains("note"));

  // --observe velocity+attitude cannot be had without a reference.
  const auto both = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("x.json"), "--observe",
                                 "velocity+attitude", "--quiet"});
  CHECK(both.exit_status == 1);
  CHECK_THAT(both.err, Catch::Contains("--observe velocity+attitude needs one"));
}
