#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <string>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using nlohmann::json;

namespace {
using sinscal::units::kPi;
constexpr double kArcmin = kPi / (180.0 * 60.0);

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// A finite double with random bits: every exponent and mantissa pattern, subnormals included.
double random_finite_double(std::mt19937_64& rng) {
  for (;;) {
    const std::uint64_t bits = rng();
    double x = 0.0;
    std::memcpy(&x, &bits, sizeof(double));
    if (std::isfinite(x)) return x;
  }
}

TriadErrors random_triad(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  TriadErrors t;
  t.bias = Vector3(n(rng), n(rng), n(rng)) * 1e-5;
  t.scale_factor_error = Vector3(n(rng), n(rng), n(rng)) * 1e-4;
  for (const auto& [i, j] : kInstallationEntries) {
    t.installation(i, j) = n(rng) * 1e-3;
  }
  return t;
}

json valid_document() {
  return json::parse(R"({
    "gyro": {"bias": [1e-7, -2e-7, 3e-7], "scale_factor_error": [1e-5, 2e-5, -3e-5],
             "installation": [[0, 1e-4, -2e-4], [3e-4, 0, 4e-4], [-5e-4, 6e-4, 0]]},
    "accelerometer": {"bias": [1e-4, 2e-4, -3e-4], "scale_factor_error": [4e-5, -5e-5, 6e-5],
                      "installation": [[0, -1e-4, 2e-4], [-3e-4, 0, 4e-4], [5e-4, -6e-4, 0]]}})");
}

