// sinscal compensate, run as a process: compensating noise-free simulated data with its truth
// returns the simulator library's ideal increments to round-off; the new run.json replays;
// usage and input errors; atomic outputs.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "run_command.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/simulator/ideal_increments.hpp"

using namespace sinscal;
using test::CommandResult;
using test::run_command;
using test::TemporaryDirectory;
using test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kRoot = SINSCAL_SOURCE_DIR;
const std::string kShort = kRoot + "/data/sequences/short.json";
const std::string kNavigation = kRoot + "/data/imus/navigation_grade.json";
const std::string kTactical = kRoot + "/data/imus/tactical_grade.json";

// Ideal increments through the sensor model (an LU solve) and its inverse (a product), each a few
// ulps, plus the CSV round trip (exact): a few ulps of the largest component of a row (0.0052 rad
// at 30 deg/s, 0.098 m/s). 8 ulps allowed; measured (navigation grade, dv, where the time-stamp term
// below is negligible) 2.1 ulps. With it the worst row of either IMU is at 0.41 of the bound.
constexpr double kEpsilon = 2.220446049250313e-16;
constexpr double kRoundOff = 8.0 * kEpsilon;
// dt comes from the time stamps (t_k - t_{k-1}, each rounded to the double nearest the decimal k/100),
// the simulator used the exact interval: dt is off by at most ulp(t), so the bias term b dt by
// |b| ulp(t) (1.3e-19 rad for 1 deg/h at t = 264 s, 1900 ulps of a static 7e-7 rad increment). Twice
// that is allowed on top of kRoundOff.
constexpr double kTimeStampUlps = 2.0;

void simulate_no_noise(const std::string& imu_spec, const std::string& out) {
  const CommandResult r = run_command({kExe, "simulate", kShort, "--imu", imu_spec, "--out", out, "--no-noise",
                                       "--seed", "3", "--quiet"});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
}

struct Comparison {
  std::size_t rows = 0;
  double worst_dtheta = 0.0;  // largest |error|_inf / bound over the rows [-]; <= 1 passes
  double worst_dv = 0.0;
  double worst_dtheta_ulps = 0.0;  // largest |error|_inf / (eps |increment|_inf), for the record
  double worst_dv_ulps = 0.0;
};

Comparison compare_with_ideal(const std::string& imu_csv, const ImuParameters& truth) {
  const TurntableTrajectory trajectory = io::load_trajectory(kShort);
  const IdealIncrementIntegrator ideal(trajectory);
  io::ImuCsvReader reader(imu_csv);
  Comparison c;
  ImuSample s;
  while (reader.next(s)) {
    ++c.rows;
    const IdealIncrement expected = ideal.sample(c.rows);
    REQUIRE(s.t == expected.t);
    const double ulp_t = std::nextafter(s.t, 2.0 * s.t + 1.0) - s.t;
    const auto worst = [&](const Vector3& got, const Vector3& want, const Vector3& bias, double& worst_bound,
                           double& worst_ulps) {
      const double error = (got - want).cwiseAbs().maxCoeff();
      const double size = want.cwiseAbs().maxCoeff();
      const double bound = kRoundOff * size + kTimeStampUlps * bias.cwiseAbs().maxCoeff() * ulp_t;
      worst_bound = std::max(worst_bound, error / bound);
      worst_ulps = std::max(worst_ulps, error / (kEpsilon * size));
    };
    worst(s.dtheta, expected.dtheta_b, truth.gyro.bias, c.worst_dtheta, c.worst_dtheta_ulps);
    worst(s.dv, expected.dv_b, truth.accelerometer.bias, c.worst_dv, c.worst_dv_ulps);
  }
  return c;
}

std::vector<std::string> entries(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  if (!std::filesystem::exists(folder)) return names;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}
}  // namespace

