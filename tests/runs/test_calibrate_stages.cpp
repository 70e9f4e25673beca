// The stages of calibrate_run (runs/calibrate_run.hpp), each on its own, on short simulated runs
// (data/sequences/short.json, 264 s at 100 Hz): prepare (the request against the manifest, the
// settings in b built once, the candidate configs read once), the sources (b axes, the scan's spike
// replaced, the read-ahead), estimate (the three attitude inputs, the errors naming the file at
// fault, the hint built without reading a file), report (state names in the IMU's axes, the
// glitches) and the outputs (written at the commit only).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <unistd.h>
#include <variant>
#include <vector>

#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/runs/calibrate_run.hpp"
#include "sinscal/runs/simulate_run.hpp"

using namespace sinscal;
using namespace sinscal::runs;

namespace {
const std::string kSource = SINSCAL_SOURCE_DIR;
const std::string kShort = kSource + "/data/sequences/short.json";
const std::string kNavigationImu = kSource + "/data/imus/navigation_grade.json";
const std::string kTacticalImu = kSource + "/data/imus/tactical_grade.json";
const std::string kTacticalConfig = kSource + "/data/configs/tactical_grade.json";
const std::string kExampleParams = kSource + "/data/params/navigation_grade_example.json";

// The size of the spike put into the data: 0.01 rad in one 0.01 s gyro increment (1 rad/s for one
// sample), far above the navigation-grade noise and the table's dynamics (docs/formats.md "Glitches").
constexpr double kSpike = 0.01;  // [rad]
// Values parsed from the CSV text against values the readers give: the same decimal string, at
// most one rounding apart.
constexpr double kParseRoundOff = 1e-15;
// A converged estimate is within this many of its sigma of the simulation's truth (24 parameters:
// the largest |z| of 24 standard normals exceeds 4 with probability 1.5e-3).
constexpr double kTruthSigma = 4.0;

class TemporaryDirectory {
 public:
  TemporaryDirectory() {
    std::string pattern = (std::filesystem::temp_directory_path() / "sinscal_stages_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TemporaryDirectory() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// Simulates short.json into dir/name; returns the manifest's path.
std::string simulate(const TemporaryDirectory& dir, const std::string& name, const std::string& imu_axes = "",
                     bool no_reference = false, const std::string& spec = kNavigationImu) {
  SimulateRequest request;
  request.sequence_path = kShort;
  request.imu_spec_path = spec;
  request.out_dir = dir.file(name);
  request.seed = 5;
  request.imu_axes = imu_axes;
  request.no_reference = no_reference;
  simulate_run(request);
  return dir.file(name + "/run.json");
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The fields of one CSV line as numbers.
std::vector<double> fields_of(const std::string& line) {
  std::vector<double> fields;
  std::istringstream in(line);
  for (std::string field; std::getline(in, field, ',');) fields.push_back(std::stod(field));
  return fields;
}

// Adds `delta` to column `column` of data row `row` (0-based; line row + 2) of a CSV file.
void add_to_field(const std::string& path, std::size_t row, std::size_t column, double delta) {
  std::vector<std::string> lines = lines_of(read_text(path));
  std::vector<double> fields = fields_of(lines.at(row + 1));
  fields.at(column) += delta;
  std::string line;
  for (std::size_t k = 0; k < fields.size(); ++k) line += (k ? "," : "") + io::format_double(fields[k]);
  lines[row + 1] = line;
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  write_text(path, text);
}

CalibrateRequest request_for(const std::string& run) {
  CalibrateRequest request;
  request.run = run;
  return request;
}

std::size_t count_samples(ImuSource& imu) {
  imu.rewind();
  std::size_t n = 0;
  ImuSample s;
  while (imu.next(s)) ++n;
  return n;
}

ImuSample sample_at(ImuSource& imu, std::size_t index) {
  imu.rewind();
  ImuSample s;
  for (std::size_t k = 0; k <= index; ++k) REQUIRE(imu.next(s));
  return s;
}

}  // namespace

TEST_CASE("prepare: the attitude input, the observation and the settings from the manifest", "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string recorded = simulate(dir, "recorded");
  const std::string none = simulate(dir, "none", "", true);

  const PreparedCalibration r = prepare_calibration(request_for(recorded));
  CHECK(r.attitude == AttitudeKind::recorded);
  CHECK(r.config.observe == Observation::velocity_attitude);
  CHECK(r.nominal_interval == Approx(0.01));  // short.json's rate_hz 100
  CHECK(r.layout.names() == calibration_layout(r.config).names());

  const PreparedCalibration n = prepare_calibration(request_for(none));
  CHECK(n.attitude == AttitudeKind::self_aligned);
  CHECK(n.config.observe == Observation::velocity);
  CHECK_FALSE(n.program.has_value());

  CalibrateRequest both = request_for(none);
  both.observe = Observation::velocity_attitude;
  try {
    (void)prepare_calibration(both);
    FAIL("a run without a reference accepted --observe velocity+attitude");
  } catch (const io::InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains(none) && Catch::Contains("reference_kind"));
  }
}

TEST_CASE("prepare: the filter's initial estimates in b, the IMU's kept in its axes, candidates read once",
          "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string frd = simulate(dir, "frd", "y,x,-z");
  write_text(dir.file("cal.json"), "{\"initial_estimate\": \"" + kExampleParams + "\"}");
  CalibrateRequest request = request_for(frd);
  request.config = dir.file("cal.json");
  request.candidate_configs = {dir.file("missing.json"), kTacticalConfig};
  const PreparedCalibration r = prepare_calibration(request);
  const ImuParameters example = io::load_imu_parameters(kExampleParams);
  // IMU x along b y, IMU y along b x, IMU z along b -z: a vector's b components are (y, x, -z).
  const Vector3& bias_imu = example.gyro.bias;
  CHECK(r.config.initial.gyro.bias == bias_imu);
  CHECK(r.filter_config.initial.gyro.bias == Vector3(bias_imu.y(), bias_imu.x(), -bias_imu.z()));
  const Vector3& accel_imu = example.accelerometer.bias;
  CHECK(r.filter_config.initial.accel.bias == Vector3(accel_imu.y(), accel_imu.x(), -accel_imu.z()));
  // The unreadable candidate is no suggestion; the readable one is held with its priors.
  REQUIRE(r.candidates.size() == 1);
  CHECK(r.candidates[0].path == kTacticalConfig);
  CalibrationConfig tactical;
  io::load_calibration_config(kTacticalConfig, tactical);
  CHECK(r.candidates[0].config.prior.gyro.bias == tactical.prior.gyro.bias);
}

TEST_CASE("sources: the IMU in b with the spike replaced by its neighbours' mean, the read-ahead by the CPUs",
          "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string frd = simulate(dir, "frd", "y,x,-z");
  const std::string imu_csv = dir.file("frd/imu.csv");
  constexpr std::size_t kRow = 2000;  // at rest (the first dwell is 30 s)
  add_to_field(imu_csv, kRow, 1, kSpike);  // column 1: the IMU's dtheta_x, b's dtheta_y
  const std::vector<std::string> lines = lines_of(read_text(imu_csv));

  const PreparedCalibration run = prepare_calibration(request_for(frd));
  CalibrationSources sources(run);
  REQUIRE(sources.glitches().size() == 1);
  const auto* spike = std::get_if<ImuSpike>(&sources.glitches()[0]);
  REQUIRE(spike != nullptr);
  CHECK(spike->index == kRow);
  CHECK(spike->channel == 1);  // b's dtheta_y
  CHECK(sources.imu_read_ahead() == prefetch_imu());
  CHECK(sources.reference_read_ahead() == prefetch_reference());
  REQUIRE(sources.reference() != nullptr);
  CHECK(count_samples(sources.imu()) == lines.size() - 1);

  // Row k of the file is (t, IMU dtheta x y z, IMU dv x y z); b's components are (y, x, -z).
  const auto b_sample = [&](std::size_t row) {
    const std::vector<double> f = fields_of(lines.at(row + 1));
    return std::pair<Vector3, Vector3>{Vector3(f[2], f[1], -f[3]), Vector3(f[5], f[4], -f[6])};
  };
  const ImuSample unchanged = sample_at(sources.imu(), kRow - 5);
  CHECK((unchanged.dtheta - b_sample(kRow - 5).first).norm() <= kParseRoundOff * b_sample(kRow - 5).first.norm());
  CHECK((unchanged.dv - b_sample(kRow - 5).second).norm() <= kParseRoundOff * b_sample(kRow - 5).second.norm());
  const ImuSample repaired = sample_at(sources.imu(), kRow);
  const double mean = 0.5 * (b_sample(kRow - 1).first.y() + b_sample(kRow + 1).first.y());
  CHECK(std::abs(repaired.dtheta.y() - mean) <= kParseRoundOff * std::abs(mean));
  CHECK(std::abs(repaired.dtheta.x() - b_sample(kRow).first.x()) <= kParseRoundOff * std::abs(b_sample(kRow).first.x()));

  const std::string none = simulate(dir, "none", "", true);
  CalibrationSources without(prepare_calibration(request_for(none)));
  CHECK(without.reference() == nullptr);
  CHECK_FALSE(without.reference_read_ahead());
  CHECK(without.glitches().empty());
}

TEST_CASE("estimate: a recorded reference and the self-alignment at rest, each within its sigma of the truth",
          "[runs][stages]") {
  const TemporaryDirectory dir;
  for (const bool no_reference : {false, true}) {
    const std::string name = no_reference ? "none" : "recorded";
    const std::string run_path = simulate(dir, name, "", no_reference);
    const PreparedCalibration run = prepare_calibration(request_for(run_path));
    CalibrationSources sources(run);
    std::size_t records = 0;
    const CalibrationEstimate e = estimate_calibration(run, sources, [&](const HistoryRecord&) { ++records; });
    INFO(name);
    CHECK(records > 0);
    CHECK(e.result.converged);
    CHECK(e.alignment.has_value() == no_reference);
    if (no_reference) {
      // The reported config is the one the filter ran with: velocity only, the alignment's attitude prior.
      CHECK(e.config.observe == Observation::velocity);
      CHECK(e.config.prior.attitude_sigma_n == e.alignment->attitude_sigma_n);
      continue;  // without a reference the installation is known relative to the other triad only
    }
    CHECK(e.config.prior.attitude_sigma_n == run.config.prior.attitude_sigma_n);
    const ImuParameters truth = io::load_imu_parameters(dir.file(name + "/truth.json"));
    const TriadParamVector z_gyro = (pack(e.result.estimate.gyro) - pack(truth.gyro)).cwiseQuotient(pack(e.result.sigma.gyro));
    const TriadParamVector z_accel =
        (pack(e.result.estimate.accelerometer) - pack(truth.accelerometer)).cwiseQuotient(pack(e.result.sigma.accelerometer));
    CHECK(z_gyro.cwiseAbs().maxCoeff() < kTruthSigma);
    CHECK(z_accel.cwiseAbs().maxCoeff() < kTruthSigma);
  }
}

TEST_CASE("estimate: a failed filter names the candidate config whose priors fit, without reading it again",
          "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string run_path = simulate(dir, "tactical", "", false, kTacticalImu);
  // A copy of the shipped config as the candidate, removed before the estimate: the hint comes from
  // what prepare read.
  write_text(dir.file("candidate.json"), read_text(kTacticalConfig));
  CalibrateRequest request = request_for(run_path);
  request.candidate_configs = {dir.file("candidate.json")};
  const PreparedCalibration run = prepare_calibration(request);
  std::filesystem::remove(dir.file("candidate.json"));
  CalibrationSources sources(run);
  try {
    (void)estimate_calibration(run, sources, nullptr);
    FAIL("the tactical-grade IMU converged with the navigation-grade priors");
  } catch (const io::InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains(run_path + ": calibration failed, nothing written"));
    CHECK_THAT(e.what(), Catch::Contains("try --config " + dir.file("candidate.json")));
  }
}

TEST_CASE("estimate: a reference that ends before the IMU data is the reference file's fault", "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string run_path = simulate(dir, "cut");
  const std::string reference = dir.file("cut/reference.csv");
  const std::vector<std::string> lines = lines_of(read_text(reference));
  std::string half;
  for (std::size_t k = 0; k < lines.size() / 2; ++k) half += lines[k] + "\n";
  write_text(reference, half);
  const PreparedCalibration run = prepare_calibration(request_for(run_path));
  CalibrationSources sources(run);
  try {
    (void)estimate_calibration(run, sources, nullptr);
    FAIL("a reference covering half the run was accepted");
  } catch (const io::InputError& e) {
    CHECK_THAT(e.what(), Catch::StartsWith(reference + ": "));
  }
}

TEST_CASE("report: the lower-triangular model's states named in the IMU's axes", "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string frd = simulate(dir, "frd", "y,x,-z");
  CalibrateRequest request = request_for(frd);
  request.model = InstallationModel::lower_triangular;
  request.observe = Observation::velocity;
  const PreparedCalibration run = prepare_calibration(request);
  CalibrationSources sources(run);
  CalibrationEstimate estimate = estimate_calibration(run, sources, nullptr);
  const std::vector<std::string> b_names = estimate.result.layout.names();
  std::vector<GlitchReport> reported;
  const CalibrateOutcome outcome =
      report_calibration(run, sources, std::move(estimate), {}, [&](const GlitchReport& g) { reported.push_back(g); });
  const nlohmann::json& j = outcome.json;
  const std::vector<std::string> states = j["covariance"]["states"];
  REQUIRE(states.size() == b_names.size());
  // b's installation entries (1,0), (2,0), (2,1) are the IMU's (0,1), (2,1), (2,0): b row 1 is IMU
  // row 0, b row 2 is IMU row 2 (negated), b column 0 is IMU column 1.
  for (std::size_t i = 0; i < b_names.size(); ++i) {
    if (b_names[i] == "gyro.installation[1][0]") CHECK(states[i] == "gyro.installation[0][1]");
    if (b_names[i] == "gyro.installation[2][0]") CHECK(states[i] == "gyro.installation[2][1]");
    if (b_names[i] == "accelerometer.installation[2][1]") CHECK(states[i] == "accelerometer.installation[2][0]");
    if (b_names[i] == "gyro.bias[0]") CHECK(states[i] == "gyro.bias[1]");
  }
  for (const std::string& name : states) {
    if (name.rfind("gyro.", 0) == 0 || name.rfind("accelerometer.", 0) == 0) CHECK(j["state_estimate"].contains(name));
  }
  // The misalignment directions stay b's, named after the IMU axis along each: b x is IMU y.
  const nlohmann::json& directions = j["observability"]["directions"];
  CHECK(directions[0]["name"] == "common misalignment y");
  CHECK(directions[1]["name"] == "common misalignment x");
  CHECK(directions[2]["name"] == "common misalignment z");
  CHECK(j["run"]["parameter_axes"] == "imu");
  CHECK(j["glitches"].empty());
  CHECK(reported.empty());
}

TEST_CASE("outputs: the history's states in the IMU's axes, named and valued as the result's", "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string frd = simulate(dir, "frd", "y,x,-z");
  // The lower-triangular model renames its states (not the same set in the IMU's axes); the full
  // model permutes them (the same names, other rows).
  for (const InstallationModel model : {InstallationModel::lower_triangular, InstallationModel::full}) {
    CalibrateRequest request = request_for(frd);
    request.model = model;
    request.observe = Observation::velocity;
    request.history = dir.file("history.csv");
    const CalibrateOutcome outcome = calibrate_run(request);
    const nlohmann::json& j = outcome.json;
    const std::vector<std::string> states = j["covariance"]["states"];
    const std::vector<std::string> lines = lines_of(read_text(dir.file("history.csv")));
    REQUIRE(lines.size() > 2);
    std::vector<std::string> header;
    std::istringstream in(lines.front());
    for (std::string field; std::getline(in, field, ',');) header.push_back(field);
    REQUIRE(header.size() == 2 + 2 * states.size());
    const std::vector<double> last = fields_of(lines.back());
    REQUIRE(last.size() == header.size());
    for (std::size_t r = 0; r < states.size(); ++r) {
      CHECK(header[2 + r] == states[r]);
      CHECK(header[2 + states.size() + r] == states[r] + ".sigma");
      // The last record is the final estimate (the end of the last pass): the same value and sign
      // as the result's state, and the result's sigma.
      const double sigma = std::sqrt(j["covariance"]["matrix"][r][r].get<double>());
      CHECK(last[2 + states.size() + r] == Approx(sigma).epsilon(kParseRoundOff * 10));
      if (j["state_estimate"].contains(states[r])) {
        const double value = j["state_estimate"][states[r]].get<double>();
        CHECK(last[2 + r] == Approx(value).epsilon(kParseRoundOff * 10).margin(1e-300));
      }
    }
  }
}

TEST_CASE("report: the scan's glitches first, the resets after them, the outputs written at the commit only",
          "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string run_path = simulate(dir, "spiked");
  add_to_field(dir.file("spiked/imu.csv"), 2000, 4, 0.3);  // an accelerometer spike of 0.3 m/s
  const PreparedCalibration run = prepare_calibration(request_for(run_path));
  CalibrationOutputs outputs(dir.file("result.json"), dir.file("history.csv"), "", run.layout.names());
  CalibrationSources sources(run);
  std::vector<GlitchReport> seen;
  const auto on_glitch = [&](const GlitchReport& g) { seen.push_back(g); };
  std::vector<GlitchReport> glitches = report_glitches(sources.glitches(), sources.files(), on_glitch);
  REQUIRE(glitches.size() == 1);
  CHECK(glitches[0].line == 2002);  // data row 2000 after the header
  CHECK(glitches[0].channel == "dv_x");
  CalibrationEstimate estimate = estimate_calibration(run, sources, [&](const HistoryRecord& h) { outputs.history(h); });
  const std::size_t resets = estimate.result.navigation_resets.size();
  const CalibrateOutcome outcome = report_calibration(run, sources, std::move(estimate), std::move(glitches), on_glitch);
  CHECK(seen.size() == 1 + resets);
  REQUIRE(outcome.json["glitches"].size() == 1 + resets);
  CHECK(outcome.json["glitches"][0]["line"] == 2002);
  CHECK(outcome.json["glitches"][0]["action"] == "replaced");
  CHECK_FALSE(std::filesystem::exists(dir.file("result.json")));
  CHECK_FALSE(std::filesystem::exists(dir.file("history.csv")));
  outputs.commit(outcome.json);
  CHECK(read_text(dir.file("result.json")) == io::dump_json(outcome.json));
  CHECK(lines_of(read_text(dir.file("history.csv"))).size() > 1);
}

TEST_CASE("calibrate_run: a failed run leaves no output behind", "[runs][stages]") {
  const TemporaryDirectory dir;
  const std::string run_path = simulate(dir, "tactical", "", false, kTacticalImu);
  CalibrateRequest request = request_for(run_path);
  request.out = dir.file("result.json");
  request.history = dir.file("history.csv");
  CHECK_THROWS_AS(calibrate_run(request), io::InputError);
  std::vector<std::string> left;
  for (const auto& entry : std::filesystem::directory_iterator(dir.file(""))) left.push_back(entry.path().filename());
  CHECK(left == std::vector<std::string>{"tactical"});
}

namespace {

// Replaces data row `row` (0-based; line row + 2) of a CSV file by `line`.
void replace_row(const std::string& path, std::size_t row, const std::string& line) {
  std::vector<std::string> lines = lines_of(read_text(path));
  lines.at(row + 1) = line;
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  write_text(path, text);
}

// The InputError of the serial stages (the scan before the passes), "" if none.
std::string serial_error(const CalibrateRequest& request) {
  try {
    const PreparedCalibration run = prepare_calibration(request);
    CalibrationSources sources(run);
    (void)estimate_calibration(run, sources, nullptr);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

// The InputError of calibrate_run (the passes beside the scan given two CPUs), "" if none.
std::string run_error(const CalibrateRequest& request) {
  try {
    (void)calibrate_run(request);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("estimate beside the scan: the serial result bit for bit, passes made again after glitches",
          "[runs][stages]") {
  if (!prefetch_imu()) {
    WARN("one usable CPU: the scan runs before the passes only");
    return;
  }
  const TemporaryDirectory dir;
  const std::string clean = simulate(dir, "clean");
  const std::string spiked = simulate(dir, "spiked");
  add_to_field(dir.file("spiked/imu.csv"), 2000, 4, 0.3);  // an accelerometer spike of 0.3 m/s
  for (const std::string& run_path : {clean, spiked}) {
    const PreparedCalibration run = prepare_calibration(request_for(run_path));
    std::vector<HistoryRecord> serial_history;
    CalibrationSources serial(run);
    const bool clean_run = serial.glitches().empty();
    const CalibrationEstimate expected =
        estimate_calibration(run, serial, [&](const HistoryRecord& h) { serial_history.push_back(h); });
    INFO(run_path);
    for (const bool history_wanted : {false, true}) {
      CalibrationSources beside(run, ScanOrder::beside_the_passes);
      REQUIRE(beside.scan_pending());
      std::vector<HistoryRecord> history;
      const auto on_history = [&](const HistoryRecord& h) { history.push_back(h); };
      bool read_again = true;
      std::optional<CalibrationEstimate> estimate = estimate_beside_scan(run, beside, history_wanted, on_history, read_again);
      CHECK_FALSE(read_again);
      CHECK(beside.glitches().size() == serial.glitches().size());
      CHECK(estimate.has_value() == clean_run);
      if (!estimate) {
        CHECK(history.size() == (history_wanted ? 0 : serial_history.size()));  // none from the passes dropped
        history.clear();
        estimate = estimate_calibration(run, beside, on_history);  // the repaired streams
      }
      // The same samples in the same order: the same numbers, bit for bit.
      CHECK(estimate->result.state_estimate == expected.result.state_estimate);
      CHECK(estimate->result.covariance == expected.result.covariance);
      CHECK(estimate->result.passes.size() == expected.result.passes.size());
      REQUIRE(history.size() == serial_history.size());
      for (std::size_t k = 0; k < history.size(); ++k) {
        CHECK(history[k].t == serial_history[k].t);
        CHECK(history[k].estimate == serial_history[k].estimate);
      }
    }
  }
}

TEST_CASE("calibrate_run beside the scan: the serial stages' errors, the scan's before the filter's",
          "[runs][stages]") {
  const TemporaryDirectory dir;
  // A malformed IMU row late and a malformed reference row early: the serial reads, the reference
  // alongside the IMU, meet the reference's first.
  const std::string csv = simulate(dir, "csv");
  replace_row(dir.file("csv/imu.csv"), 20000, "200.01,x,0,0,0,0,0");
  replace_row(dir.file("csv/reference.csv"), 100, "1.0,1,0,0");
  // A gyro increment beyond the range (2000 rad/s over 0.01 s) and a reference that ends halfway:
  // the range error of the scan, not the coverage error of the filter.
  const std::string range = simulate(dir, "range");
  add_to_field(dir.file("range/imu.csv"), 3000, 1, 20.0);
  const std::vector<std::string> reference = lines_of(read_text(dir.file("range/reference.csv")));
  std::string half;
  for (std::size_t k = 0; k < reference.size() / 2; ++k) half += reference[k] + "\n";
  write_text(dir.file("range/reference.csv"), half);
  // The reference that ends halfway alone: the filter's error.
  const std::string cut = simulate(dir, "cut");
  write_text(dir.file("cut/reference.csv"), half);
  for (const std::string& run_path : {csv, range, cut}) {
    const std::string expected = serial_error(request_for(run_path));
    INFO(run_path << ": " << expected);
    REQUIRE_FALSE(expected.empty());
    CHECK(run_error(request_for(run_path)) == expected);
  }
  CHECK_THAT(serial_error(request_for(csv)), Catch::StartsWith(dir.file("csv/reference.csv")));
  CHECK_THAT(serial_error(request_for(range)), Catch::Contains("imu_range"));
  CHECK_THAT(serial_error(request_for(cut)), Catch::StartsWith(dir.file("cut/reference.csv")));
  if (prefetch_imu()) {
    const PreparedCalibration run = prepare_calibration(request_for(csv));
    CalibrationSources beside(run, ScanOrder::beside_the_passes);
    bool read_again = false;
    CHECK_FALSE(estimate_beside_scan(run, beside, false, [](const HistoryRecord&) {}, read_again).has_value());
    CHECK(read_again);  // after a CSV error the files are read again the serial way
  }
}