// The message of the InputError that reading `document` throws ("" if none is thrown).
std::string read_error(const json& document) {
  try {
    io::read_imu_parameters(io::JsonView(document, "params.json"));
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

// A file in a fresh folder under the system temporary directory, removed at the end of the test.
struct TemporaryFile {
  std::filesystem::path folder;
  std::filesystem::path path;
  explicit TemporaryFile(const std::string& content) {
    std::string pattern = (std::filesystem::temp_directory_path() / "sinscal_io_test_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    folder = pattern;
    path = folder / "params.json";
    std::ofstream(path) << content;
  }
  ~TemporaryFile() {
    std::error_code ec;
    std::filesystem::remove_all(folder, ec);
  }
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
};
}  // namespace

TEST_CASE("format_double writes the shortest string that round-trips", "[format]") {
  CHECK(io::format_double(0.1) == "0.1");
  CHECK(io::format_double(1e23) == "1e+23");
  CHECK(io::format_double(3.0) == "3");
  CHECK(io::format_double(-0.0) == "-0");
  CHECK(io::format_double(5e-324) == "5e-324");
  CHECK(io::format_double(0.1 + 0.2) == "0.30000000000000004");
  std::mt19937_64 rng(101);
  std::string row;
  for (int trial = 0; trial < 100000; ++trial) {
    const double x = random_finite_double(rng);
    const std::string text = io::format_double(x);
    const double back = std::strtod(text.c_str(), nullptr);
    if (!same_bits(x, back)) {
      FAIL("format_double(" << text << ") does not round-trip");
    }
    row.clear();
    io::append_double(row, x);
    REQUIRE(row == text);
  }
}

TEST_CASE("format_fixed rounds to the given decimals and prints no negative zero", "[format]") {
  CHECK(io::format_fixed(12.3456, 2) == "12.35");
  CHECK(io::format_fixed(-1.5, 1) == "-1.5");
  CHECK(io::format_fixed(-0.0001, 3) == "0.000");
  CHECK(io::format_fixed(-0.0, 2) == "0.00");
  CHECK(io::format_fixed(7.0, 0) == "7");
  CHECK(io::format_fixed(-0.0006, 3) == "-0.001");
  CHECK_THROWS_AS(io::format_fixed(1.0, -1), std::invalid_argument);
}

TEST_CASE("format_significant is printf's %.*g", "[format]") {
  CHECK(io::format_significant(0.1 + 0.2, 12) == "0.3");
  CHECK(io::format_significant(1234567.0, 4) == "1.235e+06");
  CHECK(io::format_significant(-0.000012345, 3) == "-1.23e-05");
  CHECK(io::format_significant(100.0, 6) == "100");
  std::mt19937_64 rng(303);
  std::uniform_int_distribution<int> digits(1, 17);
  for (int trial = 0; trial < 20000; ++trial) {
    const double x = random_finite_double(rng);
    const int n = digits(rng);
    char expected[64];
    std::snprintf(expected, sizeof expected, "%.*g", n, x);
    REQUIRE(io::format_significant(x, n) == expected);
  }
}

TEST_CASE("quoted_field and the table padding", "[format]") {
  CHECK(io::quoted_field("1.5e") == "\"1.5e\"");
  CHECK(io::quoted_field(std::string("a\x01\tb\x7f\xc3") + "c") == "\"a?\tb??c\"");
  CHECK(io::quoted_field(std::string(45, 'x')) == "\"" + std::string(40, 'x') + "...\"");
  CHECK(io::pad_left("ab", 5) == "   ab");
  CHECK(io::pad_right("ab", 5) == "ab   ");
  CHECK(io::pad_left("abcdef", 5) == " abcdef");
  CHECK(io::pad_right("abcdef", 5) == "abcdef ");
}

TEST_CASE("vector_json and matrix_json: entries, and rows of entries", "[format]") {
  CHECK(io::vector_json(Vector3(1.0, -2.5, 0.1)) == json::array({1.0, -2.5, 0.1}));
  Eigen::MatrixXd M(2, 3);
  M << 1, 2, 3, 4, 5, 6;
  CHECK(io::matrix_json(M) == json::array({json::array({1.0, 2.0, 3.0}), json::array({4.0, 5.0, 6.0})}));
  CHECK(io::matrix_json(Eigen::MatrixXd(0, 3)) == json::array());
}

TEST_CASE("reject_unknown_members names the member and lists the known ones", "[json]") {
  const json doc = json::parse(R"({"site": {"latitude_deg": 1, "lattitude": 2}})");
  const io::JsonView site = io::JsonView(doc, "seq.json").at("site");
  CHECK_NOTHROW(io::reject_unknown_members(site, {"longitude_deg", "latitude_deg", "lattitude"}));
  CHECK_THROWS_WITH(io::reject_unknown_members(site, {"longitude_deg", "latitude_deg"}),
                    "seq.json: site.lattitude: unknown member (expected one of \"longitude_deg\", \"latitude_deg\")");
  CHECK_THROWS_WITH(io::reject_unknown_members(site, {"longitude_deg", "latitude_deg"}, io::MemberList::sorted),
                    "seq.json: site.lattitude: unknown member (expected one of: latitude_deg, longitude_deg)");
  CHECK_THROWS_WITH(io::reject_unknown_members(io::JsonView(doc, "seq.json").at("site").at("latitude_deg"), {"a"}),
                    Catch::Contains("expected an object"));
}

TEST_CASE("dump_json is deterministic and round-trips every double bit for bit", "[format]") {
  json a = json::object();
  a["zeta"] = 1.0;
  a["alpha"] = json::array({0.1, 2});
  json b = json::object();
  b["alpha"] = json::array({0.1, 2});
  b["zeta"] = 1.0;
  CHECK(io::dump_json(a) == io::dump_json(b));
  CHECK(io::dump_json(a) == "{\n  \"alpha\": [\n    0.1,\n    2\n  ],\n  \"zeta\": 1.0\n}\n");

  std::mt19937_64 rng(202);
  json numbers = json::array();
  std::vector<double> values;
  for (int trial = 0; trial < 100000; ++trial) {
    values.push_back(random_finite_double(rng));
    numbers.push_back(values.back());
  }
  const json back = json::parse(io::dump_json(numbers));
  REQUIRE(back.size() == values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!same_bits(back[i].get<double>(), values[i])) {
      FAIL("value " << io::format_double(values[i]) << " did not round-trip through dump_json");
    }
  }
}

TEST_CASE("dump_json refuses NaN and infinity and names where they are", "[format]") {
  json document = {{"a", {{"b", json::array({1.0, std::nan("")})}}}};
  try {
    io::dump_json(document);
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("a.b[1]") != std::string::npos);
  }
  CHECK_THROWS_AS(io::dump_json(json(HUGE_VAL)), std::invalid_argument);
}

