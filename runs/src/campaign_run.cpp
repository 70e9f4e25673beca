#include "sinscal/runs/campaign_run.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/run_manifest.hpp"

namespace sinscal::runs {

namespace {

bool is_navigation_state(const std::string& name) {
  return name.rfind("attitude_error[", 0) == 0 || name.rfind("velocity_error[", 0) == 0;
}

const char* to_string(campaign::DegreeCheck check) {
  switch (check) {
    case campaign::DegreeCheck::adequate: return "adequate";
    case campaign::DegreeCheck::too_low: return "too low";
    case campaign::DegreeCheck::not_significant: return "not significant";
  }
  return "adequate";
}

campaign::DegreeCheck degree_check_from(const io::JsonView& value) {
  const std::string text = value.string();
  if (text == "adequate") return campaign::DegreeCheck::adequate;
  if (text == "too low") return campaign::DegreeCheck::too_low;
  if (text == "not significant") return campaign::DegreeCheck::not_significant;
  value.fail_expected("one of \"adequate\", \"too low\", \"not significant\"");
}

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

Eigen::VectorXd read_vector(const io::JsonView& array, Eigen::Index size) {
  if (array.size() != static_cast<std::size_t>(size)) {
    array.fail_expected("an array of " + std::to_string(size) + " numbers");
  }
  Eigen::VectorXd v(size);
  for (Eigen::Index i = 0; i < size; ++i) v(i) = array.at(static_cast<std::size_t>(i)).number();
  return v;
}

Eigen::MatrixXd read_matrix(const io::JsonView& rows, Eigen::Index size) {
  if (rows.size() != static_cast<std::size_t>(size)) rows.fail_expected(std::to_string(size) + " rows");
  Eigen::MatrixXd M(size, size);
  for (Eigen::Index r = 0; r < size; ++r) M.row(r) = read_vector(rows.at(static_cast<std::size_t>(r)), size).transpose();
  return M;
}

/// "gyro.bias[1]" -> (triad, kind, i, j) of ImuParameters; false for other names.
struct ParameterSlot {
  TriadErrors* triad = nullptr;
  std::string kind;
  int i = 0;
  int j = -1;
};
bool parameter_slot(const std::string& name, ImuParameters& parameters, ParameterSlot& slot) {
  const std::size_t dot = name.find('.');
  if (dot == std::string::npos) return false;
  const std::string sensor = name.substr(0, dot);
  slot.triad = sensor == "gyro" ? &parameters.gyro : sensor == "accelerometer" ? &parameters.accelerometer : nullptr;
  if (slot.triad == nullptr) return false;
  const std::size_t bracket = name.find('[', dot);
  if (bracket == std::string::npos) return false;
  slot.kind = name.substr(dot + 1, bracket - dot - 1);
  const std::string indices = name.substr(bracket);
  const auto digit = [&indices](std::size_t at) {
    return at < indices.size() && indices[at] >= '0' && indices[at] <= '2' ? indices[at] - '0' : -1;
  };
  if (indices.size() == 3 && indices[0] == '[' && indices[2] == ']' && digit(1) >= 0) {
    slot.i = digit(1);
    return slot.kind == "bias" || slot.kind == "scale_factor_error" || slot.kind == "misalignment";
  }
  if (indices.size() == 6 && indices[0] == '[' && indices[2] == ']' && indices[3] == '[' && indices[5] == ']' &&
      digit(1) >= 0 && digit(4) >= 0 && digit(1) != digit(4)) {
    slot.i = digit(1);
    slot.j = digit(4);
    return slot.kind == "installation";
  }
  return false;
}

}  // namespace

CampaignResultFile load_campaign_result(const std::string& path) {
  const nlohmann::json document = io::load_json_file(path);
  const io::JsonView root(document, path);
  CampaignResultFile file;
  file.path = path;
  const std::optional<io::JsonView> run = root.find("run");
  const std::optional<io::JsonView> temperature = run ? run->find("temperature_c") : std::nullopt;
  if (!temperature) {
    io::throw_input_error(path, "run.temperature_c",
                          "missing: the calibration has no temperature (give imu.csv a temp_c column or run.json a "
                          "\"temperature_c\" and calibrate again)");
  }
  file.run.temperature_c = temperature->is_object() ? temperature->at("mean").number() : temperature->number();
  const io::JsonView covariance = root.at("covariance");
  const io::JsonView states = covariance.at("states");
  const io::JsonView matrix = covariance.at("matrix");
  const std::size_t n = states.size();
  std::vector<std::string> all_states;
  for (std::size_t i = 0; i < n; ++i) all_states.push_back(states.at(i).string());
  const Eigen::MatrixXd full = read_matrix(matrix, static_cast<Eigen::Index>(n));
  std::vector<Eigen::Index> kept;
  for (std::size_t i = 0; i < n; ++i) {
    if (is_navigation_state(all_states[i])) continue;
    kept.push_back(static_cast<Eigen::Index>(i));
    file.states.push_back(all_states[i]);
  }
  if (kept.empty()) io::throw_input_error(path, "covariance.states", "no parameter states");
  const io::JsonView estimate = root.at("state_estimate");
  const Eigen::Index p = static_cast<Eigen::Index>(kept.size());
  file.run.estimate.resize(p);
  file.run.covariance.resize(p, p);
  for (Eigen::Index a = 0; a < p; ++a) {
    file.run.estimate(a) = estimate.at(file.states[static_cast<std::size_t>(a)]).number();
    for (Eigen::Index b = 0; b < p; ++b) file.run.covariance(a, b) = full(kept[static_cast<std::size_t>(a)], kept[static_cast<std::size_t>(b)]);
  }
  return file;
}

CampaignModel fit_campaign(const std::vector<std::string>& result_paths, const campaign::FitOptions& options) {
  if (result_paths.empty()) throw io::InputError("campaign: no result files");
  CampaignModel model;
  std::vector<campaign::CampaignRun> runs;
  for (const std::string& path : result_paths) {
    CampaignResultFile file = load_campaign_result(path);
    if (model.states.empty()) {
      model.states = file.states;
    } else if (file.states != model.states) {
      // The same states in another order are put in run 0's; anything else is a different model.
      std::map<std::string, Eigen::Index> where;
      for (std::size_t i = 0; i < file.states.size(); ++i) where[file.states[i]] = static_cast<Eigen::Index>(i);
      for (const std::string& name : model.states) {
        if (where.count(name) == 0) {
          io::throw_input_error(path, "covariance.states",
                                "has no state " + name + " (which " + result_paths.front() +
                                    " has): the results of a campaign must estimate the same parameters (the same "
                                    "--model and --terms)");
        }
      }
      if (file.states.size() != model.states.size()) {
        for (const std::string& name : file.states) {
          if (std::find(model.states.begin(), model.states.end(), name) == model.states.end()) {
            io::throw_input_error(path, "covariance.states",
                                  "has the state " + name + " that " + result_paths.front() +
                                      " does not have: the results of a campaign must estimate the same parameters "
                                      "(the same --model and --terms)");
          }
        }
      }
      const Eigen::Index p = static_cast<Eigen::Index>(model.states.size());
      campaign::CampaignRun reordered;
      reordered.temperature_c = file.run.temperature_c;
      reordered.estimate.resize(p);
      reordered.covariance.resize(p, p);
      for (Eigen::Index a = 0; a < p; ++a) {
        const Eigen::Index from_a = where[model.states[static_cast<std::size_t>(a)]];
        reordered.estimate(a) = file.run.estimate(from_a);
        for (Eigen::Index b = 0; b < p; ++b) {
          reordered.covariance(a, b) = file.run.covariance(from_a, where[model.states[static_cast<std::size_t>(b)]]);
        }
      }
      file.run = reordered;
    }
    model.results.push_back(path);
    model.temperatures_c.push_back(file.run.temperature_c);
    runs.push_back(file.run);
  }
  try {
    model.model = campaign::fit_temperature_model(runs, options);
  } catch (const campaign::CampaignError& e) {
    // The library numbers the runs from 0 in the order given: name the file instead.
    std::string message = e.what();
    const std::string prefix = "run ";
    if (message.rfind(prefix, 0) == 0) {
      const std::size_t colon = message.find(':');
      const std::size_t index = std::stoul(message.substr(prefix.size(), colon - prefix.size()));
      if (index < result_paths.size()) io::throw_input_error(result_paths[index], "covariance", message.substr(colon + 2));
    }
    throw io::InputError("campaign of " + std::to_string(result_paths.size()) + " results: " + message);
  }
  return model;
}

nlohmann::json campaign_model_to_json(const CampaignModel& model) {
  const campaign::TemperatureModel& m = model.model;
  nlohmann::json j;
  j["format"] = "sinscal-campaign-model";
  j["format_version"] = 1;
  j["reference_temperature_c"] = m.reference_temperature_c;
  j["degree"] = m.degree;
  j["temperature_range_c"] = {m.min_temperature_c, m.max_temperature_c};
  j["distinct_temperatures"] = m.distinct_temperatures;
  nlohmann::json runs = nlohmann::json::array();
  for (std::size_t r = 0; r < model.results.size(); ++r) {
    runs.push_back({{"result", model.results[r]}, {"temperature_c", model.temperatures_c[r]}});
  }
  j["runs"] = runs;
  nlohmann::json parameters = nlohmann::json::object();
  nlohmann::json too_low = nlohmann::json::array();
  nlohmann::json not_significant = nlohmann::json::array();
  std::vector<std::string> coefficient_names;
  for (std::size_t i = 0; i < model.states.size(); ++i) {
    const campaign::ParameterFit& f = m.parameters[i];
    nlohmann::json p;
    p["coefficients"] = vector_json(f.coefficients);
    p["sigma"] = vector_json(f.sigma);
    p["repeatability"] = f.repeatability;
    p["repeatability_sigma"] = f.repeatability_sigma;
    p["chi_square"] = f.chi_square;
    p["chi_square_own_sigma"] = f.chi_square_own_sigma;
    p["degrees_of_freedom"] = f.degrees_of_freedom;
    p["top_coefficient_z"] = f.top_z;
    p["next_coefficient_z"] = f.next_z ? nlohmann::json(*f.next_z) : nlohmann::json(nullptr);
    p["degree_check"] = to_string(f.degree_check);
    parameters[model.states[i]] = p;
    if (f.degree_check == campaign::DegreeCheck::too_low) too_low.push_back(model.states[i]);
    if (f.degree_check == campaign::DegreeCheck::not_significant) not_significant.push_back(model.states[i]);
    for (int k = 0; k <= m.degree; ++k) coefficient_names.push_back(model.states[i] + ".c" + std::to_string(k));
  }
  j["parameters"] = parameters;
  j["degree_check"] = {{"too_low", too_low},
                       {"top_coefficient_not_significant", not_significant},
                       {"too_low_threshold_z", m.too_low_threshold_z}};
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.coefficient_covariance.rows(); ++r) {
    rows.push_back(vector_json(m.coefficient_covariance.row(r).transpose()));
  }
  j["coefficient_covariance"] = {{"coefficients", coefficient_names}, {"matrix", rows}};
  j["fit"] = {{"iterations", m.iterations}, {"converged", m.converged}};
  return j;
}

