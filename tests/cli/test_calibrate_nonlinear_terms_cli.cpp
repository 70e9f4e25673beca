// sinscal simulate + calibrate with the optional model terms (docs/formats.md "Optional model
// terms"): the truth from the IMU spec into truth.json, --terms nonlinear, each term recovered
// within 3 sigma, the result's members; design and observability accept the names.
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>

#include "run_command.hpp"
#include "scenario_files.hpp"

using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
// The issue's acceptance criterion for a consistent filter.
constexpr double kThreeSigma = 3.0;
// A recovery counts when the data, not the prior, set the sigma: at most this share of the prior
// 1-sigma (prior_sigma in the result's settings).
constexpr double kSigmaShareOfPrior = 0.5;

// short.json's 18 rotations, both directions about every axis, at alternately 15 and 45 deg/s with
// 60 deg/s^2 ramps (6.25 s and 2.75 s: whole samples): two rates for the rate-dependent scale
// factor, the tilts swept in the rotations for the cubic and cross-coupling terms.
void write_two_rate_sequence(const std::string& path) {
  nlohmann::json seq = nlohmann::json::parse(read_text_file(kSource + "/data/sequences/short.json"));
  int n = 0;
  for (nlohmann::json& step : seq["steps"]) {
    if (!step.contains("rotate")) continue;
    step["rotate"]["rate_dps"] = (n++ % 2 == 0) ? 15.0 : 45.0;
    step["rotate"]["accel_dps2"] = 60.0;
  }
  write_text_file(path, seq.dump());
}

// navigation_grade.json with the four optional terms (values of the order data sheets give).
void write_imu(const std::string& path) {
  nlohmann::json spec = nlohmann::json::parse(read_text_file(kSource + "/data/imus/navigation_grade.json"));
  spec["gyro"]["scale_factor_asymmetry"] = {"30 ppm", "-20 ppm", "25 ppm"};
  spec["gyro"]["rate_scale_factor"] = {"0.5 ppm/(deg/s)", "-0.4 ppm/(deg/s)", "0.3 ppm/(deg/s)"};
  spec["accelerometer"]["cubic_scale_factor"] = {"30 ug/g^3", "-20 ug/g^3", "25 ug/g^3"};
  spec["accelerometer"]["cross_coupling"] = nlohmann::json::parse(
      R"([[0, "20 ug/g^2", "-15 ug/g^2"], ["10 ug/g^2", 0, "25 ug/g^2"], ["-20 ug/g^2", "15 ug/g^2", 0]])");
  write_text_file(path, spec.dump());
}

}  // namespace