TEST_CASE("parameters round-trip write -> text -> read exactly", "[params]") {
  std::mt19937_64 rng(303);
  for (int trial = 0; trial < 50; ++trial) {
    ImuParameters written;
    written.gyro = random_triad(rng);
    written.accelerometer = random_triad(rng);
    if (trial == 0) {  // extreme but valid magnitudes
      written.gyro.bias = Vector3(5e-324, -1.7976931348623157e308, 0.1);
      written.accelerometer.scale_factor_error = Vector3(-0.9999999999999999, 1e300, -0.0);
    }
    const json document = json::parse(io::dump_json(io::imu_parameters_to_json(written)));
    const ImuParameters read = io::read_imu_parameters(io::JsonView(document, "params.json"));
    for (const auto& [w, r] : {std::pair{&written.gyro, &read.gyro}, std::pair{&written.accelerometer, &read.accelerometer}}) {
      for (int i = 0; i < 3; ++i) {
        CHECK(same_bits(w->bias(i), r->bias(i)));
        CHECK(same_bits(w->scale_factor_error(i), r->scale_factor_error(i)));
        for (int j = 0; j < 3; ++j) {
          CHECK(same_bits(w->installation(i, j), r->installation(i, j)));
        }
      }
    }
  }
}

TEST_CASE("extra members of a calibration result are ignored", "[params]") {
  json document = valid_document();
  const ImuParameters plain = io::read_imu_parameters(io::JsonView(document, "params.json"));
  document["sigma"] = valid_document();
  document["decomposition"] = io::decomposition_to_json(plain);
  document["covariance"] = {{"states", json::array({"gyro.bias[0]"})}, {"matrix", json::array({json::array({1.0})})}};
  document["gyro"]["comment"] = "hand-typed";
  const ImuParameters with_extras = io::read_imu_parameters(io::JsonView(document, "params.json"));
  CHECK(with_extras.gyro.installation == plain.gyro.installation);
  CHECK(with_extras.accelerometer.bias == plain.accelerometer.bias);
}