TEST_CASE("compensate: noise-free simulated data with its truth gives the ideal increments", "[cli][compensate]") {
  const TemporaryDirectory dir;
  // The tactical-grade IMU has errors 100 times larger: the compensation must still be exact.
  for (const std::string& spec : {kNavigation, kTactical}) {
    INFO(spec);
    const std::string sim = dir.file(spec == kNavigation ? "sim_nav" : "sim_tac");
    simulate_no_noise(spec, sim);
    const std::string out = sim + "_compensated";
    const CommandResult r =
        run_command({kExe, "compensate", sim + "/run.json", "--params", sim + "/truth.json", "--out", out});
    INFO(r.describe());
    REQUIRE(r.exit_status == 0);
    CHECK_THAT(r.out, Catch::Contains("26400 samples"));

    const ImuParameters truth = io::load_imu_parameters(sim + "/truth.json");
    const Comparison c = compare_with_ideal(out + "/imu.csv", truth);
    CHECK(c.rows == 26400);
    INFO("worst error / bound: dtheta " << c.worst_dtheta << ", dv " << c.worst_dv << "; in ulps of the increment: "
                                        << c.worst_dtheta_ulps << ", " << c.worst_dv_ulps);
    CHECK(c.worst_dtheta <= 1.0);
    CHECK(c.worst_dv <= 1.0);

    // The raw data is far from ideal: the check above cannot pass by accident.
    const Comparison raw = compare_with_ideal(sim + "/imu.csv", truth);
    CHECK(raw.worst_dv > 1e6);

    // run.json names the new imu.csv and the original reference, relative to the output folder.
    const io::RunManifest manifest = io::load_run_manifest(out + "/run.json");
    CHECK(manifest.imu == "imu.csv");
    CHECK(manifest.reference == "../" + std::filesystem::path(sim).filename().string() + "/reference.csv");
    CHECK(std::filesystem::equivalent(manifest.reference_path, sim + "/reference.csv"));
    CHECK(*manifest.rate_hz == 100.0);
    CHECK(entries(out) == std::vector<std::string>{"imu.csv", "run.json"});  // no temporaries left
  }
}

TEST_CASE("compensate: a run without a reference attitude stays without one", "[cli][compensate]") {
  // Found compensating the output of `simulate --no-reference` (reference_kind "none"): the empty
  // reference path made the command fail with a filesystem error instead of writing the run.
  const TemporaryDirectory dir;
  const std::string sim = dir.file("sim");
  const CommandResult s = run_command({kExe, "simulate", kShort, "--imu", kNavigation, "--out", sim, "--no-noise",
                                       "--no-reference", "--seed", "3", "--quiet"});
  INFO(s.describe());
  REQUIRE(s.exit_status == 0);
  const std::string out = dir.file("compensated");
  const CommandResult r =
      run_command({kExe, "compensate", sim + "/run.json", "--params", sim + "/truth.json", "--out", out});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  CHECK_THAT(r.out, Catch::Contains("no reference attitude"));
  const io::RunManifest manifest = io::load_run_manifest(out + "/run.json");
  CHECK(manifest.reference_kind == io::ReferenceKind::none);
  CHECK(manifest.reference.empty());
  const ImuParameters truth = io::load_imu_parameters(sim + "/truth.json");
  const Comparison c = compare_with_ideal(out + "/imu.csv", truth);
  CHECK(c.rows == 26400);
  CHECK(c.worst_dtheta <= 1.0);
  CHECK(c.worst_dv <= 1.0);
  CHECK(entries(out) == std::vector<std::string>{"imu.csv", "run.json"});
}

