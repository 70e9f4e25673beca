#include "sinscal/report/report.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <array>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>

#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/temperature_states.hpp"
#include "sinscal/filter/table_lever_arm.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_result.hpp"
#include "sinscal/io/engineering_units.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/reference_csv.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/unit_strings.hpp"
#include "sinscal/report/budget_json.hpp"

namespace sinscal::report {

namespace assets {
std::string_view chart_js();
std::string_view report_js();
std::string_view report_css();
}  // namespace assets

namespace {

using nlohmann::json;

constexpr double kCoverageFactor = 2.0;            // expanded uncertainty U = k sigma (GUM, JCGM 100:2008 sect. 6)
constexpr std::size_t kMaxSeriesPoints = 1500;     // points per figure series (legible on A4, small files)
constexpr int kFigureDigits = 5;                   // significant digits of a plotted coordinate
constexpr double kTimelineInterval = 1.0;          // the table's rate from reference rows this far apart [s]
constexpr double kTurningRate = 0.1 * units::kDeg;  // the table turns above this rate [rad/s] (as rest detection)
constexpr double kNisBandProbability = 0.95;        // two-sided band of a mean NIS per dof
constexpr double kArcmin = units::kDeg / 60.0;      // [rad]
constexpr double kSecondsPerHour = 3600.0;
constexpr std::array<double, 5> kBudgetTableHours = {0.25, 1.0, 8.0, 24.0, 48.0};

// ---------------------------------------------------------------------------------------------
// Text and numbers.

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// A number for a table: 4 significant digits, fixed or scientific as the size needs.
std::string num(double x) {
  if (!std::isfinite(x)) return "-";
  if (x == 0.0) return "0";
  const double a = std::abs(x);
  if (a >= 1e-3 && a < 1e6) return io::format_significant(x, 4);
  std::ostringstream s;
  s.precision(3);
  s << std::scientific << x;
  return s.str();
}

/// JSON for a <script type="application/json"> block: "</" cannot close the element.
std::string script_json(const json& value) {
  std::string text = value.dump();
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') {
      out += "<\\/";
      ++i;
    } else {
      out += text[i];
    }
  }
  return out;
}

/// SHA-256 of a file (FIPS 180-4, OpenSSL's EVP interface), lower-case hex.
std::string sha256_of_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) io::throw_input_error(path, "", "cannot open the file");
  EVP_MD_CTX* context = EVP_MD_CTX_new();
  if (context == nullptr || EVP_DigestInit_ex(context, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(context);
    throw std::runtime_error("SHA-256: cannot initialise OpenSSL's digest");
  }
  std::array<char, 1 << 16> buffer{};
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const std::streamsize got = in.gcount();
    if (got > 0) EVP_DigestUpdate(context, buffer.data(), static_cast<std::size_t>(got));
  }
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  EVP_DigestFinal_ex(context, digest.data(), &length);
  EVP_MD_CTX_free(context);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < length; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

