// _sinscal: the C++ side of the Python module sinscal (python/sinscal/__init__.py). Each function
// calls the library function the matching command calls (runs::simulate_run, runs::calibrate_run,
// runs::observability_run, io::decomposition_to_json, runs::noise_run, runs::design_run), with the Python
// interpreter's lock released while it works, and returns the JSON text the command writes;
// io::InputError becomes sinscal.InputError (a ValueError) with the command line's message (file,
// line or JSON path, what was expected).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "shipped_files.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/runs/calibrate_run.hpp"
#include "sinscal/runs/design_run.hpp"
#include "sinscal/runs/noise_run.hpp"
#include "sinscal/runs/observability_run.hpp"
#include "sinscal/runs/simulate_run.hpp"
#include "sinscal/report/budget_json.hpp"
#include "sinscal/report/report.hpp"

namespace py = pybind11;
using namespace sinscal;

namespace {

py::dict py_simulate(const std::string& sequence, const std::string& imu, const std::string& out_dir, std::uint64_t seed,
                  bool noise, const std::string& gimbal_angles, bool reference) {
  runs::SimulateRequest request;
  request.sequence_path = cli::resolve_shipped_file(sequence, "sequences");
  request.imu_spec_path = cli::resolve_shipped_file(imu, "imus");
  request.out_dir = out_dir;
  request.seed = seed;
  request.no_noise = !noise;
  request.gimbal_config = gimbal_angles.empty() ? std::string() : cli::resolve_shipped_file(gimbal_angles, "configs");
  request.no_reference = !reference;
  runs::SimulateOutcome outcome;
  {
    py::gil_scoped_release release;
    outcome = runs::simulate_run(request);
  }
  py::dict files;
  files["imu"] = outcome.imu;
  if (!outcome.reference.empty()) files["reference"] = outcome.reference;
  files["truth"] = outcome.truth;
  files["run"] = outcome.manifest;
  files["samples"] = outcome.samples;
  files["duration_s"] = outcome.duration;
  return files;
}

// --observe and --model as Python passes them: the bound enums (sinscal.Observation,
// sinscal.InstallationModel; the package converts a name through parse_observe / parse_model, the
// command line's tables) or None for the command's default. --terms is the command's list, read by
// the same table (io/term_names.hpp; empty: none).
template <class Request>
void set_calibration_options(Request& request, std::optional<Observation> observe,
                             std::optional<InstallationModel> model, const std::string& terms) {
  if (observe) request.observe = *observe;
  if (model) request.model = *model;
  if (!terms.empty()) request.terms = io::parse_terms_option(terms);
}

// Binds `Enum` with one value per canonical name of its table (`names`, `name_of`): the option name
// with '+' and '-' as '_' ("velocity+attitude" is Observation.velocity_attitude); aliases ("psins")
// are left to the parser. `option_name` gives the name back.
template <class Enum, class Names, class NameOf, class FromName>
void bind_option_enum(py::module_& m, const char* type, Names names, NameOf name_of, FromName from_name) {
  py::enum_<Enum> e(m, type);
  for (const std::string& name : names()) {
    const Enum value = *from_name(name);
    if (std::string(name_of(value)) != name) continue;  // an alias
    std::string identifier = name;
    for (char& c : identifier) {
      if (c == '+' || c == '-') c = '_';
    }
    e.value(identifier.c_str(), value);
  }
  e.def_property_readonly("option_name", [name_of](Enum value) { return std::string(name_of(value)); });
}

// The history records of a calibration, collected while the lock is released.
struct History {
  std::vector<double> t;
  std::vector<int> pass;
  std::vector<double> estimate;  // row-major, records x states
  std::vector<double> sigma;
  Eigen::Index states = 0;
};

py::tuple py_calibrate(const std::string& run, const std::string& out, const std::string& history_csv,
                    std::optional<Observation> observe, std::optional<InstallationModel> model, const std::string& config,
                    const std::string& terms, bool allow_gaps, bool collect_history, const std::string& innovations_csv) {
  runs::CalibrateRequest request;
  request.run = run;
  request.out = out;
  request.history = history_csv;
  request.innovations = innovations_csv;
  request.config = config.empty() ? std::string() : cli::resolve_shipped_file(config, "configs");
  set_calibration_options(request, observe, model, terms);
  request.allow_gaps = allow_gaps;
  History history;
  if (collect_history) {
    request.on_history = [&history](const HistoryRecord& h) {
      history.states = h.estimate.size();
      history.t.push_back(h.t);
      history.pass.push_back(h.pass);
      history.estimate.insert(history.estimate.end(), h.estimate.data(), h.estimate.data() + h.estimate.size());
      history.sigma.insert(history.sigma.end(), h.sigma.data(), h.sigma.data() + h.sigma.size());
    };
  }
  std::string text;
  std::vector<std::string> names;
  {
    py::gil_scoped_release release;
    const runs::CalibrateOutcome outcome = runs::calibrate_run(request);
    text = io::dump_json(outcome.json);
    names = io::state_map_in_imu_axes(outcome.result.layout, outcome.imu_layout.C_b_imu).names;  // as the records'
  }
  if (!collect_history) return py::make_tuple(text, py::none());
  const auto rows = static_cast<py::ssize_t>(history.t.size());
  const auto columns = static_cast<py::ssize_t>(history.states);
  py::dict h;
  h["states"] = names;
  h["t"] = py::array_t<double>(rows, history.t.data());
  h["pass"] = py::array_t<int>(rows, history.pass.data());
  h["estimate"] = py::array_t<double>({rows, columns}, history.estimate.data());
  h["sigma"] = py::array_t<double>({rows, columns}, history.sigma.data());
  return py::make_tuple(text, h);
}

std::string decompose_file(const std::string& params) {
  const ImuParameters parameters = io::load_imu_parameters(cli::resolve_shipped_file(params, "params"));
  return io::dump_json(io::decomposition_to_json(parameters));
}

std::string decompose_text(const std::string& text, const std::string& name) {
  const nlohmann::json value = io::parse_json_text(text, name);
  const ImuParameters parameters = io::read_imu_parameters(io::JsonView(value, name));
  return io::dump_json(io::decomposition_to_json(parameters));
}

std::string py_observability(const std::string& sequence, std::optional<Observation> observe,
                             std::optional<InstallationModel> model,
                             const std::string& config, const std::string& terms, std::optional<double> rank_safety,
                             std::optional<double> information_floor) {
  runs::ObservabilityRequest request;
  request.sequence_path = cli::resolve_shipped_file(sequence, "sequences");
  request.config_path = config.empty() ? std::string() : cli::resolve_shipped_file(config, "configs");
  set_calibration_options(request, observe, model, terms);
  if (rank_safety) request.rank_safety = *rank_safety;
  if (information_floor) request.information_floor = *information_floor;
  if (!(request.rank_safety > 0.0) || !std::isfinite(request.rank_safety)) {
    throw io::InputError("rank_safety: expected a finite number > 0");
  }
  if (!(request.information_floor >= 0.0) || !std::isfinite(request.information_floor)) {
    throw io::InputError("information_floor: expected a finite number >= 0");
  }
  py::gil_scoped_release release;
  return io::dump_json(runs::observability_run(request).json);
}

// The Allan curves of a noise analysis as arrays: tau_s, independent_clusters, relative_sigma (points),
// gyro [rad/s] and accelerometer [m/s^2] (points x 3 axes).
py::dict allan_arrays(const noise::ImuNoise& result) {
  const std::size_t points = result.curves[0].size();
  std::vector<double> tau(points);
  std::vector<double> clusters(points);
  std::vector<double> relative_sigma(points);
  std::vector<double> deviation[2] = {std::vector<double>(3 * points), std::vector<double>(3 * points)};
  for (std::size_t i = 0; i < points; ++i) {
    const noise::AllanPoint& p = result.curves[0][i];
    tau[i] = p.tau;
    clusters[i] = p.independent_clusters;
    relative_sigma[i] = p.relative_sigma;
    for (std::size_t c = 0; c < noise::kChannels; ++c) deviation[c / 3][3 * i + c % 3] = result.curves[c][i].deviation;
  }
  const auto n = static_cast<py::ssize_t>(points);
  py::dict curves;
  curves["tau_s"] = py::array_t<double>(n, tau.data());
  curves["independent_clusters"] = py::array_t<double>(n, clusters.data());
  curves["relative_sigma"] = py::array_t<double>(n, relative_sigma.data());
  curves["gyro"] = py::array_t<double>({n, py::ssize_t{3}}, deviation[0].data());
  curves["accelerometer"] = py::array_t<double>({n, py::ssize_t{3}}, deviation[1].data());
  return curves;
}

py::tuple py_noise(const std::string& input, const std::string& json, const std::string& csv, bool curves,
                   const std::string& still_level, const std::string& accel_still_level, const std::string& min_dwell) {
  std::string text;
  runs::NoiseOutcome outcome;
  {
    py::gil_scoped_release release;
    const noise::NoiseConfig config = runs::noise_config_of({still_level, accel_still_level, min_dwell});
    outcome = runs::noise_run({input, json, csv, config});
    text = io::dump_json(outcome.json);
  }
  return py::make_tuple(text, curves ? py::object(allan_arrays(outcome.result)) : py::object(py::none()));
}

// How often a design search, running without the lock, takes it to run the interpreter's signal
// handlers (Ctrl-C): often enough to feel immediate, rarely enough to cost nothing next to a score.
constexpr double kSignalCheckInterval = 0.1;  // [s]

/// Stops a search when the interpreter's signal handlers raise (KeyboardInterrupt), keeping the
/// exception to re-raise once the best program so far is written.
class SignalWatch {
 public:
  void check() {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_).count() < kSignalCheckInterval) return;
    last_ = now;
    py::gil_scoped_acquire acquire;
    if (PyErr_CheckSignals() == 0) return;
    PyObject* type = nullptr;
    PyObject* value = nullptr;
    PyObject* traceback = nullptr;
    PyErr_Fetch(&type, &value, &traceback);
    PyErr_NormalizeException(&type, &value, &traceback);
    if (traceback != nullptr) PyException_SetTraceback(value, traceback);
    pending_ = py::reinterpret_steal<py::object>(value);
    Py_XDECREF(type);
    Py_XDECREF(traceback);
    stop_.store(true);
  }
  const std::atomic<bool>* stop() const { return &stop_; }
  py::object pending() const { return pending_ ? pending_ : py::object(py::none()); }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  std::atomic<bool> stop_{false};
  py::object pending_;  // written with the lock held
};

