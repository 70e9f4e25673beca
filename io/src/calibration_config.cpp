#include "sinscal/io/calibration_config.hpp"

#include <filesystem>
#include <set>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/units.hpp"

namespace sinscal::io {

namespace {

void reject_unknown_members(const JsonView& object, const std::set<std::string>& known) {
  if (!object.is_object()) object.fail_expected("an object");
  for (const auto& item : object.raw().items()) {
    if (known.count(item.key()) == 0) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw_input_error(object.file(), object.path().empty() ? item.key() : object.path() + "." + item.key(),
                        "unknown member (expected one of: " + list + ")");
    }
  }
}

double positive_number(const JsonView& v) {
  const double x = v.number();
  if (!(x > 0.0)) v.fail("expected a positive number, got " + std::to_string(x));
  return x;
}

void read_triad_prior(const JsonView& object, Dimension bias_dimension, TriadSigma& prior) {
  reject_unknown_members(object, {"bias", "scale_factor_error", "installation"});
  if (auto v = object.find("bias")) prior.bias = read_non_negative_quantity(*v, bias_dimension);
  if (auto v = object.find("scale_factor_error")) prior.scale_factor_error = read_non_negative_quantity(*v, Dimension::dimensionless);
  if (auto v = object.find("installation")) prior.installation = read_non_negative_quantity(*v, Dimension::angle);
}

}  // namespace

void apply_calibration_config(const JsonView& root, const std::string& base_folder, CalibrationConfig& config) {
  reject_unknown_members(root, {"filter_rate_hz", "noise", "prior", "initial_estimate", "bias_random_walk",
                                "gate_probability", "max_consecutive_rejections", "passes", "history_interval_s",
                                "terms"});
  if (auto v = root.find("terms")) {
    // The real-data terms to estimate (issue 9): ["size-effect", ...] or "size-effect,time-offset".
    std::string list;
    if (v->is_string()) {
      list = v->string();
    } else if (v->is_array()) {
      for (std::size_t i = 0; i < v->size(); ++i) list += (i ? "," : "") + v->at(i).string();
    } else {
      v->fail_expected("a list of terms [\"size-effect\", \"quadratic-scale-factor\", \"g-sensitivity\", \"time-offset\"]");
    }
    try {
      config.extra_terms = parse_imu_extra_terms(list);
    } catch (const std::invalid_argument& e) {
      v->fail(e.what());
    }
  }
  if (auto v = root.find("filter_rate_hz")) config.filter_rate_hz = positive_number(*v);
  if (auto noise = root.find("noise")) {
    reject_unknown_members(*noise, {"gyro_arw", "accel_vrw", "velocity_observation_mps", "attitude_observation"});
    if (auto v = noise->find("gyro_arw")) {
      config.noise.gyro_arw = Vector3::Constant(read_non_negative_quantity(*v, Dimension::angle_random_walk));
    }
    if (auto v = noise->find("accel_vrw")) {
      config.noise.accel_vrw = Vector3::Constant(read_non_negative_quantity(*v, Dimension::velocity_random_walk));
    }
    if (auto v = noise->find("velocity_observation_mps")) config.velocity_noise = positive_number(*v);
    if (auto v = noise->find("attitude_observation")) {
      config.attitude_noise = read_non_negative_quantity(*v, Dimension::angle);
      if (!(config.attitude_noise > 0.0)) v->fail("expected a positive angle");
    }
  }
  if (auto prior = root.find("prior")) {
    reject_unknown_members(*prior, {"attitude", "velocity_mps", "gyro", "accelerometer", "lever_arm",
                                    "quadratic_scale_factor", "g_sensitivity", "time_offset"});
    const auto positive_quantity = [](const JsonView& v, Dimension dimension) {
      const double x = read_non_negative_quantity(v, dimension);
      if (!(x > 0.0)) v.fail("expected a positive prior 1-sigma");
      return x;
    };
    if (auto v = prior->find("lever_arm")) config.extra_prior.lever_arm = positive_quantity(*v, Dimension::length);
    if (auto v = prior->find("quadratic_scale_factor")) {
      config.extra_prior.quadratic_scale_factor = positive_quantity(*v, Dimension::quadratic_scale_factor);
    }
    if (auto v = prior->find("g_sensitivity")) config.extra_prior.g_sensitivity = positive_quantity(*v, Dimension::g_sensitivity);
    if (auto v = prior->find("time_offset")) config.extra_prior.time_offset = positive_quantity(*v, Dimension::time);
    if (auto v = prior->find("attitude")) config.initial_attitude_sigma = read_non_negative_quantity(*v, Dimension::angle);
    if (auto v = prior->find("velocity_mps")) config.initial_velocity_sigma = positive_number(*v);
    if (auto v = prior->find("gyro")) read_triad_prior(*v, Dimension::angular_rate, config.gyro_prior);
    if (auto v = prior->find("accelerometer")) read_triad_prior(*v, Dimension::acceleration, config.accel_prior);
  }
  if (auto v = root.find("initial_estimate")) {
    ImuParameters initial;
    if (v->is_string()) {
      std::filesystem::path p(v->string());
      if (p.is_relative()) p = std::filesystem::path(base_folder) / p;
      initial = load_imu_parameters(p.string());
      config.extra_initial = load_imu_extra(p.string());
    } else {
      initial = read_imu_parameters(*v);
      if (auto extra = v->find("real_data_terms")) config.extra_initial = read_imu_extra(*extra);
    }
    config.gyro_initial = initial.gyro;
    config.accel_initial = initial.accelerometer;
  }
  if (auto rw = root.find("bias_random_walk")) {
    reject_unknown_members(*rw, {"gyro", "accelerometer"});
    if (auto v = rw->find("gyro")) config.gyro_bias_random_walk = v->number_in(0.0, 1.0);
    if (auto v = rw->find("accelerometer")) config.accel_bias_random_walk = v->number_in(0.0, 1.0);
  }
  if (auto v = root.find("gate_probability")) {
    config.gate_probability = v->number_in(0.0, 1.0);
    if (config.gate_probability >= 1.0) v->fail("expected a probability below 1 (0 disables the gate)");
  }
  if (auto v = root.find("max_consecutive_rejections")) {
    const std::uint64_t n = v->unsigned_integer();
    if (n < 1 || n > 1000000) v->fail("expected a whole number in [1, 1000000]");
    config.max_consecutive_rejections = static_cast<int>(n);
  }
  if (auto passes = root.find("passes")) {
    reject_unknown_members(*passes, {"max", "convergence_sigma", "prior_inflation"});
    if (auto v = passes->find("prior_inflation")) config.pass_prior_inflation = positive_number(*v);
    if (auto v = passes->find("max")) {
      const std::uint64_t n = v->unsigned_integer();
      if (n < 1 || n > 100) v->fail("expected a whole number of passes in [1, 100]");
      config.max_passes = static_cast<int>(n);
    }
    if (auto v = passes->find("convergence_sigma")) config.pass_convergence = positive_number(*v);
  }
  if (auto v = root.find("history_interval_s")) config.history_interval = positive_number(*v);
}