/// A path named inside a file: as written if it exists (relative to the working directory, where
/// the command that wrote it ran), else beside `beside`.
std::optional<std::string> locate(const std::string& path, const std::string& beside) {
  namespace fs = std::filesystem;
  if (path.empty()) return std::nullopt;
  std::error_code error;
  if (fs::is_regular_file(path, error)) return path;
  const fs::path next = fs::path(beside).parent_path() / fs::path(path).filename();
  if (fs::is_regular_file(next, error)) return next.string();
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// States: their quantity (unit) by name, from the layouts calibrate can build.

class StateQuantities {
 public:
  StateQuantities() {
    for (const InstallationModel model : {InstallationModel::full, InstallationModel::misalignment,
                                          InstallationModel::lower_triangular, InstallationModel::gyro_full_accel_lower}) {
      StateLayout layout(model);
      if (model == InstallationModel::full) {
        ImuExtraTerms all;
        all.size_effect = all.quadratic_scale_factor = all.g_sensitivity = all.time_offset = true;
        add_imu_extra_groups(layout, all, ImuExtraSigma{}, ImuExtraErrors{});
        add_table_lever_arm_group(layout, ImuExtraSigma{}.table_lever_arm, Vector3::Zero());
      }
      for (std::size_t i = 0; i < layout.names().size(); ++i) quantity_.emplace(layout.names()[i], layout.quantities()[i]);
    }
    // The optional model terms and the temperature coefficients in a layout of their own (with the
    // others it would exceed kMaxStates).
    StateLayout nonlinear(InstallationModel::full);
    ImuExtraTerms terms;
    terms.scale_factor_asymmetry = terms.rate_scale_factor = terms.cubic_scale_factor = terms.cross_coupling = true;
    add_imu_extra_groups(nonlinear, terms, ImuExtraSigma{}, ImuExtraErrors{});
    add_temperature_groups(nonlinear, TemperatureSettings{});
    for (std::size_t i = 0; i < nonlinear.names().size(); ++i) quantity_.emplace(nonlinear.names()[i], nonlinear.quantities()[i]);
  }
  std::optional<Quantity> of(const std::string& name) const {
    const auto it = quantity_.find(name);
    if (it == quantity_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::map<std::string, Quantity> quantity_;
};

io::Dimension dimension_of(Quantity quantity) {
  switch (quantity) {
    case Quantity::attitude:
    case Quantity::installation: return io::Dimension::angle;
    case Quantity::velocity: return io::Dimension::velocity;
    case Quantity::gyro_bias: return io::Dimension::angular_rate;
    case Quantity::accelerometer_bias: return io::Dimension::acceleration;
    case Quantity::scale_factor: return io::Dimension::dimensionless;
    case Quantity::lever_arm: return io::Dimension::length;
    case Quantity::quadratic_scale_factor: return io::Dimension::quadratic_scale_factor;
    case Quantity::g_sensitivity: return io::Dimension::g_sensitivity;
    case Quantity::time_offset: return io::Dimension::time;
    case Quantity::rate_scale_factor: return io::Dimension::rate_scale_factor;
    case Quantity::cubic_scale_factor: return io::Dimension::cubic_scale_factor;
    // Per degC: a bound is read in the parameter's own dimension (e.g. "0.01 deg/h" per degC).
    case Quantity::gyro_bias_per_degc: return io::Dimension::angular_rate;
    case Quantity::accelerometer_bias_per_degc: return io::Dimension::acceleration;
    case Quantity::scale_factor_per_degc: return io::Dimension::dimensionless;
  }
  return io::Dimension::angle;
}

/// The group of a state name: the name up to its first '['.
std::string group_of(const std::string& name) { return name.substr(0, name.find('[')); }

// ---------------------------------------------------------------------------------------------
// The result.

struct StateRow {
  std::string name;
  Quantity quantity = Quantity::installation;
  double estimate = 0.0;  // SI
  double sigma = 0.0;     // SI
};

struct Result {
  std::string path;
  json doc;
  std::vector<std::string> names;      // covariance states
  std::vector<double> variance;        // diagonal
  std::vector<StateRow> parameters;    // the parameter states in order
};

Result read_result(const std::string& path, const StateQuantities& quantities) {
  Result r;
  r.path = path;
  r.doc = io::load_json_file(path);
  const io::JsonView root(r.doc, path);
  if (const std::optional<io::JsonView> format = root.find("format")) {
    if (format->string() != "sinscal-calibration") format->fail_expected("\"sinscal-calibration\"");
  }
  const io::JsonView covariance = root.at("covariance");
  const io::JsonView states = covariance.at("states");
  const io::JsonView matrix = covariance.at("matrix");
  if (matrix.size() != states.size()) matrix.fail_expected(std::to_string(states.size()) + " rows");
  const std::optional<io::JsonView> estimates = root.find("state_estimate");
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::string name = states.at(i).string();
    r.names.push_back(name);
    const io::JsonView row = matrix.at(i);
    if (row.size() != states.size()) row.fail_expected(std::to_string(states.size()) + " numbers");
    const double variance = row.at(i).number();
    r.variance.push_back(variance);
    const std::optional<Quantity> quantity = quantities.of(name);
    if (!quantity) states.at(i).fail("unknown state name \"" + name + "\" (docs/formats.md section 5)");
    if (*quantity == Quantity::attitude || *quantity == Quantity::velocity) continue;
    StateRow s;
    s.name = name;
    s.quantity = *quantity;
    s.sigma = std::sqrt(std::max(variance, 0.0));
    if (estimates) {
      if (const std::optional<io::JsonView> e = estimates->find(name)) s.estimate = e->number();
    }
    r.parameters.push_back(s);
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// Figures (drawn by assets/report.js with Chart.js).

struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
  std::string kind = "line";  // "line", "points", "step"
  bool dashed = false;
};

struct Figure {
  std::string id;
  std::string title;
  std::string x_label;
  std::string y_label;
  bool x_log = false;
  bool y_log = false;
  bool x_integer = false;  // ticks at whole numbers only (passes)
  std::vector<Series> series;
  std::vector<std::string> y_categories;  // a category axis (the time line), empty: numbers
};

/// A coordinate rounded to kFigureDigits significant digits: a figure needs no more, and the page's
/// data shrink threefold (the shortest decimal of the rounded double is short).
double figure_number(double x) {
  if (x == 0.0 || !std::isfinite(x)) return x;
  const double scale = std::pow(10.0, kFigureDigits - 1 - static_cast<int>(std::floor(std::log10(std::abs(x)))));
  return std::round(x * scale) / scale;
}

json figure_numbers(const std::vector<double>& values) {
  json out = json::array();
  for (const double v : values) out.push_back(figure_number(v));
  return out;
}

json figure_json(const Figure& f) {
  json series = json::array();
  for (const Series& s : f.series) {
    series.push_back({{"label", s.label}, {"x", figure_numbers(s.x)}, {"y", figure_numbers(s.y)}, {"kind", s.kind},
                      {"dashed", s.dashed}});
  }
  json j = {{"id", f.id},           {"title", f.title}, {"x_label", f.x_label}, {"y_label", f.y_label},
            {"x_log", f.x_log},     {"y_log", f.y_log}, {"series", series}};
  if (!f.y_categories.empty()) j["y_categories"] = f.y_categories;
  if (f.x_integer) j["x_integer"] = true;
  return j;
}

class Page {
 public:
  void add(const std::string& html) { body_ += html; }
  /// A figure's place on the page; the figure itself goes to the page's data.
  void figure(Figure f, const std::string& caption) {
    f.id = "figure-" + f.id;  // apart from the sections' ids
    body_ += "<figure class=\"chart\"><div class=\"canvas-box\"><canvas id=\"" + escape(f.id) +
             "\" role=\"img\" aria-label=\"" + escape(f.title) + "\"></canvas></div><figcaption>" + caption +
             "</figcaption></figure>\n";
    figures_.push_back(figure_json(f));
  }
  const std::string& body() const { return body_; }
  const json& figures() const { return figures_; }

 private:
  std::string body_;
  json figures_ = json::array();
};

/// Every k-th index so that at most kMaxSeriesPoints remain (and the last one).
std::vector<std::size_t> thinned(std::size_t count) {
  std::vector<std::size_t> keep;
  if (count == 0) return keep;
  const std::size_t step = std::max<std::size_t>(1, (count + kMaxSeriesPoints - 1) / kMaxSeriesPoints);
  for (std::size_t i = 0; i < count; i += step) keep.push_back(i);
  if (keep.back() != count - 1) keep.push_back(count - 1);
  return keep;
}

std::string table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                  const std::string& css_class = "") {
  std::string h = "<table" + (css_class.empty() ? std::string() : " class=\"" + css_class + "\"") + ">";
  if (!header.empty()) {
    h += "<thead><tr>";
    for (const std::string& cell : header) h += "<th>" + cell + "</th>";
    h += "</tr></thead>";
  }
  h += "<tbody>\n";
  for (const std::vector<std::string>& row : rows) {
    h += "<tr>";
    for (const std::string& cell : row) h += "<td>" + cell + "</td>";
    h += "</tr>\n";
  }
  return h + "</tbody></table>\n";
}

// ---------------------------------------------------------------------------------------------
// History CSV.

struct History {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
  }
};

/// A CSV of numbers whose header starts with `first_columns` (`what` names the file's kind in errors).
History read_numeric_csv(const std::string& path, const std::vector<std::string>& first_columns, const std::string& what) {
  std::ifstream in(path);
  if (!in) io::throw_input_error(path, "", "cannot open the file");
  History h;
  std::string line;
  std::string expected;
  for (const std::string& column : first_columns) expected += (expected.empty() ? "" : ",") + column;
  if (!std::getline(in, line)) io::throw_input_error(path, "line 1", "expected a header starting with " + expected + " (" + what + ")");
  std::stringstream header(line);
  for (std::string cell; std::getline(header, cell, ',');) h.columns.push_back(cell);
  if (h.columns.size() < first_columns.size() ||
      !std::equal(first_columns.begin(), first_columns.end(), h.columns.begin())) {
    io::throw_input_error(path, "line 1", "expected a header starting with " + expected + " (" + what + ")");
  }
  std::size_t number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    std::vector<double> row;
    row.reserve(h.columns.size());
    const char* p = line.c_str();
    const char* end = p + line.size();
    while (p <= end) {
      char* next = nullptr;
      const double v = std::strtod(p, &next);
      if (next == p || !std::isfinite(v)) {
        io::throw_input_error(path, "line " + std::to_string(number),
                              "column " + std::to_string(row.size() + 1) + ": expected a finite number");
      }
      row.push_back(v);
      p = next;
      if (p == end) break;
      if (*p != ',') io::throw_input_error(path, "line " + std::to_string(number), "expected ',' between numbers");
      ++p;
    }
    if (row.size() != h.columns.size()) {
      io::throw_input_error(path, "line " + std::to_string(number),
                            "expected " + std::to_string(h.columns.size()) + " columns, got " + std::to_string(row.size()));
    }
    h.rows.push_back(std::move(row));
  }
  if (h.rows.empty()) io::throw_input_error(path, "", "expected at least one row after the header");
  return h;
}

// ---------------------------------------------------------------------------------------------
// Sections.

struct Context {
  const ReportRequest& request;
  const StateQuantities& quantities;
  Result result;
  std::optional<io::RunManifest> manifest;
  std::string manifest_path;
  BudgetInputs budget_inputs;
  NavigationBudgetConfig budget_config;
  std::vector<NavigationSigma> budget;
  std::vector<NavigationSigma> budget_along;  // along request.trajectory_path (empty: none given)
  Page page;
};

std::string unit_of(Quantity q) { return io::engineering_unit(q).name; }
double in_unit(double si, Quantity q) { return si / io::engineering_unit(q).si_per_unit; }

