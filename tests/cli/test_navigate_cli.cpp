// `sinscal navigate` as a user runs it: the table, the docs/formats.md section 5 JSON, the CSV series, and the
// exit statuses of bad usage (2) and bad input (1) with nothing left behind.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/navigate_experiment.hpp"

using namespace sinscal;
using nlohmann::json;
using test::CommandResult;
using test::run_command;
using test::TemporaryDirectory;

namespace {

using sinscal::units::kPi;
constexpr double kArcminPerRad = 180.0 * 60.0 / kPi;
constexpr double kMetersPerNmi = 1852.0;

const std::string kExe = SINSCAL_EXE;
const std::string kExampleRelative = "data/params/navigation_grade_example.json";
const std::string kExample = std::string(SINSCAL_SOURCE_DIR) + "/" + kExampleRelative;

const std::vector<std::string> kModels = {"full", "misalignment", "lower-triangular"};
const std::set<std::string> kFigureKeys = {"pitch_arcmin",    "roll_arcmin",      "yaw_arcmin",
                                           "v_east_mps",      "v_north_mps",      "latitude_arcmin",
                                           "longitude_arcmin", "position_nmi"};

std::set<std::string> keys_of(const json& object) {
  std::set<std::string> keys;
  for (auto it = object.begin(); it != object.end(); ++it) keys.insert(it.key());
  return keys;
}

/// The docs/formats.md section 5 figures of a library run, in the JSON's units.
json expected_figures(const NavigationErrors& peak) {
  return {{"pitch_arcmin", peak.pitch * kArcminPerRad},       {"roll_arcmin", peak.roll * kArcminPerRad},
          {"yaw_arcmin", peak.yaw * kArcminPerRad},           {"v_east_mps", peak.v_east},
          {"v_north_mps", peak.v_north},                      {"latitude_arcmin", peak.latitude * kArcminPerRad},
          {"longitude_arcmin", peak.longitude * kArcminPerRad}, {"position_nmi", peak.position / kMetersPerNmi}};
}

std::vector<std::vector<double>> read_csv_rows(const std::string& text, std::string& header) {
  std::istringstream lines(text);
  std::getline(lines, header);
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(lines, line);) {
    std::vector<double> row;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST_CASE("navigate a short run: JSON equal to the library, series one row a minute", "[navigate_cli]") {
  const TemporaryDirectory dir;
  const std::string json_path = dir.file("navigate.json");
  const std::string series_dir = dir.file("series");
  const CommandResult result = run_command({kExe, "navigate", kExampleRelative, "--latitude", "-30", "--hours", "2.5",
                                            "--json", json_path, "--series", series_dir},
                                           {SINSCAL_SOURCE_DIR, ""});
  INFO(result.describe());
  REQUIRE(result.exit_status == 0);
  CHECK(result.err.empty());
  CHECK(dir.entries() == std::vector<std::string>{"navigate.json", "series"});

  // The library run with the same settings.
  const ImuParameters parameters = io::load_imu_parameters(kExample);
  NavigateConfig config;
  config.site.latitude = -30.0 * kPi / 180.0;
  config.duration = 2.5 * 3600.0;
  const std::vector<NavigateModelResult> expected =
      run_navigate_experiment(config, parameters.gyro.installation, parameters.accelerometer.installation);

  SECTION("formats.md section 5 JSON with the library's values") {
    const json document = json::parse(test::read_text_file(json_path));
    REQUIRE(document.contains("models"));
    CHECK(keys_of(document.at("models")) == std::set<std::string>(kModels.begin(), kModels.end()));
    // Unit conversion happens in one multiplication on both sides: equal to a few ulps.
    constexpr double kConversionRoundOff = 1e-14;
    for (const NavigateModelResult& model_result : expected) {
      const std::string name(io::installation_model_name(model_result.model));
      const json& E = document.at("models").at(name);
      CHECK(keys_of(E) == kFigureKeys);
      const json reference = expected_figures(model_result.nonlinear.peak);
      const json linear = expected_figures(model_result.linear.peak);
      for (const std::string& key : kFigureKeys) {
        INFO(name << " " << key);
        CHECK(E.at(key).get<double>() == Approx(reference.at(key).get<double>()).epsilon(kConversionRoundOff));
        CHECK(document.at("linear_error_model").at("models").at(name).at(key).get<double>() ==
              Approx(linear.at(key).get<double>()).epsilon(kConversionRoundOff));
      }
    }
    CHECK(document.at("settings").at("latitude_deg").get<double>() == -30.0);
    CHECK(document.at("settings").at("hours").get<double>() == 2.5);
  }

  SECTION("one CSV per model, SI units, a row a minute from 0 to the end, both methods") {
    std::vector<std::string> files;
    for (const std::string& model : kModels) files.push_back("navigate_" + model + ".csv");
    std::sort(files.begin(), files.end());
    std::vector<std::string> found;
    for (const auto& entry : std::filesystem::directory_iterator(series_dir)) {
      found.push_back(entry.path().filename().string());
    }
    std::sort(found.begin(), found.end());
    CHECK(found == files);  // no temporary left behind
    for (const NavigateModelResult& model_result : expected) {
      std::string header;
      const std::vector<std::vector<double>> rows = read_csv_rows(
          test::read_text_file(series_dir + "/navigate_" + std::string(io::installation_model_name(model_result.model)) + ".csv"),
          header);
      CHECK(header ==
            "t,pitch,roll,yaw,v_east,v_north,latitude,longitude,position,linear_pitch,linear_roll,linear_yaw,"
            "linear_v_east,linear_v_north,linear_latitude,linear_longitude,linear_position");
      REQUIRE(rows.size() == 151);  // 0, 60, ..., 9000 s
      for (std::size_t k = 0; k < rows.size(); ++k) {
        REQUIRE(rows[k].size() == 17);
        CHECK(rows[k][0] == Approx(60.0 * static_cast<double>(k)).margin(1e-9));
        // Round-trip numbers: the file holds the library's values exactly.
        CHECK(rows[k][1] == model_result.nonlinear.series[k].pitch + 0.0);
        CHECK(rows[k][8] == model_result.nonlinear.series[k].position);
        CHECK(rows[k][16] == model_result.linear.series[k].position);
      }
    }
  }

  SECTION("the table: a row per figure, a column per model, the better simplified model") {
    for (const char* label : {"pitch [arcmin]", "roll [arcmin]", "yaw [arcmin]", "east velocity [m/s]",
                                     "north velocity [m/s]", "latitude [arcmin]", "longitude [arcmin]",
                                     "position [nmi]"}) {
      CHECK_THAT(result.out, Catch::Contains(label));
    }
    for (const std::string& model : kModels) CHECK_THAT(result.out, Catch::Contains(model));
    CHECK_THAT(result.out, Catch::Contains("better simplified model"));
    CHECK_THAT(result.out, Catch::Contains("relative difference"));
  }
}

TEST_CASE("navigate with the defaults: 45.75 deg N, 48 h, full is zero, both methods within 1 %", "[navigate_cli][slow]") {
  constexpr double kAgreement = 0.01;  // required
  // `full` leaves only the mechanization's round-off: 1e-6 of each display unit is far below it.
  constexpr double kNumericallyZero = 1e-6;
  const TemporaryDirectory dir;
  const std::string json_path = dir.file("navigate.json");
  const CommandResult result = run_command({kExe, "navigate", kExample, "--json", json_path});
  INFO(result.describe());
  REQUIRE(result.exit_status == 0);
  const json document = json::parse(test::read_text_file(json_path));
  CHECK(document.at("settings").at("latitude_deg").get<double>() == 45.75);
  CHECK(document.at("settings").at("hours").get<double>() == 48.0);
  for (const std::string& key : kFigureKeys) {
    INFO(key);
    CHECK(std::abs(document.at("models").at("full").at(key).get<double>()) < kNumericallyZero);
    for (const char* model : {"misalignment", "lower-triangular"}) {
      const double nonlinear = document.at("models").at(model).at(key).get<double>();
      const double linear = document.at("linear_error_model").at("models").at(model).at(key).get<double>();
      CHECK(nonlinear > 0.0);
      CHECK(std::abs(nonlinear - linear) < kAgreement * nonlinear);
    }
  }
  CHECK(document.at("max_relative_difference").get<double>() < kAgreement);
}

TEST_CASE("navigate: bad usage exits 2, bad input exits 1, nothing is written", "[navigate_cli]") {
  const TemporaryDirectory dir;
  const std::string json_path = dir.file("out.json");
  SECTION("bad usage") {
    for (const std::vector<std::string>& arguments :
         {std::vector<std::string>{"navigate"}, {"navigate", kExample, "--latitude", "90"},
          {"navigate", kExample, "--latitude", "north"}, {"navigate", kExample, "--hours", "0"},
          {"navigate", kExample, "--hours", "-3"}, {"navigate", kExample, "--hours", "nan"},
          {"navigate", kExample, "--json", ""}, {"navigate", kExample, "--unknown"}}) {
      std::vector<std::string> argv = {kExe};
      argv.insert(argv.end(), arguments.begin(), arguments.end());
      argv.push_back("--json");
      argv.push_back(json_path);
      const CommandResult result = run_command(argv);
      INFO(result.describe());
      CHECK(result.exit_status == 2);
      CHECK_FALSE(result.err.empty());
    }
  }
  SECTION("a missing parameter file") {
    const CommandResult result = run_command({kExe, "navigate", dir.file("missing.json"), "--json", json_path});
    INFO(result.describe());
    CHECK(result.exit_status == 1);
    CHECK_THAT(result.err, Catch::Contains("missing.json"));
  }
  SECTION("an installation matrix with a non-zero diagonal names the JSON path") {
    json document = json::parse(test::read_text_file(kExample));
    document["accelerometer"]["installation"][1][1] = 1e-3;
    const std::string params = dir.file("bad.json");
    test::write_text_file(params, document.dump(2));
    const CommandResult result = run_command({kExe, "navigate", params, "--hours", "0.1", "--json", json_path});
    INFO(result.describe());
    CHECK(result.exit_status == 1);
    CHECK_THAT(result.err, Catch::Contains("bad.json") && Catch::Contains("accelerometer.installation"));
    std::filesystem::remove(params);
  }
  SECTION("a series folder that cannot be made") {
    const std::string file = dir.file("a_file");
    test::write_text_file(file, "x");
    const CommandResult result =
        run_command({kExe, "navigate", kExample, "--hours", "0.1", "--json", json_path, "--series", file + "/sub"});
    INFO(result.describe());
    CHECK(result.exit_status == 1);
    CHECK_THAT(result.err, Catch::Contains("a_file/sub"));
    std::filesystem::remove(file);
  }
  CHECK(dir.entries().empty());  // no JSON, no temporary file
}