bool is_campaign_model(const nlohmann::json& document) {
  return document.is_object() && document.contains("reference_temperature_c") && document.contains("parameters");
}

CampaignModel read_campaign_model(const nlohmann::json& document, const std::string& path) {
  const io::JsonView root(document, path);
  CampaignModel model;
  campaign::TemperatureModel& m = model.model;
  m.reference_temperature_c = root.at("reference_temperature_c").number();
  m.degree = static_cast<int>(root.at("degree").unsigned_integer());
  const io::JsonView range = root.at("temperature_range_c");
  if (range.size() != 2) range.fail_expected("[lo, hi]");
  m.min_temperature_c = range.at(std::size_t{0}).number();
  m.max_temperature_c = range.at(std::size_t{1}).number();
  if (!(m.min_temperature_c <= m.max_temperature_c)) range.fail_expected("[lo, hi] with lo <= hi");
  const io::JsonView parameters = root.at("parameters");
  if (!parameters.is_object()) parameters.fail_expected("an object {state name: {coefficients, sigma, repeatability}}");
  const Eigen::Index q = m.degree + 1;
  for (const auto& item : parameters.raw().items()) {
    const io::JsonView p = parameters.at(item.key());
    model.states.push_back(item.key());
    campaign::ParameterFit f;
    f.coefficients = read_vector(p.at("coefficients"), q);
    f.sigma = read_vector(p.at("sigma"), q);
    f.repeatability = p.at("repeatability").number();
    if (const std::optional<io::JsonView> check = p.find("degree_check")) f.degree_check = degree_check_from(*check);
    m.parameters.push_back(f);
  }
  const Eigen::Index n = static_cast<Eigen::Index>(model.states.size()) * q;
  // The coefficients' covariance, in the parameters' order (nlohmann's objects are sorted by name).
  if (const std::optional<io::JsonView> covariance = root.find("coefficient_covariance")) {
    const io::JsonView names = covariance->at("coefficients");
    if (names.size() != static_cast<std::size_t>(n)) names.fail_expected(std::to_string(n) + " coefficient names");
    std::map<std::string, Eigen::Index> where;
    for (std::size_t i = 0; i < names.size(); ++i) where[names.at(i).string()] = static_cast<Eigen::Index>(i);
    const Eigen::MatrixXd stored = read_matrix(covariance->at("matrix"), n);
    std::vector<Eigen::Index> from;
    for (const std::string& state : model.states) {
      for (Eigen::Index k = 0; k < q; ++k) {
        const auto found = where.find(state + ".c" + std::to_string(k));
        if (found == where.end()) names.fail("has no " + state + ".c" + std::to_string(k));
        from.push_back(found->second);
      }
    }
    m.coefficient_covariance.resize(n, n);
    for (Eigen::Index a = 0; a < n; ++a) {
      for (Eigen::Index b = 0; b < n; ++b) m.coefficient_covariance(a, b) = stored(from[static_cast<std::size_t>(a)], from[static_cast<std::size_t>(b)]);
    }
  } else {
    // Without it: the coefficients' sigma, uncorrelated.
    Eigen::VectorXd variance(n);
    for (std::size_t i = 0; i < m.parameters.size(); ++i) variance.segment(static_cast<Eigen::Index>(i) * q, q) = m.parameters[i].sigma.cwiseAbs2();
    m.coefficient_covariance = variance.asDiagonal();
  }
  return model;
}