void identification_section(Context& c, const std::optional<json>& spec) {
  const json& r = c.result.doc;
  const json& run = r.value("run", json::object());
  const json& settings = r.value("settings", json::object());
  std::vector<std::vector<std::string>> rows;
  const auto row = [&rows](const std::string& what, const std::string& value) { rows.push_back({what, value}); };
  if (spec && spec->contains("unit") && (*spec)["unit"].is_object()) {
    for (const auto& [key, value] : (*spec)["unit"].items()) row("IMU " + escape(key), escape(value.is_string() ? value.get<std::string>() : value.dump()));
  }
  if (c.manifest) {
    std::string description;
    try {
      const json m = io::load_json_file(c.manifest_path);
      description = m.value("description", std::string());
    } catch (const io::InputError&) {
    }
    if (!description.empty()) row("run description", escape(description));
  }
  row("run manifest", escape(run.value("manifest", std::string("-"))));
  row("IMU data", escape(run.value("imu", std::string("-"))) + (settings.contains("imu_rate_hz") ? ", " + num(settings["imu_rate_hz"].get<double>()) + " Hz" : ""));
  if (run.contains("t_start") && run.contains("t_end")) {
    row("time span", num(run["t_start"].get<double>()) + " s to " + num(run["t_end"].get<double>()) + " s (" +
                         num((run["t_end"].get<double>() - run["t_start"].get<double>()) / 60.0) + " min), " +
                         std::to_string(run.value("samples", 0)) + " samples");
  }
  const json& reference = r.value("reference", json::object());
  std::string table_text = "reference attitude: " + escape(reference.value("kind", std::string("quaternion")));
  if (reference.value("kind", std::string()) != "none") table_text += ", " + escape(run.value("reference", std::string("-")));
  if (settings.contains("turntable")) table_text += "; gimbal geometry " + escape(settings["turntable"].dump());
  row("table", table_text);
  const double lat = c.budget_inputs.site.position.latitude / units::kDeg;
  row("site", "latitude " + io::format_fixed(lat, 6) + " deg, longitude " +
                  io::format_fixed(c.budget_inputs.site.position.longitude / units::kDeg, 6) + " deg, height " +
                  num(c.budget_inputs.site.position.height) + " m, gravity " +
                  (c.budget_inputs.site.gravity.surveyed_gravity ? num(*c.budget_inputs.site.gravity.surveyed_gravity) + " m/s^2 (surveyed)"
                                                                 : std::string("normal gravity (WGS-84)")));
  if (run.contains("temperature_c")) {
    const json& t = run["temperature_c"];
    row("temperature", num(t.value("mean", 0.0)) + " degC (min " + num(t.value("min", 0.0)) + ", max " +
                           num(t.value("max", 0.0)) + ")");
  } else {
    row("temperature", "not recorded (no temp_c column)");
  }
  row("calibration", "observe " + escape(settings.value("observe", std::string("-"))) + ", model " +
                         escape(settings.value("model", std::string("-"))) + ", " +
                         std::to_string(r.value("pass_count", 0)) + " passes, " +
                         (r.value("converged", false) ? "converged" : "<strong>not converged</strong>"));
  row("software", "sinscal " + escape(c.request.software_version));
  c.page.add("<section id=\"identification\"><h2>1. Identification</h2>\n" + table({}, rows, "identification"));

  // Inputs and their checksums.
  std::vector<std::vector<std::string>> files;
  const auto add_file = [&files](const std::string& what, const std::optional<std::string>& path) {
    if (!path) return;
    files.push_back({what, "<code>" + escape(*path) + "</code>", "<code class=\"hash\">" + sha256_of_file(*path) + "</code>"});
  };
  add_file("result", c.request.result_path);
  if (!c.request.history_path.empty()) add_file("history", c.request.history_path);
  if (!c.request.noise_path.empty()) add_file("noise", c.request.noise_path);
  if (!c.request.allan_path.empty()) add_file("Allan curves", c.request.allan_path);
  if (!c.request.spec_path.empty()) add_file("limits", c.request.spec_path);
  if (c.manifest) {
    add_file("run manifest", c.manifest_path);
    add_file("IMU data", c.manifest->imu_path);
    if (!c.manifest->reference_path.empty()) add_file("reference", locate(c.manifest->reference_path, c.manifest_path));
  }
  c.page.add("<h3>Inputs (SHA-256)</h3>\n" + table({"file", "path", "SHA-256"}, files, "files"));
  if (!c.manifest) {
    c.page.add("<p class=\"note\">The run manifest named in the result was not found: the run's data are not checksummed.</p>\n");
  }
  c.page.add("</section>\n");
}

void parameter_section(Context& c) {
  std::vector<std::vector<std::string>> rows;
  for (const StateRow& s : c.result.parameters) {
    rows.push_back({"<code>" + escape(s.name) + "</code>", num(in_unit(s.estimate, s.quantity)),
                    num(in_unit(s.sigma, s.quantity)), num(kCoverageFactor * in_unit(s.sigma, s.quantity)),
                    escape(unit_of(s.quantity))});
  }
  c.page.add("<section id=\"parameters\"><h2>2. Parameters</h2>\n<p>Estimates in state coordinates (docs/formats.md "
             "section 5), 1-sigma from the final covariance and the expanded uncertainty U = k sigma with k = 2 "
             "(about 95 % for a normal distribution).</p>\n" +
             table({"state", "estimate", "1-sigma", "U (k = 2)", "unit"}, rows, "numbers") + "</section>\n");
}

/// The first-order misalignment and non-orthogonal angles of a triad as linear functionals of its
/// installation states (docs/formats.md section 3): [eta x] = (dC - dC^T)/2, S(mu) = (dC + dC^T)/2.
void decomposition_section(Context& c) {
  const json& d = c.result.doc.value("decomposition", json::object());
  std::vector<std::vector<std::string>> rows;
  // covariance of dC entries by name
  const auto variance_of = [&c](const std::string& a, const std::string& b) {
    const auto ia = std::find(c.result.names.begin(), c.result.names.end(), a);
    const auto ib = std::find(c.result.names.begin(), c.result.names.end(), b);
    if (ia == c.result.names.end() || ib == c.result.names.end()) return std::optional<double>();
    const json& M = c.result.doc["covariance"]["matrix"];
    const auto i = static_cast<std::size_t>(ia - c.result.names.begin());
    const auto j = static_cast<std::size_t>(ib - c.result.names.begin());
    return std::optional<double>(M[i][j].get<double>());
  };
  // (row, column) pairs whose half sum (mu) or half difference (eta) is the angle; axis x, y, z.
  const std::array<std::array<int, 4>, 3> pairs = {{{2, 1, 1, 2}, {0, 2, 2, 0}, {1, 0, 0, 1}}};
  for (const char* triad : {"gyro", "accelerometer"}) {
    if (!d.contains(triad)) continue;
    const json& exact = d[triad]["exact"];
    const json& first = d[triad]["first_order"];
    for (const char* kind : {"eta", "mu"}) {
      const bool eta = std::string(kind) == "eta";
      for (int axis = 0; axis < 3; ++axis) {
        const std::array<int, 4>& p = pairs[static_cast<std::size_t>(axis)];
        const std::string a = std::string(triad) + ".installation[" + std::to_string(p[0]) + "][" + std::to_string(p[1]) + "]";
        const std::string b = std::string(triad) + ".installation[" + std::to_string(p[2]) + "][" + std::to_string(p[3]) + "]";
        // sigma^2 of (a -+ b)/2; a state the model does not estimate has zero variance.
        const double sign = eta ? -1.0 : 1.0;
        const double v = 0.25 * (variance_of(a, a).value_or(0.0) + variance_of(b, b).value_or(0.0) +
                                 2.0 * sign * variance_of(a, b).value_or(0.0));
        rows.push_back({triad, std::string(eta ? "misalignment eta_" : "non-orthogonality mu_") + "xyz"[axis],
                        num(exact[kind][static_cast<std::size_t>(axis)].get<double>() / units::kArcsec),
                        num(first[kind][static_cast<std::size_t>(axis)].get<double>() / units::kArcsec),
                        num(std::sqrt(std::max(v, 0.0)) / units::kArcsec)});
      }
      const std::string inf = std::string(kind) + "_inf";
      const std::string l2 = std::string(kind) + "_l2";
      rows.push_back({triad, std::string(kind) + " L-inf / L2",
                      num(exact.value(inf, 0.0) / units::kArcsec) + " / " + num(exact.value(l2, 0.0) / units::kArcsec),
                      num(first.value(inf, 0.0) / units::kArcsec) + " / " + num(first.value(l2, 0.0) / units::kArcsec), ""});
    }
  }
  c.page.add("<section id=\"decomposition\"><h2>3. Decomposition of the installation matrices</h2>\n<p>C = I + dC = R P "
             "(docs/formats.md section 3): misalignment angles eta (the rotation R) and non-orthogonal angles mu (the "
             "symmetric P), in arcsec; the 1-sigma of the first-order angles from the covariance of the installation "
             "states.</p>\n" +
             table({"triad", "angle", "exact (SVD) [arcsec]", "first order [arcsec]", "1-sigma [arcsec]"}, rows, "numbers") + "</section>\n");
}