py::tuple py_design(const std::string& duration, const std::string& out, const std::string& json,
                    std::optional<Observation> observe, std::optional<InstallationModel> model,
                    const std::string& terms, const std::string& config, const std::string& table, const std::string& baseline,
                    std::uint64_t seed, int evaluations, const std::string& frontier, double allow_worse,
                    std::optional<double> program_sigma_deg) {
  // The command line's check of --allow-worse (cli/cmd_design.cpp), with its message.
  if (!(allow_worse >= 0.0 && allow_worse <= 100.0)) {
    throw io::InputError("--allow-worse: expected a percentage in [0, 100], got " + io::format_double(allow_worse));
  }
  runs::DesignRequest request;
  request.duration = duration;
  request.out_path = out;
  request.json_path = json;
  set_calibration_options(request, observe, model, terms);
  request.config_path = config.empty() ? std::string() : cli::resolve_shipped_file(config, "configs");
  request.table_path = cli::resolve_shipped_file(table, "tables");
  request.baseline_path = cli::resolve_shipped_file(baseline, "sequences");
  request.seed = seed;
  request.evaluations = evaluations;
  request.frontier = frontier;
  request.allowed_excess = allow_worse / 100.0;
  request.program_sigma_deg = program_sigma_deg;  // checked by design_run, as for the command
  SignalWatch watch;
  request.stop = watch.stop();
  request.on_progress = [&watch](const design::SearchProgress&, double) { watch.check(); };
  std::string text;
  std::vector<std::string> notices;
  {
    py::gil_scoped_release release;
    runs::DesignOutcome outcome = runs::design_run(request);
    text = io::dump_json(outcome.report);
    notices = std::move(outcome.notices);
  }
  return py::make_tuple(text, notices, watch.pending());
}