TEST_CASE("calibrate --terms nonlinear recovers the simulated optional model terms within 3 sigma",
          "[cli][calibrate][imu_extra][nonlinear]") {
  const TemporaryDirectory dir;
  write_two_rate_sequence(dir.file("seq.json"));
  write_imu(dir.file("imu.json"));
  const auto sim = run_command({kExe, "simulate", dir.file("seq.json"), "--imu", dir.file("imu.json"), "--out",
                                dir.file("run"), "--seed", "7", "--quiet"});
  INFO(sim.describe());
  REQUIRE(sim.exit_status == 0);
  const nlohmann::json truth = nlohmann::json::parse(read_text_file(dir.file("run/truth.json")));
  REQUIRE(truth.contains("real_data_terms"));
  const nlohmann::json& tru = truth["real_data_terms"];
  // The spec's units into SI: 30 ppm, 0.5 ppm/(deg/s) = 0.5e-6 / (pi / 180) per rad/s.
  const double kPi = 3.14159265358979323846;
  CHECK(tru["gyro.scale_factor_asymmetry"][0].get<double>() == Approx(30e-6).epsilon(1e-12));
  CHECK(tru["gyro.rate_scale_factor"][0].get<double>() == Approx(0.5e-6 / (kPi / 180.0)).epsilon(1e-12));
  CHECK(tru["accelerometer.cubic_scale_factor"][1].get<double>() == Approx(-20e-6 / (9.80665 * 9.80665)).epsilon(1e-12));
  CHECK(tru["accelerometer.cross_coupling"][1][2].get<double>() == Approx(25e-6 / 9.80665).epsilon(1e-12));

  const auto run = run_command({kExe, "calibrate", dir.file("run/run.json"), "--out", dir.file("r.json"), "--terms",
                                "nonlinear", "--truth", dir.file("run/truth.json")});
  INFO(run.describe());
  REQUIRE(run.exit_status == 0);
  CHECK_THAT(run.out, Catch::Contains("39 of 39 parameters within 3 sigma of the truth"));
  CHECK_THAT(run.out, Catch::Contains("ppm/(deg/s)"));
  CHECK_THAT(run.out, Catch::Contains("ug/g^3"));
  const nlohmann::json r = nlohmann::json::parse(read_text_file(dir.file("r.json")));
  CHECK(r["settings"]["terms"] == "scale-factor-asymmetry,rate-scale-factor,cubic-scale-factor,cross-coupling");
  CHECK(r["covariance"]["states"].size() == 30 + 15);
  const nlohmann::json& est = r["real_data_terms"];
  const nlohmann::json& sig = r["real_data_terms_sigma"];
  const nlohmann::json& prior = r["settings"]["prior_sigma"];
  int checked = 0;
  const auto check_term = [&](const std::string& name, const nlohmann::json& e, const nlohmann::json& t, const nlohmann::json& sd,
                              double prior_sigma) {
    const double error = e.get<double>() - t.get<double>();
    const double sigma = sd.get<double>();
    INFO(name << " estimate " << e.get<double>() << " truth " << t.get<double>() << " sigma " << sigma << " error/sigma "
              << error / sigma << " sigma/prior " << sigma / prior_sigma);
    CHECK(sigma > 0.0);
    CHECK(std::abs(error) < kThreeSigma * sigma);
    CHECK(sigma < kSigmaShareOfPrior * prior_sigma);
    ++checked;
  };
  for (std::size_t i = 0; i < 3; ++i) {
    for (const auto& [g, p] : {std::pair<std::string, std::string>{"gyro.scale_factor_asymmetry", "scale_factor_asymmetry"},
                               {"gyro.rate_scale_factor", "rate_scale_factor_per_radps"},
                               {"accelerometer.cubic_scale_factor", "cubic_scale_factor_per_mps2_squared"}}) {
      check_term(g + "[" + std::to_string(i) + "]", est[g][i], tru[g][i], sig[g][i], prior[p].get<double>());
    }
    for (std::size_t j = 0; j < 3; ++j) {
      if (j == i) continue;
      const std::string k = "accelerometer.cross_coupling";
      check_term(k + "[" + std::to_string(i) + "][" + std::to_string(j) + "]", est[k][i][j], tru[k][i][j], sig[k][i][j],
                 prior["cross_coupling_per_mps2"].get<double>());
    }
  }
  CHECK(checked == 15);

  // compensate with the truth removes them: the SPEC model then fits the run (24 of 24 within 3 sigma of zero).
  const auto comp = run_command({kExe, "compensate", dir.file("run/run.json"), "--params", dir.file("run/truth.json"),
                                 "--out", dir.file("comp"), "--quiet"});
  INFO(comp.describe());
  REQUIRE(comp.exit_status == 0);
  const std::string zero = R"({"bias": [0, 0, 0], "scale_factor_error": [0, 0, 0], "installation": [[0, 0, 0], [0, 0, 0], [0, 0, 0]]})";
  write_text_file(dir.file("zero.json"), "{\"gyro\": " + zero + ", \"accelerometer\": " + zero + "}");
  const auto cal = run_command({kExe, "calibrate", dir.file("comp/run.json"), "--out", dir.file("z.json"), "--truth",
                                dir.file("zero.json")});
  INFO(cal.describe());
  REQUIRE(cal.exit_status == 0);
  CHECK_THAT(cal.out, Catch::Contains("24 of 24 parameters within 3 sigma of the truth"));
}

TEST_CASE("observability and design accept the optional model terms, all leaves them out",
          "[cli][observability][design][nonlinear]") {
  const TemporaryDirectory dir;
  const auto obs = run_command({kExe, "observability", kSource + "/data/sequences/short.json", "--terms",
                                "scale-factor-asymmetry,cross-coupling", "--json", dir.file("o.json")});
  INFO(obs.describe());
  REQUIRE(obs.exit_status == 0);
  CHECK_THAT(obs.out, Catch::Contains("gyro.scale_factor_asymmetry[0]"));
  const nlohmann::json o = nlohmann::json::parse(read_text_file(dir.file("o.json")));
  const std::string states = o.dump();
  CHECK(states.find("accelerometer.cross_coupling[2][1]") != std::string::npos);
  const auto all = run_command({kExe, "observability", kSource + "/data/sequences/short.json", "--terms", "all", "--json",
                                dir.file("a.json")});
  REQUIRE(all.exit_status == 0);
  CHECK(read_text_file(dir.file("a.json")).find("scale_factor_asymmetry") == std::string::npos);

  const auto design = run_command({kExe, "design", "--duration", "5 min", "--out", dir.file("d.json"), "--terms",
                                   "rate-scale-factor,cubic-scale-factor", "--evaluations", "4", "--frontier", "none",
                                   "--json", dir.file("dr.json")});
  INFO(design.describe());
  REQUIRE(design.exit_status == 0);
  const std::string report = read_text_file(dir.file("dr.json"));
  CHECK(report.find("gyro.rate_scale_factor[2]") != std::string::npos);
  CHECK(report.find("accelerometer.cubic_scale_factor[0]") != std::string::npos);

  const auto bad = run_command({kExe, "calibrate", dir.file("none.json"), "--out", dir.file("r.json"), "--terms", "cubic"});
  CHECK(bad.exit_status == 2);
  CHECK_THAT(bad.err, Catch::Contains("'cubic'"));
  CHECK_THAT(bad.err, Catch::Contains("cubic-scale-factor"));
}