/// Replay time over all passes of the rows of a CSV whose first columns are t and pass: each
/// pass's t continued after the previous pass's end.
std::vector<double> replay_times(const History& h) {
  std::vector<double> replay_t(h.rows.size());
  double offset = 0.0;
  double pass_start = h.rows[0][0];
  double last_t = h.rows[0][0];
  for (std::size_t k = 0; k < h.rows.size(); ++k) {
    if (k > 0 && h.rows[k][1] != h.rows[k - 1][1]) {
      offset += last_t - pass_start;
      pass_start = h.rows[k][0];
    }
    last_t = h.rows[k][0];
    replay_t[k] = offset + h.rows[k][0] - pass_start;
  }
  return replay_t;
}

void convergence_section(Context& c) {
  c.page.add("<section id=\"convergence\"><h2>4. Convergence</h2>\n");
  if (c.request.history_path.empty()) {
    c.page.add("<p class=\"note\">No history given (<code>--history</code>): no convergence figures.</p></section>\n");
    return;
  }
  const History h = read_numeric_csv(c.request.history_path, {"t", "pass"}, "calibrate --history");
  const std::vector<double> replay_t = replay_times(h);
  const std::vector<std::size_t> keep = thinned(h.rows.size());
  // Groups in state order.
  std::vector<std::string> groups;
  for (const std::string& name : c.result.names) {
    if (std::find(groups.begin(), groups.end(), group_of(name)) == groups.end()) groups.push_back(group_of(name));
  }
  for (const std::string& group : groups) {
    Figure f;
    f.id = "convergence-" + group;
    std::replace(f.id.begin(), f.id.end(), '.', '-');
    std::optional<Quantity> quantity;
    for (const std::string& name : c.result.names) {
      if (group_of(name) != group) continue;
      const int column = h.column(name + ".sigma");
      if (column < 0) io::throw_input_error(c.request.history_path, "line 1", "no column " + name + ".sigma (the history of another run?)");
      quantity = c.quantities.of(name);
      Series s;
      s.label = name.substr(group.size()).empty() ? name : name.substr(group.size());
      for (const std::size_t k : keep) {
        s.x.push_back(replay_t[k] / 60.0);
        s.y.push_back(in_unit(h.rows[k][static_cast<std::size_t>(column)], *quantity));
      }
      f.series.push_back(std::move(s));
    }
    f.title = group + " 1-sigma";
    f.x_label = "replay time over all passes [min]";
    f.y_label = "1-sigma [" + unit_of(*quantity) + "]";
    f.y_log = true;
    c.page.figure(f, "1-sigma of <code>" + escape(group) + "</code> over the passes (log scale).");
  }
  c.page.add("</section>\n");
}

/// Two-sided band of the mean NIS per degree of freedom of `updates` updates with 3 degrees of
/// freedom each: chi-square with 3 updates degrees of freedom over that number (Bar-Shalom, Li &
/// Kirubarajan 2001 sect. 5.4.2).
std::pair<double, double> nis_band(double updates) {
  const double dof = 3.0 * updates;
  const boost::math::chi_squared distribution(dof);
  const double tail = 0.5 * (1.0 - kNisBandProbability);
  return {boost::math::quantile(distribution, tail) / dof, boost::math::quantile(distribution, 1.0 - tail) / dof};
}

/// One point of the running NIS: consecutive rows of the innovations file (one pass) pooled.
struct NisWindow {
  double t = 0.0;            // replay time at the window's end [s]
  std::size_t innovations = 0;
  double nis = 0.0;          // sum over the window
};

/// The windows of one channel: `rows_per_window` consecutive rows of a pass (the last window of a
/// pass may be shorter); windows without innovations are left out.
std::vector<NisWindow> nis_windows(const History& h, const std::vector<double>& replay_t, int count_column,
                                   int nis_column, std::size_t rows_per_window) {
  std::vector<NisWindow> windows;
  NisWindow w;
  std::size_t rows = 0;
  const auto close = [&]() {
    if (w.innovations > 0) windows.push_back(w);
    w = NisWindow{};
    rows = 0;
  };
  for (std::size_t k = 0; k < h.rows.size(); ++k) {
    if (k > 0 && h.rows[k][1] != h.rows[k - 1][1]) close();
    w.innovations += static_cast<std::size_t>(h.rows[k][static_cast<std::size_t>(count_column)]);
    w.nis += h.rows[k][static_cast<std::size_t>(nis_column)];
    w.t = replay_t[k];
    if (++rows == rows_per_window) close();
  }
  close();
  return windows;
}

/// The running NIS of one channel against its band: a figure, and the share of windows inside.
void running_nis_figure(Context& c, const History& h, const std::vector<double>& replay_t, const std::string& channel) {
  const int count_column = h.column(channel + "_innovations");
  const int nis_column = h.column(channel + "_nis");
  if (count_column < 0 || nis_column < 0) {
    io::throw_input_error(c.request.innovations_path, "line 1", "no column " + channel + "_innovations or " + channel + "_nis");
  }
  const std::size_t rows_per_window = std::max<std::size_t>(1, (h.rows.size() + kMaxSeriesPoints - 1) / kMaxSeriesPoints);
  const std::vector<NisWindow> windows = nis_windows(h, replay_t, count_column, nis_column, rows_per_window);
  if (windows.empty()) return;
  Series nis{channel + " NIS / dof", {}, {}, "line", false};  // a thin line: ~1500 windows
  Series lo{"95 % band", {}, {}, "line", true};
  Series hi{"", {}, {}, "line", true};
  std::size_t inside = 0;
  for (const NisWindow& w : windows) {
    const double per_dof = w.nis / (3.0 * static_cast<double>(w.innovations));
    const auto [band_lo, band_hi] = nis_band(static_cast<double>(w.innovations));
    inside += per_dof >= band_lo && per_dof <= band_hi ? 1 : 0;
    for (auto [s, y] : {std::pair<Series*, double>{&nis, std::max(per_dof, 1e-6)}, {&lo, band_lo}, {&hi, band_hi}}) {
      s->x.push_back(w.t / 60.0);
      s->y.push_back(y);
    }
  }
  Figure f;
  f.id = "running-nis-" + channel;
  f.title = channel + " innovations: running NIS per degree of freedom";
  f.x_label = "replay time over all passes [min]";
  f.y_label = "NIS / dof";
  f.y_log = true;
  f.series = {nis, lo, hi};
  c.page.figure(f, "Running NIS of the " + channel + " innovations (accepted or not) over windows of " +
                       std::to_string(rows_per_window) + " row(s) of the innovations file, against the two-sided 95 % "
                       "band of a consistent filter (dashed): " + num(100.0 * static_cast<double>(inside) /
                       static_cast<double>(windows.size())) + " % of the " + std::to_string(windows.size()) +
                       " windows inside.");
}

