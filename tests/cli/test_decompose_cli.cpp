#include <catch2/catch.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using nlohmann::json;
using test::CommandResult;
using test::run_command;
using test::TemporaryDirectory;

namespace {
using sinscal::units::kPi;
constexpr double kArcsecPerRad = 180.0 * 3600.0 / kPi;

const std::string kExe = SINSCAL_EXE;
const std::string kExampleRelative = "data/params/navigation_grade_example.json";
const std::string kExample = std::string(SINSCAL_SOURCE_DIR) + "/" + kExampleRelative;

// A valid parameter document as text, with a hook to break it.
std::string params_text(const std::function<void(json&)>& mutate = [](json&) {}) {
  json document = json::parse(R"({
    "gyro": {"bias": [1e-7, -2e-7, 3e-7], "scale_factor_error": [1e-5, 2e-5, -3e-5],
             "installation": [[0, 1e-4, -2e-4], [3e-4, 0, 4e-4], [-5e-4, 6e-4, 0]]},
    "accelerometer": {"bias": [1e-4, 2e-4, -3e-4], "scale_factor_error": [4e-5, -5e-5, 6e-5],
                      "installation": [[0, -1e-4, 2e-4], [-3e-4, 0, 4e-4], [5e-4, -6e-4, 0]]}})");
  mutate(document);
  return document.dump(2);
}
}  // namespace

TEST_CASE("decompose the shipped example: table on stdout, formats.md section 5 JSON matching the library",
          "[decompose]") {
  const TemporaryDirectory dir;
  const std::string out_path = dir.file("decomposition.json");
  // The quick start's command line, run from the repository root with a relative input path.
  const CommandResult result =
      run_command({kExe, "decompose", kExampleRelative, "--json", out_path}, {SINSCAL_SOURCE_DIR, ""});
  INFO(result.describe());
  REQUIRE(result.exit_status == 0);
  CHECK(result.err.empty());
  CHECK(dir.entries() == std::vector<std::string>{"decomposition.json"});  // no temporary left

  const ImuParameters parameters = io::load_imu_parameters(kExample);
  const PolarDecomposition gyro = decompose_installation(parameters.gyro.installation);
  const PolarDecomposition accelerometer = decompose_installation(parameters.accelerometer.installation);

  SECTION("the JSON has the library's values, bit for bit, in the documented deterministic form") {
    const std::string text = test::read_text_file(out_path);
    CHECK(text == io::dump_json(io::decomposition_to_json(gyro, accelerometer)));
    const json document = json::parse(text);
    const std::set<std::string> d_keys = {"mu", "eta", "mu_inf", "mu_l2", "eta_inf", "eta_l2"};
    REQUIRE(document.size() == 2);
    for (const auto& [sensor, d] : {std::pair{"gyro", &gyro}, std::pair{"accelerometer", &accelerometer}}) {
      REQUIRE(document.at(sensor).size() == 2);
      for (const auto& [form_name, form] : {std::pair{"exact", &d->exact}, std::pair{"first_order", &d->first_order}}) {
        const json& D = document.at(sensor).at(form_name);
        std::set<std::string> keys;
        for (auto it = D.begin(); it != D.end(); ++it) keys.insert(it.key());
        CHECK(keys == d_keys);
        REQUIRE(D.at("mu").size() == 3);
        REQUIRE(D.at("eta").size() == 3);
        for (int i = 0; i < 3; ++i) {
          CHECK(D.at("mu").at(i).get<double>() == form->mu(i));
          CHECK(D.at("eta").at(i).get<double>() == form->eta(i));
        }
        CHECK(D.at("mu_inf").get<double>() == form->mu_inf);
        CHECK(D.at("mu_l2").get<double>() == form->mu_l2);
        CHECK(D.at("eta_inf").get<double>() == form->eta_inf);
        CHECK(D.at("eta_l2").get<double>() == form->eta_l2);
      }
    }
  }

  SECTION("the table shows both sensors, both forms in arcsec and 1e-3 rad, and the model residuals") {
    for (const char* needle : {"gyro\n", "accelerometer\n", "exact", "first order", "arcsec", "1e-3 rad",
                               "mu_x", "mu_z", "eta_y", "|mu|_inf", "|eta|_2", "full", "misalignment",
                               "lower-triangular", "max |entry|", "L2 (Frobenius)"}) {
      CHECK_THAT(result.out, Catch::Contains(needle));
    }
    // Values as printed: gyro exact mu_x in arcsec, accelerometer first-order eta_y in 1e-3 rad, and
    // the lower-triangular residual of the gyro (largest upper entry of dC) in arcsec.
    CHECK_THAT(result.out, Catch::Contains(io::format_fixed(gyro.exact.mu(0) * kArcsecPerRad, 3)));
    CHECK_THAT(result.out, Catch::Contains(io::format_fixed(accelerometer.first_order.eta(1) * 1e3, 6)));
    const double lower_residual =
        installation_residual(parameters.gyro.installation, InstallationModel::lower_triangular).cwiseAbs().maxCoeff();
    CHECK_THAT(result.out, Catch::Contains(io::format_fixed(lower_residual * kArcsecPerRad, 3)));
    CHECK_THAT(result.out, Catch::Contains(out_path));
  }
}

TEST_CASE("decompose without --json writes no file", "[decompose]") {
  const TemporaryDirectory dir;
  test::write_text_file(dir.path() / "params.json", params_text());
  const CommandResult result = run_command({kExe, "decompose", "params.json"}, {dir.path().string(), ""});
  INFO(result.describe());
  CHECK(result.exit_status == 0);
  CHECK(result.err.empty());
  CHECK_THAT(result.out, Catch::Contains("lower-triangular"));
  CHECK(dir.entries() == std::vector<std::string>{"params.json"});
}