TEST_CASE("malformed parameter documents give messages naming file, JSON path and expectation",
          "[params]") {
  struct Case {
    const char* name;
    std::function<void(json&)> mutate;
    std::string expected_message;  // the complete message
  };
  const std::vector<Case> cases = {
      {"installation of the wrong shape",
       [](json& d) { d["gyro"]["installation"] = json::parse("[[0, 1, 2], [3, 0, 4]]"); },
       "params.json: gyro.installation: expected 3x3 array, got 2x3 array"},
      {"installation with a row that is not an array",
       [](json& d) { d["gyro"]["installation"][1] = 5; },
       "params.json: gyro.installation: expected 3x3 array, got an array of 3 (element [1] is a number)"},
      {"installation with a short row",
       [](json& d) { d["gyro"]["installation"][2] = json::parse("[0, 1]"); },
       "params.json: gyro.installation: expected 3x3 array, got an array of 3 (rows of 3, 3, 2 elements)"},
      {"bias with two entries", [](json& d) { d["accelerometer"]["bias"] = json::array({1.0, 2.0}); },
       "params.json: accelerometer.bias: expected an array of 3 numbers, got an array of 2"},
      {"the string NaN instead of a number", [](json& d) { d["gyro"]["bias"][1] = "NaN"; },
       "params.json: gyro.bias[1]: expected a number, got a string"},
      {"null instead of a number", [](json& d) { d["accelerometer"]["scale_factor_error"][2] = nullptr; },
       "params.json: accelerometer.scale_factor_error[2]: expected a number, got null"},
      {"a boolean inside installation", [](json& d) { d["accelerometer"]["installation"][2][0] = true; },
       "params.json: accelerometer.installation[2][0]: expected a number, got a boolean"},
      {"non-zero diagonal", [](json& d) { d["gyro"]["installation"][1][1] = 1e-5; },
       "params.json: gyro.installation[1][1]: expected 0 on the diagonal (dC has a zero diagonal; "
       "scale-factor errors belong in scale_factor_error), got 1e-05"},
      {"scale-factor error of -1", [](json& d) { d["gyro"]["scale_factor_error"][0] = -1; },
       "params.json: gyro.scale_factor_error[0]: expected a scale-factor error greater than -1 "
       "(1 + k must be positive), got -1"},
      {"installation with det(I + dC) < 0",
       [](json& d) { d["accelerometer"]["installation"] = json::parse("[[0, 2, 0], [2, 0, 0], [0, 0, 0]]"); },
       "params.json: accelerometer.installation: expected I + dC to be invertible and "
       "orientation-preserving (det > 0), got det = -3"},
      {"missing triad", [](json& d) { d.erase("accelerometer"); },
       "params.json: accelerometer: missing required member"},
      {"missing member of a triad", [](json& d) { d["gyro"].erase("scale_factor_error"); },
       "params.json: gyro.scale_factor_error: missing required member"},
      {"triad that is not an object", [](json& d) { d["gyro"] = 3; },
       "params.json: gyro: expected an object with members \"bias\", \"scale_factor_error\", "
       "\"installation\", got a number"},
      {"root that is not an object", [](json& d) { d = json::array(); },
       "params.json: (document root): expected an object with members \"gyro\" and \"accelerometer\", "
       "got an empty array"},
  };
  for (const Case& c : cases) {
    json document = valid_document();
    c.mutate(document);
    INFO(c.name);
    CHECK(read_error(document) == c.expected_message);
  }
  CHECK(read_error(valid_document()).empty());
}

TEST_CASE("parameter files: unreadable, malformed JSON and infinite numbers name the file", "[params]") {
  SECTION("missing file") {
    const std::string path = "/nonexistent-folder/params.json";
    CHECK_THROWS_WITH(io::load_imu_parameters(path), Catch::Contains(path) && Catch::Contains("cannot open"));
  }
  SECTION("a NaN literal is malformed JSON, reported with its line and column") {
    const TemporaryFile file("{\n  \"gyro\": {\"bias\": [NaN, 0, 0]}\n}\n");
    CHECK_THROWS_WITH(io::load_imu_parameters(file.path.string()),
                      Catch::StartsWith(file.path.string() + ": line 2 column") &&
                          Catch::Contains("malformed JSON"));
  }
  SECTION("1e400 overflows a double") {
    json document = valid_document();
    std::string text = document.dump();
    text.replace(text.find("1e-07"), 5, "1e400");
    const TemporaryFile file(text);
    CHECK_THROWS_WITH(io::load_imu_parameters(file.path.string()),
                      Catch::StartsWith(file.path.string() + ": line 1 column ") &&
                          Catch::Contains(": expected finite numbers"));
  }
  SECTION("a valid file reads") {
    const TemporaryFile file(valid_document().dump());
    CHECK(io::load_imu_parameters(file.path.string()).gyro.installation(2, 1) == 6e-4);
  }
}

TEST_CASE("the writer refuses an installation matrix with a non-zero diagonal", "[params]") {
  TriadErrors triad;
  triad.installation(0, 0) = 1e-6;
  CHECK_THROWS_AS(io::triad_errors_to_json(triad), std::invalid_argument);
}