/// Innovations over time (calibrate --innovations, docs/formats.md): the running NIS of each channel.
void innovations_over_time(Context& c) {
  c.page.add("<h3>Innovations over time</h3>\n");
  if (c.request.innovations_path.empty()) {
    c.page.add("<p class=\"note\">No innovations file given (<code>--innovations</code>): the consistency per pass "
               "only.</p>\n");
    return;
  }
  const History h = read_numeric_csv(c.request.innovations_path, {"t", "pass"}, "calibrate --innovations");
  const std::vector<double> replay_t = replay_times(h);
  c.page.add("<p>The NIS of N updates of a window summed, over its 3 N degrees of freedom, against the chi-square "
             "band of a consistent filter for that N (Bar-Shalom, Li &amp; Kirubarajan 2001 sect. 5.4.2): about 95 % "
             "of the windows inside; a run of windows above it marks where the model does not fit, windows below it a "
             "filter that assumes more noise than the data hold (in a simulation, the zero-velocity observation's "
             "allowance for table micro-motion, <code>noise.velocity_observation_mps</code>).</p>\n");
  running_nis_figure(c, h, replay_t, "velocity");
  running_nis_figure(c, h, replay_t, "attitude");
}

// One observation channel's mean NIS per pass with its 95 % band (the figure's series).
struct ChannelNis {
  Series nis;
  Series lo;
  Series hi;
  // Adds a pass of the channel; returns its band as the table shows it ("-" without updates).
  std::string add(double pass, const ChannelStatistics& channel) {
    if (channel.updates == 0) return "-";
    nis.x.push_back(pass);
    nis.y.push_back(channel.nis_mean);
    const auto [low, high] = nis_band(static_cast<double>(channel.updates));
    lo.x.push_back(pass); lo.y.push_back(low);
    hi.x.push_back(pass); hi.y.push_back(high);
    return num(low) + " - " + num(high);
  }
};

void consistency_section(Context& c) {
  const json& passes = c.result.doc.value("passes", json::array());
  std::vector<std::vector<std::string>> rows;
  Figure f;
  f.id = "nis-passes";
  f.title = "mean NIS per degree of freedom per pass";
  f.x_label = "pass";
  f.x_integer = true;
  f.y_label = "NIS / dof";
  f.y_log = true;
  ChannelNis velocity{{"velocity NIS / dof", {}, {}, "points", false}, {"velocity 95 % band", {}, {}, "line", true},
                      {"", {}, {}, "line", true}};
  ChannelNis attitude{{"attitude NIS / dof", {}, {}, "points", false}, {"attitude 95 % band", {}, {}, "line", true},
                      {"", {}, {}, "line", true}};
  for (const json& p : passes) {
    const double pass = p.value("pass", 0);
    const ChannelStatistics v = io::pass_channel_from_json(p, "velocity");
    const ChannelStatistics a = io::pass_channel_from_json(p, "attitude");
    const std::string v_band = velocity.add(pass, v);
    const std::string a_band = attitude.add(pass, a);
    rows.push_back({std::to_string(static_cast<int>(pass)), std::to_string(v.updates), std::to_string(v.rejected),
                    num(v.nis_mean), v_band, num(p.value("velocity_nis_per_dof_still", 0.0)),
                    num(p.value("velocity_nis_per_dof_turning", 0.0)), std::to_string(a.updates),
                    std::to_string(a.rejected), num(a.nis_mean), a_band});
  }
  for (Series* s : {&velocity.nis, &attitude.nis, &velocity.lo, &velocity.hi, &attitude.lo, &attitude.hi}) {
    if (!s->x.empty()) f.series.push_back(*s);
  }
  c.page.add("<section id=\"consistency\"><h2>5. Innovations and NIS</h2>\n<p>Mean normalised innovation squared per "
             "degree of freedom of the accepted updates of each pass, against the two-sided 95 % band of a consistent "
             "filter (chi-square with 3 N degrees of freedom over 3 N, N updates). Above 10 in the last pass the result "
             "is refused.</p>\n");
  if (!f.series.empty()) c.page.figure(f, "NIS per pass against the band of a consistent filter (dashed).");
  c.page.add(table({"pass", "velocity updates", "rejected", "NIS/dof", "95 % band", "still", "turning",
                    "attitude updates", "rejected", "NIS/dof", "95 % band"},
                   rows, "numbers"));
  innovations_over_time(c);
  c.page.add("</section>\n");
}

/// Rests and turns of the run as a step series (1 turning, 0 at rest): from the reference attitude
/// (rate above kTurningRate between rows), or from the rest intervals of a run without a reference;
/// `source` says which.
Series motion_series(const Context& c, std::string& source) {
  const json& r = c.result.doc;
  const json& run = r.value("run", json::object());
  const double t0 = run.value("t_start", 0.0);
  const double t1 = run.value("t_end", 0.0);
  Series motion{"table turning (1) / at rest (0)", {}, {}, "step", false};
  const json& reference = r.value("reference", json::object());
  if (reference.contains("rest_intervals")) {
    source = "rest intervals detected in the IMU data (run without a reference)";
    double t = t0;
    for (const json& interval : reference["rest_intervals"]) {
      const double b = interval[0].get<double>();
      const double e = interval[1].get<double>();
      motion.x.push_back(t); motion.y.push_back(1.0);
      motion.x.push_back(b); motion.y.push_back(0.0);
      t = e;
    }
    motion.x.push_back(t); motion.y.push_back(1.0);
    motion.x.push_back(t1); motion.y.push_back(1.0);
  } else if (c.manifest && c.manifest->reference_kind == io::ReferenceKind::quaternion) {
    if (const std::optional<std::string> path = locate(c.manifest->reference_path, c.manifest_path)) {
      source = "rate of the reference attitude above 0.1 deg/s";
      io::ReferenceCsvReader reader(*path);
      ReferenceSample previous;
      ReferenceSample sample;
      bool first = true;
      double state = -1.0;
      // The rate between rows kTimelineInterval apart: over one row, the reference's noise alone
      // (arcsec per 10 ms) comes near the threshold.
      while (reader.next(sample)) {
        if (first) {
          previous = sample;
          first = false;
          continue;
        }
        if (sample.t - previous.t < kTimelineInterval) continue;
        const double angle = 2.0 * std::asin(std::min(1.0, (previous.q_n_b.conjugate() * sample.q_n_b).vec().norm()));
        const double now = angle / (sample.t - previous.t) > kTurningRate ? 1.0 : 0.0;
        if (now != state) {
          motion.x.push_back(previous.t);
          motion.y.push_back(now);
          state = now;
        }
        previous = sample;
      }
      motion.x.push_back(previous.t);
      motion.y.push_back(state < 0.0 ? 0.0 : state);
    }
  }
  return motion;
}