// `sinscal navigate RESULT --budget`: the --json text (written when json is set).
std::string py_budget(const std::string& result, double hours, std::optional<double> latitude_deg, int monte_carlo,
                      std::uint64_t seed, const std::string& json, const std::string& trajectory) {
  report::BudgetRequest request;
  request.trajectory_path = trajectory.empty() ? std::string() : cli::resolve_shipped_file(trajectory, "sequences");
  request.result_path = result;
  request.hours = hours;
  if (latitude_deg) request.latitude = *latitude_deg * units::kDeg;
  request.monte_carlo = monte_carlo;
  request.seed = seed;
  py::gil_scoped_release release;
  const std::string text = io::dump_json(report::budget_run(request).json);
  if (!json.empty()) io::write_file_atomically(json, text);
  return text;
}

// `sinscal report`: (pass, figures, checks as (name, criterion, value, limit, unit, pass) tuples).
py::tuple py_report(const std::string& result, const std::string& out, const std::string& history,
                    const std::string& noise, const std::string& allan, const std::string& spec, double hours,
                    const std::string& innovations, const std::string& trajectory) {
  report::ReportRequest request;
  request.result_path = result;
  request.out_path = out;
  request.history_path = history;
  request.innovations_path = innovations;
  request.noise_path = noise;
  request.allan_path = allan;
  request.spec_path = spec;
  request.software_version = SINSCAL_VERSION;
  request.budget_hours = hours;
  request.trajectory_path = trajectory.empty() ? std::string() : cli::resolve_shipped_file(trajectory, "sequences");
  report::ReportOutcome outcome;
  {
    py::gil_scoped_release release;
    outcome = report::report_run(request);
  }
  py::list checks;
  for (const report::LimitCheck& c : outcome.checks) {
    checks.append(py::make_tuple(c.name, c.criterion, c.value, c.limit, c.unit, c.pass));
  }
  return py::make_tuple(outcome.pass, outcome.figures, checks, outcome.html.size());
}

}  // namespace