TEST_CASE("decomposition JSON has the formats.md section 5 shape and the library's values", "[params]") {
  const ImuParameters parameters = io::read_imu_parameters(io::JsonView(valid_document(), "params.json"));
  const json document = json::parse(io::dump_json(io::decomposition_to_json(parameters)));
  REQUIRE(document.size() == 2);
  const std::set<std::string> d_keys = {"mu", "eta", "mu_inf", "mu_l2", "eta_inf", "eta_l2"};
  for (const auto& [sensor, triad] : {std::pair{"gyro", &parameters.gyro}, std::pair{"accelerometer", &parameters.accelerometer}}) {
    const PolarDecomposition d = decompose_installation(triad->installation);
    const json& entry = document.at(sensor);
    REQUIRE(entry.size() == 2);
    for (const auto& [form_name, form] : {std::pair{"exact", &d.exact}, std::pair{"first_order", &d.first_order}}) {
      const json& D = entry.at(form_name);
      std::set<std::string> keys;
      for (auto it = D.begin(); it != D.end(); ++it) keys.insert(it.key());
      CHECK(keys == d_keys);
      for (int i = 0; i < 3; ++i) {
        CHECK(D.at("mu").at(i).get<double>() == form->mu(i));
        CHECK(D.at("eta").at(i).get<double>() == form->eta(i));
      }
      CHECK(D.at("mu_inf").get<double>() == form->mu_inf);
      CHECK(D.at("mu_l2").get<double>() == form->mu_l2);
      CHECK(D.at("eta_inf").get<double>() == form->eta_inf);
      CHECK(D.at("eta_l2").get<double>() == form->eta_l2);
      CHECK(form->mu_inf > 0.0);
      CHECK(form->eta_inf > 0.0);
    }
  }
}

TEST_CASE("the shipped navigation-grade example is valid and realistic", "[params]") {
  const ImuParameters p =
      io::load_imu_parameters(std::string(SINSCAL_SOURCE_DIR) + "/data/params/navigation_grade_example.json");
  const double deg_per_hour = kPi / 180.0 / 3600.0;  // [rad/s]
  const double micro_g = 9.80665e-6;                  // [m/s^2]
  // Navigation grade: gyro bias ~0.01 deg/h, accelerometer bias ~50 ug, scale factors tens of ppm,
  // installation errors of a few arcmin (brackets a factor ~3-10 around those values).
  for (int i = 0; i < 3; ++i) {
    CHECK(std::abs(p.gyro.bias(i)) > 0.002 * deg_per_hour);
    CHECK(std::abs(p.gyro.bias(i)) < 0.05 * deg_per_hour);
    CHECK(std::abs(p.accelerometer.bias(i)) > 10.0 * micro_g);
    CHECK(std::abs(p.accelerometer.bias(i)) < 200.0 * micro_g);
    for (const TriadErrors* t : {&p.gyro, &p.accelerometer}) {
      CHECK(std::abs(t->scale_factor_error(i)) > 5e-6);
      CHECK(std::abs(t->scale_factor_error(i)) < 2e-4);
    }
  }
  std::set<double> distinct;
  for (const TriadErrors* t : {&p.gyro, &p.accelerometer}) {
    for (const auto& [i, j] : kInstallationEntries) {
      CHECK(std::abs(t->installation(i, j)) > 0.2 * kArcmin);
      CHECK(std::abs(t->installation(i, j)) < 10.0 * kArcmin);
      distinct.insert(t->installation(i, j));
    }
    const PolarDecomposition d = decompose_installation(t->installation);
    CHECK(d.first_order.mu_inf > 0.2 * kArcmin);   // not antisymmetric
    CHECK(d.first_order.eta_inf > 0.2 * kArcmin);  // not symmetric
  }
  CHECK(distinct.size() == 12);  // every entry different
}