/// Rests and turns, glitches and navigation resets on a time line, and the list of glitches.
void timeline_section(Context& c) {
  const json& r = c.result.doc;
  std::string source;
  Series motion = motion_series(c, source);
  Figure f;
  f.id = "timeline";
  f.title = "rests, turns, glitches and resets";
  f.x_label = "time [min]";
  f.y_label = "";
  f.y_categories = {"at rest", "turning", "glitch / reset"};
  for (double& x : motion.x) x /= 60.0;
  if (!motion.x.empty()) f.series.push_back(motion);
  std::map<std::string, Series> marks;
  std::vector<std::vector<std::string>> rows;
  for (const json& g : r.value("glitches", json::array())) {
    const std::string action = g.value("action", std::string());
    const std::string label = action == "reinitialised" ? "navigation reset" : "glitch (" + g.value("file", std::string()) + ", " + action + ")";
    Series& s = marks.try_emplace(label, Series{label, {}, {}, "points", false}).first->second;
    s.x.push_back(g.value("t", 0.0) / 60.0);
    s.y.push_back(2.0);
    rows.push_back({escape(g.value("file", std::string())), std::to_string(g.value("line", 0)), num(g.value("t", 0.0)),
                    escape(g.value("channel", std::string())), num(g.value("size", 0.0)), escape(action)});
  }
  for (auto& [label, s] : marks) f.series.push_back(s);
  c.page.add("<section id=\"timeline\"><h2>6. Time line</h2>\n");
  if (f.series.empty()) {
    c.page.add("<p class=\"note\">Neither the reference attitude nor rest intervals were found: no time line.</p>\n");
  } else {
    c.page.figure(f, "Rests and turns (" + escape(source.empty() ? std::string("none found") : source) +
                         "), glitches and navigation resets (section 12 of docs/formats.md).");
  }
  if (rows.empty()) {
    c.page.add("<p>No glitch found in the data.</p>\n");
  } else {
    c.page.add(table({"file", "line", "t [s]", "channel", "size (SI)", "action"}, rows, "numbers"));
  }
  c.page.add("</section>\n");
}

void noise_section(Context& c) {
  c.page.add("<section id=\"noise\"><h2>7. Noise</h2>\n");
  if (c.request.noise_path.empty()) {
    c.page.add("<p class=\"note\">No noise analysis given (<code>--noise</code>).</p>\n");
  } else {
    const json n = io::load_json_file(c.request.noise_path);
    const io::JsonView root(n, c.request.noise_path);
    struct Term {
      const char* triad;
      const char* key;
      const char* label;
      const char* unit;
      double si_per_unit;
    };
    const std::array<Term, 6> terms = {{
        {"gyro", "angle_random_walk", "angle random walk", "deg/sqrt(h)", units::kDegPerSqrtHour},
        {"gyro", "bias_instability", "bias instability", "deg/h", units::kDegPerHour},
        {"gyro", "rate_random_walk", "rate random walk", "deg/h/sqrt(h)", units::kDegPerHour / std::sqrt(kSecondsPerHour)},
        {"accelerometer", "velocity_random_walk", "velocity random walk", "ug/sqrt(Hz)", units::kMicroG},
        {"accelerometer", "bias_instability", "bias instability", "ug", units::kMicroG},
        {"accelerometer", "acceleration_random_walk", "acceleration random walk", "ug/sqrt(h)", units::kMicroG / std::sqrt(kSecondsPerHour)},
    }};
    std::vector<std::string> missing;
    for (const json& m : n.value("not_identified", json::array())) missing.push_back(m.get<std::string>());
    std::vector<std::vector<std::string>> rows;
    for (const Term& t : terms) {
      const io::JsonView values = root.at(t.triad).at(t.key);
      std::vector<std::string> row = {std::string(t.triad) + " " + t.label};
      for (std::size_t i = 0; i < 3; ++i) {
        const std::string name = std::string(t.triad) + "." + t.key + "[" + std::to_string(i) + "]";
        const bool bound = std::find(missing.begin(), missing.end(), name) != missing.end();
        row.push_back((bound ? "&lt; " : "") + num(values.at(i).number() / t.si_per_unit));
      }
      row.push_back(t.unit);
      rows.push_back(row);
    }
    c.page.add("<p>Allan-deviation noise terms (docs/noise.md); &lt; marks a term the data cannot determine (an upper "
               "bound).</p>\n" + table({"term", "x", "y", "z", "unit"}, rows, "numbers"));
  }
  if (!c.request.allan_path.empty()) {
    const History a = read_numeric_csv(c.request.allan_path, {"tau_s", "independent_clusters", "relative_sigma"},
                                       "sinscal noise --csv");
    struct Curve {
      const char* triad;
      const char* unit;
      double si_per_unit;
    };
    for (const Curve& curve : {Curve{"gyro", "deg/h", units::kDegPerHour}, Curve{"accelerometer", "ug", units::kMicroG}}) {
      Figure f;
      f.id = std::string("allan-") + curve.triad;
      f.title = std::string(curve.triad) + " Allan deviation";
      f.x_label = "averaging time tau [s]";
      f.y_label = std::string("Allan deviation [") + curve.unit + "]";
      f.x_log = f.y_log = true;
      for (const char axis : {'x', 'y', 'z'}) {
        const int column = a.column(std::string(curve.triad == std::string("gyro") ? "gyro_" : "accelerometer_") + axis);
        if (column < 0) io::throw_input_error(c.request.allan_path, "line 1", std::string("no column for the ") + curve.triad + " " + axis + " axis");
        Series s;
        s.label = std::string(1, axis);
        for (const std::vector<double>& row : a.rows) {
          s.x.push_back(row[0]);
          s.y.push_back(row[static_cast<std::size_t>(column)] / curve.si_per_unit);
        }
        f.series.push_back(std::move(s));
      }
      c.page.figure(f, std::string("Overlapping Allan deviation of the ") + curve.triad + " over the dwells (log-log).");
    }
  } else {
    c.page.add("<p class=\"note\">No Allan curves given (<code>--allan</code>, the <code>sinscal noise --csv</code> file).</p>\n");
  }
  c.page.add("</section>\n");
}


void observability_section(Context& c) {
  const json& o = c.result.doc.value("observability", json::object());
  std::vector<std::vector<std::string>> rows;
  for (const json& d : o.value("directions", json::array())) {
    const std::string name = d.value("name", std::string());
    const std::string verdict = d.value("verdict", std::string());
    const std::optional<Quantity> q = c.quantities.of(name);
    const Quantity quantity = q.value_or(Quantity::installation);  // the misalignment combinations are angles
    rows.push_back({"<code>" + escape(name) + "</code>", num(in_unit(d.value("prior_sigma", 0.0), quantity)),
                    num(in_unit(d.value("posterior_sigma", 0.0), quantity)), escape(unit_of(quantity)),
                    num(d.value("posterior_over_prior", 0.0)),
                    "<span class=\"verdict " + escape(verdict) + "\">" + escape(verdict) + "</span>",
                    escape(d.value("basis", std::string()))});
  }
  c.page.add("<section id=\"observability\"><h2>8. Observability</h2>\n<p>Posterior over prior 1-sigma of every "
             "parameter and of the common and differential misalignment: <em>weak</em> above " +
             num(o.value("weak_above", 0.1)) + ", <em>unobservable</em> above " + num(o.value("unobservable_above", 0.5)) +
             " (docs/observability.md).</p>\n");
  if (o.contains("note")) c.page.add("<p class=\"note\">" + escape(o["note"].get<std::string>()) + "</p>\n");
  c.page.add(table({"direction", "prior 1-sigma", "posterior 1-sigma", "unit", "posterior / prior", "verdict", "basis"},
                   rows, "numbers") +
             "</section>\n");
}

std::optional<std::size_t> budget_index_at(const std::vector<NavigationSigma>& budget, double t) {
  for (std::size_t k = 0; k < budget.size(); ++k) {
    if (std::abs(budget[k].t - t) < 1e-6) return k;
  }
  return std::nullopt;
}

/// One figure's series of the budget along the trajectory (dashed).
Series budget_along_series(const Context& c, const std::string& title, double NavigationSigma::*member, double si_per_unit) {
  Series s;
  s.label = title + " along " + std::filesystem::path(c.request.trajectory_path).filename().string();
  s.dashed = true;
  for (const std::size_t k : thinned(c.budget_along.size())) {
    s.x.push_back(c.budget_along[k].t / kSecondsPerHour);
    s.y.push_back(c.budget_along[k].*member / si_per_unit);
  }
  return s;
}