TEST_CASE("compensate: the compensated run replays, calibrating it finds no errors left", "[cli][compensate]") {
  const TemporaryDirectory dir;
  const std::string sim = dir.file("sim");
  simulate_no_noise(kNavigation, sim);
  const std::string out = dir.file("compensated");
  REQUIRE(run_command({kExe, "compensate", sim + "/run.json", "--params", sim + "/truth.json", "--out", out,
                       "--quiet"})
              .exit_status == 0);
  const CommandResult r = run_command({kExe, "calibrate", out + "/run.json", "--out", out + "/result.json", "--quiet"});
  INFO(r.describe());
  REQUIRE(r.exit_status == 0);
  const nlohmann::json result = io::load_json_file(out + "/result.json");
  const ImuParameters estimate = io::read_imu_parameters(io::JsonView(result, "result.json"));
  const ImuParameters sigma = io::read_imu_parameters(io::JsonView(result.at("sigma"), "result.json", "sigma"));
  const ImuParameters truth = io::load_imu_parameters(sim + "/truth.json");
  // Largest |value| / sigma over the 24 parameters: the estimates of the compensated run must be
  // zero within 3 sigma (noise-free data: they are far inside), the raw run's true errors are not.
  constexpr double kSigmas = 3.0;
  const auto worst_ratio = [&](const ImuParameters& p) {
    double worst = 0.0;
    for (const auto& [value, s] : {std::pair{&p.gyro, &sigma.gyro}, std::pair{&p.accelerometer, &sigma.accelerometer}}) {
      const TriadParamVector v = pack(*value);
      const TriadParamVector sv = pack(*s);
      for (int i = 0; i < TriadParam::size; ++i) worst = std::max(worst, std::abs(v(i)) / sv(i));
    }
    return worst;
  };
  CHECK(worst_ratio(estimate) < kSigmas);
  CHECK(worst_ratio(truth) > 10.0 * kSigmas);
}

TEST_CASE("compensate: usage and input errors, nothing written", "[cli][compensate]") {
  const TemporaryDirectory dir;
  const std::string sim = dir.file("sim");
  simulate_no_noise(kNavigation, sim);

  SECTION("usage errors exit 2") {
    CHECK(run_command({kExe, "compensate", sim + "/run.json", "--out", dir.file("o")}).exit_status == 2);
    CHECK(run_command({kExe, "compensate", "--params", sim + "/truth.json", "--out", dir.file("o")}).exit_status == 2);
    CHECK(run_command({kExe, "compensate", sim + "/run.json", "--params", sim + "/truth.json"}).exit_status == 2);
    CHECK_FALSE(std::filesystem::exists(dir.file("o")));
  }
  SECTION("a missing or bad parameter file exits 1 naming it") {
    const CommandResult missing =
        run_command({kExe, "compensate", sim + "/run.json", "--params", dir.file("nope.json"), "--out", dir.file("o")});
    CHECK(missing.exit_status == 1);
    CHECK_THAT(missing.err, Catch::Contains("nope.json"));
    write_text_file(dir.path() / "bad.json", R"({"gyro": {"bias": [0, 0]}, "accelerometer": {}})");
    const CommandResult bad =
        run_command({kExe, "compensate", sim + "/run.json", "--params", dir.file("bad.json"), "--out", dir.file("o")});
    CHECK(bad.exit_status == 1);
    CHECK_THAT(bad.err, Catch::Contains("bad.json: gyro.bias"));
    CHECK_FALSE(std::filesystem::exists(dir.file("o") + "/imu.csv"));
  }
  SECTION("a bad IMU row exits 1 naming the line, and leaves no output") {
    std::filesystem::create_directories(dir.path() / "badrun");
    std::filesystem::copy_file(sim + "/reference.csv", dir.path() / "badrun" / "reference.csv");
    std::filesystem::copy_file(sim + "/run.json", dir.path() / "badrun" / "run.json");
    write_text_file(dir.path() / "badrun" / "imu.csv",
                    std::string(io::kImuCsvHeader) + "\n0.01,0,0,0,0,0,0.098\n0.02,0,0,0,0,0\n");
    const CommandResult r = run_command({kExe, "compensate", dir.file("badrun/run.json"), "--params",
                                         sim + "/truth.json", "--out", dir.file("o")});
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("imu.csv: line 3"));
    CHECK_FALSE(std::filesystem::exists(dir.path() / "o"));  // not even the folder made for the outputs
  }
  SECTION("the run's own folder is refused: the raw data would be overwritten") {
    const std::string before = test::read_text_file(sim + "/imu.csv");
    const CommandResult r =
        run_command({kExe, "compensate", sim + "/run.json", "--params", sim + "/truth.json", "--out", sim});
    CHECK(r.exit_status == 1);
    CHECK_THAT(r.err, Catch::Contains("is the input IMU data file"));
    CHECK(test::read_text_file(sim + "/imu.csv") == before);
  }
}