PYBIND11_MODULE(_sinscal, m) {
  m.doc() = "C++ side of the sinscal module (use the functions of the sinscal package)";
  m.attr("__version__") = SINSCAL_VERSION;
  py::register_exception<io::InputError>(m, "InputError", PyExc_ValueError);
  bind_option_enum<Observation>(m, "Observation", io::observation_names, io::observation_name,
                                io::observation_from_name);
  bind_option_enum<InstallationModel>(m, "InstallationModel", io::installation_model_names,
                                      io::installation_model_name, io::installation_model_from_name);
  m.def("parse_observe", [](const std::string& name) { return io::parse_observe_option(name); }, py::arg("name"));
  m.def("parse_model", [](const std::string& name) { return io::parse_model_option(name); }, py::arg("name"));
  m.def("simulate", &py_simulate, py::arg("sequence"), py::arg("imu"), py::arg("out_dir"), py::arg("seed"),
        py::arg("noise"), py::arg("gimbal_angles"), py::arg("reference"));
  m.def("calibrate", &py_calibrate, py::arg("run"), py::arg("out"), py::arg("history_csv"), py::arg("observe"),
        py::arg("model"), py::arg("config"), py::arg("terms"), py::arg("allow_gaps"), py::arg("collect_history"),
        py::arg("innovations_csv"));
  m.def("observability", &py_observability, py::arg("sequence"), py::arg("observe"), py::arg("model"),
        py::arg("config"), py::arg("terms"), py::arg("rank_safety"), py::arg("information_floor"));
  m.def("noise", &py_noise, py::arg("input"), py::arg("json"), py::arg("csv"), py::arg("curves"), py::arg("still_level"),
        py::arg("accel_still_level"), py::arg("min_dwell"));
  m.def("design", &py_design, py::arg("duration"), py::arg("out"), py::arg("json"), py::arg("observe"),
        py::arg("model"), py::arg("terms"), py::arg("config"), py::arg("table"), py::arg("baseline"), py::arg("seed"),
        py::arg("evaluations"), py::arg("frontier"), py::arg("allow_worse"), py::arg("program_sigma_deg"));
  m.def("decompose_file", &decompose_file, py::arg("params"));
  m.def("decompose_text", &decompose_text, py::arg("text"), py::arg("name"));
  m.def("resolve_shipped_file", &cli::resolve_shipped_file, py::arg("name"), py::arg("kind"));
  m.def("budget", &py_budget, py::arg("result"), py::arg("hours"), py::arg("latitude_deg"), py::arg("monte_carlo"),
        py::arg("seed"), py::arg("json"), py::arg("trajectory"));
  m.def("report", &py_report, py::arg("result"), py::arg("out"), py::arg("history"), py::arg("noise"),
        py::arg("allan"), py::arg("spec"), py::arg("hours"), py::arg("innovations"), py::arg("trajectory"));
}