/// The budget along the request's trajectory at its site (budget_json.hpp budget_along).
std::vector<NavigationSigma> budget_along_trajectory(const Context& c) {
  const TurntableTrajectory trajectory = io::load_trajectory(c.request.trajectory_path);
  NavigationBudgetConfig config = c.budget_config;
  config.site = trajectory.sequence().site;
  config.gravity = trajectory.sequence().gravity;
  return budget_along(config, trajectory, c.budget_inputs, c.request.result_path);
}

/// What the dashed curves are, and the table of the budget along the trajectory.
std::string budget_along_paragraph(const Context& c) {
  std::vector<std::vector<std::string>> rows;
  for (const double hours : kBudgetTableHours) {
    const std::optional<std::size_t> k = budget_index_at(c.budget_along, hours * kSecondsPerHour);
    if (!k) continue;
    const NavigationSigma& b = c.budget_along[*k];
    rows.push_back({num(hours), num(b.position), num(b.velocity), num(b.heading / kArcmin)});
  }
  return "<p>Dashed: along the trajectory <code>" + escape(c.request.trajectory_path) +
         "</code> (its exact kinematics at its site, then at rest in its final attitude; "
         "<code>sinscal navigate RESULT.json --budget --trajectory SEQ.json</code>).</p>\n" +
         table({"t [h]", "position along [m]", "velocity along [m/s]", "heading along [arcmin]"}, rows, "numbers");
}

void budget_section(Context& c) {
  c.page.add("<section id=\"budget\"><h2>9. Navigation budget</h2>\n<p>What the calibration's remaining uncertainty "
             "(its covariance over the 24 parameters) does to free-inertial navigation at rest at the site, level, body "
             "axes East-North-Up, from the true initial attitude, velocity and position, height held: root-mean-square "
             "horizontal errors by linear covariance propagation through the static error model "
             "(docs/navigate.md, <code>sinscal navigate RESULT.json --budget</code>).</p>\n");
  if (!c.budget_along.empty()) c.page.add(budget_along_paragraph(c));
  if (!c.budget_inputs.left_out.empty()) {
    std::string list;
    for (const std::string& name : c.budget_inputs.left_out) list += (list.empty() ? "" : ", ") + name;
    c.page.add("<p class=\"note\">States of the result outside the sensor model of docs/formats.md section 2, left out "
               "of the budget: <code>" + escape(list) + "</code>.</p>\n");
  }
  struct Panel {
    const char* id;
    const char* title;
    const char* unit;
    double si_per_unit;
    double NavigationSigma::*member;
  };
  for (const Panel& p : {Panel{"budget-position", "horizontal position", "m", 1.0, &NavigationSigma::position},
                         Panel{"budget-velocity", "horizontal velocity", "m/s", 1.0, &NavigationSigma::velocity},
                         Panel{"budget-heading", "heading", "arcmin", kArcmin, &NavigationSigma::heading}}) {
    Figure f;
    f.id = p.id;
    f.title = std::string(p.title) + " 1-sigma";
    f.x_label = "time [h]";
    f.y_label = std::string(p.title) + " 1-sigma [" + p.unit + "]";
    Series s;
    s.label = p.title;
    for (const std::size_t k : thinned(c.budget.size())) {
      s.x.push_back(c.budget[k].t / kSecondsPerHour);
      s.y.push_back(c.budget[k].*p.member / p.si_per_unit);
    }
    f.series.push_back(std::move(s));
    if (!c.budget_along.empty()) f.series.push_back(budget_along_series(c, p.title, p.member, p.si_per_unit));
    c.page.figure(f, std::string(p.title) + " 1-sigma against time" +
                         (c.budget_along.empty() ? std::string(".") : ", at rest and along the trajectory."));
  }
  if (const std::optional<double> end = small_angle_range_end(c.budget)) {
    c.page.add("<p class=\"note\">From t = " + num(*end / kSecondsPerHour) + " h an attitude 1-sigma exceeds " +
               num(kSmallAngleBudgetLimit / units::kDeg) + " deg: the small-angle error model no longer holds there, and "
               "the figures from then on are an order of magnitude only.</p>\n");
  }
  std::vector<std::vector<std::string>> rows;
  for (const double hours : kBudgetTableHours) {
    const std::optional<std::size_t> k = budget_index_at(c.budget, hours * kSecondsPerHour);
    if (!k) continue;
    const NavigationSigma& b = c.budget[*k];
    rows.push_back({num(hours), num(b.position), num(b.position / 1852.0), num(b.velocity), num(b.heading / kArcmin),
                    num(b.tilt_east / units::kArcsec), num(b.tilt_north / units::kArcsec)});
  }
  c.page.add(table({"t [h]", "position [m]", "position [nmi]", "velocity [m/s]", "heading [arcmin]", "tilt east [arcsec]",
                    "tilt north [arcsec]"},
                   rows, "numbers") +
             "</section>\n");
}

// ---------------------------------------------------------------------------------------------
// Limits (LIMITS.json, docs/report.md).

struct Criterion {
  const char* key;
  const char* label;
};
constexpr std::array<Criterion, 3> kCriteria = {{{"max_abs", "|estimate|"}, {"max_sigma", "1-sigma"},
                                                  {"max_expanded", "expanded (k = 2)"}}};

void check_state_limit(Context& c, const io::JsonView& limit, const std::string& name, std::vector<LimitCheck>& checks) {
  std::vector<const StateRow*> members;
  for (const StateRow& s : c.result.parameters) {
    if (s.name == name || group_of(s.name) == name) members.push_back(&s);
  }
  if (members.empty()) {
    limit.at("name").fail("no parameter state or group \"" + name + "\" in the result (names: docs/formats.md section 5)");
  }
  for (const Criterion& criterion : kCriteria) {
    const std::optional<io::JsonView> value = limit.find(criterion.key);
    if (!value) continue;
    for (const StateRow* s : members) {
      const double bound = io::read_non_negative_quantity(*value, dimension_of(s->quantity));
      const double x = criterion.key == std::string("max_abs") ? std::abs(s->estimate)
                       : criterion.key == std::string("max_sigma") ? s->sigma
                                                                   : kCoverageFactor * s->sigma;
      checks.push_back({s->name, criterion.label, in_unit(x, s->quantity), in_unit(bound, s->quantity), unit_of(s->quantity),
                        x <= bound});
    }
  }
}

void check_decomposition_limit(Context& c, const io::JsonView& limit, const std::string& name,
                               std::vector<LimitCheck>& checks) {
  const std::size_t dot = name.find('.');
  const std::string triad = name.substr(0, dot);
  const std::string key = name.substr(dot + 1);
  const json& D = c.result.doc["decomposition"][triad]["exact"];
  const std::optional<io::JsonView> value = limit.find("max_abs");
  if (!value) limit.fail("expected \"max_abs\" for a decomposition norm");
  const double bound = io::read_non_negative_quantity(*value, io::Dimension::angle);
  const double x = D.value(key, 0.0);
  checks.push_back({name + " (exact)", "|estimate|", x / units::kArcsec, bound / units::kArcsec, "arcsec", x <= bound});
}