void load_calibration_config(const std::string& path, CalibrationConfig& config) {
  const nlohmann::json doc = load_json_file(path);
  const std::string folder = std::filesystem::path(path).parent_path().string();
  apply_calibration_config(JsonView(doc, path), folder.empty() ? "." : folder, config);
}

nlohmann::json calibration_settings_to_json(const CalibrationConfig& config) {
  nlohmann::json j;
  j["observe"] = to_string(config.observe);
  j["model"] = std::string(installation_model_name(config.model));
  j["filter_rate_hz"] = config.filter_rate_hz;
  j["noise"] = {{"gyro_arw_rad_per_sqrt_s", {config.noise.gyro_arw.x(), config.noise.gyro_arw.y(), config.noise.gyro_arw.z()}},
                {"accel_vrw_mps_per_sqrt_s", {config.noise.accel_vrw.x(), config.noise.accel_vrw.y(), config.noise.accel_vrw.z()}},
                {"velocity_observation_mps", config.velocity_noise},
                {"attitude_observation_rad", config.attitude_noise}};
  const auto triad = [](const TriadSigma& s) {
    return nlohmann::json{{"bias", s.bias}, {"scale_factor_error", s.scale_factor_error}, {"installation", s.installation}};
  };
  j["prior_sigma"] = {{"attitude_rad", config.initial_attitude_sigma},
                      {"velocity_mps", config.initial_velocity_sigma},
                      {"gyro", triad(config.gyro_prior)},
                      {"accelerometer", triad(config.accel_prior)}};
  j["initial_estimate"] = imu_parameters_to_json(ImuParameters{config.gyro_initial, config.accel_initial});
  j["bias_random_walk"] = {{"gyro", config.gyro_bias_random_walk}, {"accelerometer", config.accel_bias_random_walk}};
  // Real-data terms (issue 9): only when used, so that SPEC-model results are unchanged.
  if (config.extra_terms.any() || config.extra_initial.any()) {
    j["terms"] = to_string(config.extra_terms);
    j["prior_sigma"]["lever_arm_m"] = config.extra_prior.lever_arm;
    j["prior_sigma"]["quadratic_scale_factor_per_mps2"] = config.extra_prior.quadratic_scale_factor;
    j["prior_sigma"]["g_sensitivity_radps_per_mps2"] = config.extra_prior.g_sensitivity;
    j["prior_sigma"]["time_offset_s"] = config.extra_prior.time_offset;
    j["initial_estimate"]["real_data_terms"] = imu_extra_to_json(config.extra_initial);
  }
  j["gate_probability"] = config.gate_probability;
  j["max_passes"] = config.max_passes;
  j["pass_convergence_sigma"] = config.pass_convergence;
  j["pass_prior_inflation"] = config.pass_prior_inflation;
  j["site"] = {{"latitude_rad", config.site.latitude}, {"longitude_rad", config.site.longitude}, {"height_m", config.site.height}};
  if (config.gravity.surveyed_gravity) {
    j["gravity_mps2"] = *config.gravity.surveyed_gravity;
  } else {
    j["gravity_mps2"] = nullptr;
  }
  return j;
}

}  // namespace sinscal::io