ImuParameters campaign_parameters_at(const CampaignModel& model, double temperature_c, const std::string& path,
                                     bool allow_extrapolation) {
  const campaign::TemperatureModel& m = model.model;
  if (!allow_extrapolation && (temperature_c < m.min_temperature_c || temperature_c > m.max_temperature_c)) {
    io::throw_input_error(path, "temperature_range_c",
                          "the run's temperature " + std::to_string(temperature_c) + " degC is outside the model's range [" +
                              std::to_string(m.min_temperature_c) + ", " + std::to_string(m.max_temperature_c) +
                              "] degC (--extrapolate to use it anyway)");
  }
  ImuParameters parameters;
  const Eigen::VectorXd basis = campaign::polynomial_basis(temperature_c, m.reference_temperature_c, m.degree);
  for (std::size_t i = 0; i < model.states.size(); ++i) {
    ParameterSlot slot;
    if (!parameter_slot(model.states[i], parameters, slot)) {
      io::throw_input_error(path, "parameters." + model.states[i],
                            "compensate applies the sensor model's bias, scale_factor_error, installation (and "
                            "misalignment) only: this model also holds " + model.states[i]);
    }
    const double value = basis.dot(m.parameters[i].coefficients);
    if (slot.kind == "bias") {
      slot.triad->bias(slot.i) += value;
    } else if (slot.kind == "scale_factor_error") {
      slot.triad->scale_factor_error(slot.i) += value;
    } else if (slot.kind == "installation") {
      slot.triad->installation(slot.i, slot.j) += value;
    } else {
      // misalignment angle eta_k: dC = [eta x] (docs/formats.md section 3).
      const int a = (slot.i + 1) % 3;
      const int b = (slot.i + 2) % 3;
      slot.triad->installation(b, a) += value;
      slot.triad->installation(a, b) -= value;
    }
  }
  return parameters;
}

double run_temperature_c(const std::string& manifest_path) {
  const io::RunManifest manifest = io::load_run_manifest(manifest_path);
  io::TimeSeriesOptions time;
  time.gap_tolerance = std::numeric_limits<double>::infinity();  // only the temperature is read here
  io::ImuCsvReader reader(manifest.imu_path, time);
  if (reader.has_temperature()) {
    ImuSample sample;
    while (reader.next(sample)) {
    }
    return reader.temperature().mean;
  }
  if (manifest.temperature_c) return *manifest.temperature_c;
  io::throw_input_error(manifest_path, "temperature_c",
                        "missing: a campaign model is evaluated at the run's temperature, and neither imu.csv has a "
                        "temp_c column nor run.json a \"temperature_c\"");
}

}  // namespace sinscal::runs