TEST_CASE("decompose on bad input: exit 1, a message naming file, JSON path and expectation, no output",
          "[decompose]") {
  struct Case {
    const char* name;
    std::string content;
    std::string message;  // after "sinscal: error: <path>: "
  };
  const std::vector<Case> cases = {
      {"installation of the wrong shape",
       params_text([](json& d) { d["gyro"]["installation"] = json::parse("[[0, 1, 2], [3, 0, 4]]"); }),
       "gyro.installation: expected 3x3 array, got 2x3 array"},
      {"non-zero diagonal", params_text([](json& d) { d["accelerometer"]["installation"][2][2] = 0.5; }),
       "accelerometer.installation[2][2]: expected 0 on the diagonal"},
      {"a string instead of a number", params_text([](json& d) { d["gyro"]["bias"][0] = "NaN"; }),
       "gyro.bias[0]: expected a number, got a string"},
      {"missing sensor", params_text([](json& d) { d.erase("accelerometer"); }),
       "accelerometer: missing required member"},
      {"truncated JSON", params_text().substr(0, 40), "line "},
      {"empty file", "", "expected a JSON document, got an empty file"},
      {"infinite number", "{\"gyro\": {\"bias\": [1e999, 0, 0]}}", "expected finite numbers"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const TemporaryDirectory dir;
    const std::string params_path = dir.file("params.json");
    const std::string out_path = dir.file("out.json");
    test::write_text_file(params_path, c.content);
    const CommandResult result = run_command({kExe, "decompose", params_path, "--json", out_path});
    INFO(result.describe());
    CHECK(result.exit_status == 1);
    CHECK_THAT(result.err, Catch::StartsWith("sinscal: error: " + params_path + ": ") && Catch::Contains(c.message));
    CHECK(result.out.empty());
    CHECK(dir.entries() == std::vector<std::string>{"params.json"});  // no output, no temporary
  }
}

TEST_CASE("decompose on bad input leaves an existing output file untouched", "[decompose]") {
  const TemporaryDirectory dir;
  test::write_text_file(dir.path() / "params.json",
                        params_text([](json& d) { d["gyro"]["scale_factor_error"] = json::array({1.0}); }));
  test::write_text_file(dir.path() / "out.json", "previous result\n");
  const CommandResult result =
      run_command({kExe, "decompose", dir.file("params.json"), "--json", dir.file("out.json")});
  INFO(result.describe());
  CHECK(result.exit_status == 1);
  CHECK_THAT(result.err, Catch::Contains("gyro.scale_factor_error: expected an array of 3 numbers"));
  CHECK(test::read_text_file(dir.path() / "out.json") == "previous result\n");
  CHECK(dir.entries() == std::vector<std::string>{"out.json", "params.json"});
}

TEST_CASE("decompose: a missing input file and an unwritable output are input errors (exit 1)",
          "[decompose]") {
  const TemporaryDirectory dir;
  SECTION("missing input") {
    const std::string missing = dir.file("missing.json");
    const CommandResult result = run_command({kExe, "decompose", missing});
    INFO(result.describe());
    CHECK(result.exit_status == 1);
    CHECK_THAT(result.err, Catch::StartsWith("sinscal: error: " + missing + ": cannot open"));
  }
  SECTION("output folder does not exist") {
    const std::string out_path = dir.file("no-such-folder/out.json");
    const CommandResult result = run_command({kExe, "decompose", kExample, "--json", out_path});
    INFO(result.describe());
    CHECK(result.exit_status == 1);
    CHECK_THAT(result.err, Catch::StartsWith("sinscal: error: " + out_path + ": cannot open output"));
    CHECK(result.out.empty());  // the table is not printed when the result cannot be written
  }
}

TEST_CASE("decompose: bad usage exits with status 2", "[decompose]") {
  const std::vector<std::vector<std::string>> usages = {
      {kExe, "decompose"},                          // PARAMS.json missing
      {kExe, "decompose", kExample, "extra.json"},  // one positional too many
      {kExe, "decompose", kExample, "--bogus"},     // unknown option
      {kExe, "decompose", kExample, "--json"},      // option without its value
      {kExe, "decompose", kExample, "--json", ""},  // empty output name
  };
  for (const auto& argv : usages) {
    const CommandResult result = run_command(argv);
    INFO(result.describe());
    CHECK(result.exit_status == 2);
    CHECK_FALSE(result.err.empty());
  }
}

TEST_CASE("decompose --help describes the command and exits 0", "[decompose]") {
  const CommandResult result = run_command({kExe, "decompose", "--help"});
  INFO(result.describe());
  CHECK(result.exit_status == 0);
  CHECK_THAT(result.out, Catch::Contains("PARAMS.json") && Catch::Contains("--json"));
}

TEST_CASE("run_command reports exit status, both streams, stdin and crashes", "[run_command]") {
  const CommandResult echo = run_command({"sh", "-c", "cat; echo out; echo err >&2; exit 3"}, {"", "in\n"});
  CHECK(echo.exit_status == 3);
  CHECK(echo.signal == 0);
  CHECK(echo.out == "in\nout\n");
  CHECK(echo.err == "err\n");
  const CommandResult killed = run_command({"sh", "-c", "kill -SEGV $$"});
  CHECK(killed.exit_status == -1);
  CHECK(killed.signal == 11);
  const TemporaryDirectory dir;
  const CommandResult pwd = run_command({"pwd"}, {dir.path().string(), ""});
  CHECK(std::filesystem::equivalent(pwd.out.substr(0, pwd.out.size() - 1), dir.path()));
  CHECK_THROWS_AS(run_command({"/nonexistent/program"}), std::runtime_error);
}