void check_navigation_limit(Context& c, const io::JsonView& limit, const std::string& name, std::vector<LimitCheck>& checks) {
  struct BudgetFigure {
    const char* name;
    io::Dimension dimension;
    const char* unit;
    double si_per_unit;
    double NavigationSigma::*member;
  };
  const std::array<BudgetFigure, 3> figures = {{{"navigation.position", io::Dimension::length, "m", 1.0, &NavigationSigma::position},
                                          {"navigation.velocity", io::Dimension::velocity, "m/s", 1.0, &NavigationSigma::velocity},
                                          {"navigation.heading", io::Dimension::angle, "arcmin", kArcmin, &NavigationSigma::heading}}};
  const auto figure = std::find_if(figures.begin(), figures.end(), [&name](const BudgetFigure& f) { return name == f.name; });
  if (figure == figures.end()) {
    limit.at("name").fail("expected navigation.position, navigation.velocity or navigation.heading, got \"" + name + "\"");
  }
  const double at = io::read_non_negative_quantity(limit.at("at"), io::Dimension::time);
  if (at > c.budget_config.duration) {
    limit.at("at").fail("after the end of the budget (" + num(c.budget_config.duration / kSecondsPerHour) + " h; --hours)");
  }
  // The budget at `at`: linear interpolation between the minutes.
  std::size_t k = 0;
  while (k + 1 < c.budget.size() && c.budget[k + 1].t < at) ++k;
  double x = c.budget[k].*figure->member;
  if (k + 1 < c.budget.size()) {
    const double w = (at - c.budget[k].t) / (c.budget[k + 1].t - c.budget[k].t);
    x = (1.0 - w) * x + w * (c.budget[k + 1].*figure->member);
  }
  const std::optional<io::JsonView> value = limit.find("max_sigma");
  if (!value) limit.fail("expected \"max_sigma\" for a navigation figure");
  const double bound = io::read_non_negative_quantity(*value, figure->dimension);
  checks.push_back({name + " at " + num(at / kSecondsPerHour) + " h", "1-sigma", x / figure->si_per_unit,
                    bound / figure->si_per_unit, figure->unit, x <= bound});
}

/// gyro.eta_inf, accelerometer.mu_l2, ...: a norm of the exact decomposition (docs/formats.md section 3).
bool is_decomposition_norm(const std::string& name) {
  for (const char* triad : {"gyro.", "accelerometer."}) {
    for (const char* norm : {"eta_inf", "eta_l2", "mu_inf", "mu_l2"}) {
      if (name == std::string(triad) + norm) return true;
    }
  }
  return false;
}

std::vector<LimitCheck> check_limits(Context& c, const json& spec) {
  const io::JsonView root(spec, c.request.spec_path);
  io::reject_unknown_members(root, {"description", "unit", "limits"});
  const io::JsonView limits = root.at("limits");
  if (!limits.is_array()) limits.fail_expected("an array of limits");
  std::vector<LimitCheck> checks;
  for (std::size_t i = 0; i < limits.size(); ++i) {
    const io::JsonView limit = limits.at(i);
    io::reject_unknown_members(limit, {"name", "max_abs", "max_sigma", "max_expanded", "at", "description"});
    const std::string name = limit.at("name").string();
    const std::size_t before = checks.size();
    if (name.rfind("navigation.", 0) == 0) {
      check_navigation_limit(c, limit, name, checks);
    } else if (is_decomposition_norm(name)) {
      check_decomposition_limit(c, limit, name, checks);
    } else {
      check_state_limit(c, limit, name, checks);
    }
    if (checks.size() == before) limit.fail("expected at least one of max_abs, max_sigma, max_expanded");
  }
  return checks;
}

void limits_section(Context& c, const std::vector<LimitCheck>& checks, const json& spec) {
  std::vector<std::vector<std::string>> rows;
  for (const LimitCheck& check : checks) {
    rows.push_back({"<code>" + escape(check.name) + "</code>", check.criterion, num(check.value), num(check.limit),
                    escape(check.unit), check.pass ? "<span class=\"pass\">pass</span>" : "<span class=\"fail\">FAIL</span>"});
  }
  c.page.add("<section id=\"limits\"><h2>10. Against the limits</h2>\n");
  if (spec.contains("description") && spec["description"].is_string()) {
    c.page.add("<p>" + escape(spec["description"].get<std::string>()) + "</p>\n");
  }
  c.page.add(table({"quantity", "criterion", "value", "limit", "unit", "verdict"}, rows, "numbers") + "</section>\n");
}

std::string assemble(const Context& c, const std::string& verdict_html, const std::string& title) {
  json data = {{"figures", c.page.figures()}};
  std::string html;
  html.reserve(c.page.body().size() + assets::chart_js().size() + 65536);
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  // Nothing may be loaded: scripts and styles are inline, images data: URLs (the canvases' own).
  html += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; "
          "style-src 'unsafe-inline'; img-src data:\">\n";
  html += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  html += "<meta name=\"generator\" content=\"sinscal " + escape(c.request.software_version) + "\">\n";
  html += "<title>" + escape(title) + "</title>\n<style>\n";
  html += assets::report_css();
  html += "</style>\n</head>\n<body>\n<header><h1>" + escape(title) + "</h1>\n" + verdict_html + "</header>\n<main>\n";
  html += c.page.body();
  html += "</main>\n<footer><p>Written by sinscal " + escape(c.request.software_version) +
          " (docs/report.md). Figures drawn by Chart.js 3.9.1 (MIT licence, (c) Chart.js contributors), inlined "
          "below.</p></footer>\n";
  html += "<script type=\"application/json\" id=\"report-data\">" + script_json(data) + "</script>\n";
  html += "<script>\n";
  html += assets::chart_js();
  html += "\n</script>\n<script>\n";
  html += assets::report_js();
  html += "\n</script>\n</body>\n</html>\n";
  return html;
}

}  // namespace

ReportOutcome report_run(const ReportRequest& request) {
  const StateQuantities quantities;
  Context c{request, quantities, read_result(request.result_path, quantities), std::nullopt, "", {}, {}, {}, {}, {}};
  const io::JsonView root(c.result.doc, request.result_path);
  c.budget_inputs = read_budget_inputs(root);
  if (const std::optional<io::JsonView> run = root.find("run")) {
    if (const std::optional<io::JsonView> manifest = run->find("manifest")) {
      if (const std::optional<std::string> path = locate(manifest->string(), request.result_path)) {
        c.manifest_path = *path;
        c.manifest = io::load_run_manifest(*path);
      }
    }
  }
  std::optional<json> spec;
  if (!request.spec_path.empty()) spec = io::load_json_file(request.spec_path);

  c.budget_config = budget_config(c.budget_inputs, request.budget_hours);
  try {
    c.budget = navigation_budget(c.budget_config, c.budget_inputs.estimate, c.budget_inputs.covariance);
  } catch (const std::invalid_argument& e) {
    io::throw_input_error(request.result_path, "covariance", e.what());
  }
  if (!request.trajectory_path.empty()) c.budget_along = budget_along_trajectory(c);

  identification_section(c, spec);
  parameter_section(c);
  decomposition_section(c);
  convergence_section(c);
  consistency_section(c);
  timeline_section(c);
  noise_section(c);
  observability_section(c);
  budget_section(c);

  ReportOutcome outcome;
  std::string verdict;
  if (spec) {
    outcome.checks = check_limits(c, *spec);
    std::size_t failed = 0;
    for (const LimitCheck& check : outcome.checks) failed += check.pass ? 0 : 1;
    outcome.pass = failed == 0;
    limits_section(c, outcome.checks, *spec);
    verdict = outcome.pass ? "<p class=\"banner pass\">PASS: all " + std::to_string(outcome.checks.size()) +
                                 " limits of " + escape(request.spec_path) + " met</p>\n"
                           : "<p class=\"banner fail\">FAIL: " + std::to_string(failed) + " of " +
                                 std::to_string(outcome.checks.size()) + " limits of " + escape(request.spec_path) +
                                 " not met (section 10)</p>\n";
  }
  std::string title = "Calibration report";
  if (c.manifest) title += ": " + std::filesystem::path(c.manifest_path).parent_path().filename().string();
  outcome.figures = static_cast<int>(c.page.figures().size());
  outcome.html = assemble(c, verdict, title);
  if (!request.out_path.empty()) io::write_file_atomically(request.out_path, outcome.html);
  return outcome;
}

}  // namespace sinscal::report
