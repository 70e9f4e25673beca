#include "sinscal/io/calibration_config.hpp"

#include <cmath>
#include <filesystem>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/term_names.hpp"
#include "sinscal/io/unit_strings.hpp"

namespace sinscal::io {

namespace {

// A table lever arm beyond this is a unit mistake (mm or cm written as m), not a turntable [m].
constexpr double kMaxTableLeverArm = 10.0;

// The config's unknown members are listed sorted (the range and glitch members: quoted, as written).
void reject_unknown_config_members(const JsonView& object, const std::vector<std::string>& known) {
  reject_unknown_members(object, known, MemberList::sorted);
}

double positive_number(const JsonView& v) {
  const double x = v.number();
  if (!(x > 0.0)) v.fail("expected a positive number, got " + format_double(x));
  return x;
}

void read_triad_prior(const JsonView& object, Dimension bias_dimension, TriadSigma& prior) {
  reject_unknown_config_members(object, {"bias", "scale_factor_error", "installation"});
  if (auto v = object.find("bias")) prior.bias = read_non_negative_quantity(*v, bias_dimension);
  if (auto v = object.find("scale_factor_error")) prior.scale_factor_error = read_non_negative_quantity(*v, Dimension::dimensionless);
  if (auto v = object.find("installation")) prior.installation = read_non_negative_quantity(*v, Dimension::angle);
}

GimbalAxis read_gimbal_axis(const JsonView& v) {
  const std::string text = v.is_string() ? v.string() : "";
  GimbalAxis axis;
  std::string name = text;
  if (!name.empty() && (name[0] == '+' || name[0] == '-')) {
    axis.sign = name[0] == '-' ? -1.0 : 1.0;
    name = name.substr(1);
  }
  if (name == "x") {
    axis.index = 0;
  } else if (name == "y") {
    axis.index = 1;
  } else if (name == "z") {
    axis.index = 2;
  } else {
    v.fail_expected("an axis of the parent frame: \"x\", \"y\", \"z\", \"-x\", \"-y\" or \"-z\"");
  }
  return axis;
}

TurntableGeometry read_turntable(const JsonView& object) {
  reject_unknown_config_members(object, {"axes", "zero_offsets", "azimuth", "level"});
  TurntableGeometry g;
  if (auto axes = object.find("axes")) {
    reject_unknown_config_members(*axes, {"outer", "middle", "inner"});
    if (auto v = axes->find("outer")) g.outer = read_gimbal_axis(*v);
    if (auto v = axes->find("middle")) g.middle = read_gimbal_axis(*v);
    if (auto v = axes->find("inner")) g.inner = read_gimbal_axis(*v);
    if (g.outer.index == g.middle.index || g.middle.index == g.inner.index) {
      axes->fail("expected the middle axis orthogonal to the outer and to the inner axis");
    }
  }
  if (auto offsets = object.find("zero_offsets")) {
    reject_unknown_config_members(*offsets, {"outer", "middle", "inner"});
    if (auto v = offsets->find("outer")) g.zero_offset(0) = read_quantity(*v, Dimension::angle);
    if (auto v = offsets->find("middle")) g.zero_offset(1) = read_quantity(*v, Dimension::angle);
    if (auto v = offsets->find("inner")) g.zero_offset(2) = read_quantity(*v, Dimension::angle);
  }
  if (auto v = object.find("azimuth")) g.azimuth = read_quantity(*v, Dimension::angle);
  if (auto level = object.find("level")) {
    reject_unknown_config_members(*level, {"x", "y"});
    if (auto v = level->find("x")) g.level_x = read_quantity(*v, Dimension::angle);
    if (auto v = level->find("y")) g.level_y = read_quantity(*v, Dimension::angle);
  }
  return g;
}

// A rest-detection threshold in the settings: null when it is taken from the data (0 in the config).
nlohmann::json threshold_json(double threshold) {
  return threshold > 0.0 ? nlohmann::json(threshold) : nlohmann::json(nullptr);
}

}  // namespace

void apply_glitch_config(const JsonView& root, GlitchConfig& config) {
  if (auto range = root.find("imu_range")) {
    // {"gyro": "1000 deg/s", "accelerometer": "50 g"}: the sensors' measurement range per axis.
    reject_unknown_members(*range, {"gyro", "accelerometer"});
    if (auto v = range->find("gyro")) config.range.max_rate = read_non_negative_quantity(*v, Dimension::angular_rate);
    if (auto v = range->find("accelerometer")) {
      config.range.max_specific_force = read_non_negative_quantity(*v, Dimension::acceleration);
    }
    if (!(config.range.max_rate > 0.0) || !(config.range.max_specific_force > 0.0)) {
      range->fail("expected positive ranges");
    }
  }
  if (auto detection = root.find("glitch_detection")) {
    reject_unknown_members(*detection, {"enabled", "threshold_sigma", "table_angular_acceleration", "table_rate",
                                        "max_lever_arm_m", "reference_floor", "reference_relative", "max_fraction",
                                        "motion_dynamics_factor"});
    if (auto v = detection->find("enabled")) config.enabled = v->boolean();
    if (auto v = detection->find("threshold_sigma")) {
      config.spike_threshold_sigma = v->number_in(3.0, 1e6);
      config.reference_threshold_sigma = config.spike_threshold_sigma;
    }
    // [rad/s^2] (no unit strings: the unit tables have no angular acceleration).
    if (auto v = detection->find("table_angular_acceleration")) config.table_angular_acceleration = v->number_in(0.0, 1e6);
    if (auto v = detection->find("max_lever_arm_m")) config.max_lever_arm = v->number_in(0.0, 100.0);
    if (auto v = detection->find("table_rate")) config.table_rate = read_non_negative_quantity(*v, Dimension::angular_rate);
    if (auto v = detection->find("reference_floor")) config.reference_floor = read_non_negative_quantity(*v, Dimension::angle);
    if (auto v = detection->find("reference_relative")) config.reference_relative = v->number_in(0.0, 1.0);
    if (auto v = detection->find("max_fraction")) config.max_glitch_fraction = v->number_in(0.0, 1.0);
    if (auto v = detection->find("motion_dynamics_factor")) config.motion_dynamics_factor = v->number_in(0.0, 1e6);
  }
}

namespace {

// "terms": the real-data terms to estimate, ["size-effect", ...] or "size-effect,time-offset".
ImuExtraTerms read_extra_terms(const JsonView& v) {
  std::string list;
  if (v.is_string()) {
    list = v.string();
  } else if (v.is_array()) {
    for (std::size_t i = 0; i < v.size(); ++i) list += (i ? "," : "") + v.at(i).string();
  } else {
    v.fail_expected("a list of terms [\"size-effect\", \"quadratic-scale-factor\", \"g-sensitivity\", \"time-offset\"]");
  }
  try {
    return parse_imu_extra_terms(list);
  } catch (const std::invalid_argument& e) {
    v.fail(e.what());
  }
}

// "table_lever_arm": {"value_m": [x, y, z]}, the IMU reference point from the table's rotation
// centre, in b [m].
Vector3 read_table_lever_arm(const JsonView& arm) {
  reject_unknown_config_members(arm, {"value_m"});
  const JsonView value = arm.at("value_m");
  if (!value.is_array() || value.size() != 3) value.fail_expected("an array of 3 numbers [x, y, z] in m");
  Vector3 r = Vector3::Zero();
  for (std::size_t i = 0; i < 3; ++i) {
    const JsonView entry = value.at(i);
    const double x = entry.number();
    if (std::abs(x) > kMaxTableLeverArm) {
      entry.fail("expected a length in m within +-" + std::to_string(static_cast<int>(kMaxTableLeverArm)) +
                 " m (the IMU's offset from the table's rotation centre), got " + format_double(x));
    }
    r(static_cast<int>(i)) = x;
  }
  return r;
}

void read_rest_detection(const JsonView& rest, RestDetectionConfig& detection) {
  reject_unknown_config_members(rest, {"window_s", "gyro_threshold", "accel_threshold", "min_rest_s", "gyro_level"});
  if (auto v = rest.find("window_s")) detection.window = positive_number(*v);
  if (auto v = rest.find("gyro_threshold")) {
    detection.gyro_threshold = read_non_negative_quantity(*v, Dimension::angular_rate);
    if (!(detection.gyro_threshold > 0.0)) v->fail("expected a positive angular rate");
  }
  if (auto v = rest.find("accel_threshold")) {
    detection.accel_threshold = read_non_negative_quantity(*v, Dimension::acceleration);
    if (!(detection.accel_threshold > 0.0)) v->fail("expected a positive acceleration");
  }
  if (auto v = rest.find("min_rest_s")) detection.min_rest_duration = read_non_negative_quantity(*v, Dimension::time);
  if (auto v = rest.find("gyro_level")) {
    const std::string level = v->string();
    if (level == "earth_rate") {
      detection.level_from_still_data = false;
    } else if (level == "still_data") {
      detection.level_from_still_data = true;
    } else {
      v->fail("expected \"earth_rate\" (the rate at rest is Earth rate) or \"still_data\" (the data's own still rate: "
              "a MEMS gyro's bias hides Earth rate), got \"" + level + "\"");
    }
  }
}

// "self_alignment": runs without a reference of IMUs whose gyro bias hides Earth rate (docs/reference_formats.md).
void read_self_alignment(const JsonView& v, SelfAlignmentSettings& settings) {
  reject_unknown_config_members(v, {"heading", "initial_estimate", "gravity_magnitude_at_rest"});
  if (auto h = v.find("heading")) {
    const std::string heading = h->string();
    if (heading == "earth_rate") {
      settings.heading_fixed_at_first_rest = false;
    } else if (heading == "first_rest") {
      settings.heading_fixed_at_first_rest = true;
    } else {
      h->fail("expected \"earth_rate\" (gyrocompassing) or \"first_rest\" (the frame fixed at the first rest), got \"" +
              heading + "\"");
    }
  }
  if (auto m = v.find("gravity_magnitude_at_rest")) settings.gravity_magnitude_at_rest = m->boolean();
  if (auto i = v.find("initial_estimate")) {
    const std::string start = i->string();
    if (start == "config") {
      settings.multi_position_start = false;
    } else if (start == "multi_position") {
      settings.multi_position_start = true;
    } else {
      i->fail("expected \"config\" (the config's initial_estimate) or \"multi_position\" (fitted over the rests), got \"" +
              start + "\"");
    }
  }
}

void read_noise(const JsonView& noise, NoiseSettings& settings) {
  reject_unknown_config_members(noise, {"gyro_arw", "accel_vrw", "velocity_observation_mps", "attitude_observation"});
  if (auto v = noise.find("gyro_arw")) {
    settings.gyro_arw = Vector3::Constant(read_non_negative_quantity(*v, Dimension::angle_random_walk));
  }
  if (auto v = noise.find("accel_vrw")) {
    settings.accel_vrw = Vector3::Constant(read_non_negative_quantity(*v, Dimension::velocity_random_walk));
  }
  if (auto v = noise.find("velocity_observation_mps")) settings.velocity_observation = positive_number(*v);
  if (auto v = noise.find("attitude_observation")) {
    settings.attitude_observation = read_non_negative_quantity(*v, Dimension::angle);
    if (!(settings.attitude_observation > 0.0)) v->fail("expected a positive angle");
  }
}

void read_prior(const JsonView& prior, PriorSettings& settings) {
  reject_unknown_config_members(prior, {"attitude", "velocity_mps", "gyro", "accelerometer", "lever_arm",
                                        "quadratic_scale_factor", "g_sensitivity", "time_offset", "table_lever_arm",
                                        "scale_factor_asymmetry", "rate_scale_factor", "cubic_scale_factor", "cross_coupling"});
  const auto positive_quantity = [](const JsonView& v, Dimension dimension) {
    const double x = read_non_negative_quantity(v, dimension);
    if (!(x > 0.0)) v.fail("expected a positive prior 1-sigma");
    return x;
  };
  if (auto v = prior.find("lever_arm")) settings.extra.lever_arm = positive_quantity(*v, Dimension::length);
  if (auto v = prior.find("quadratic_scale_factor")) {
    settings.extra.quadratic_scale_factor = positive_quantity(*v, Dimension::quadratic_scale_factor);
  }
  if (auto v = prior.find("g_sensitivity")) settings.extra.g_sensitivity = positive_quantity(*v, Dimension::g_sensitivity);
  if (auto v = prior.find("time_offset")) settings.extra.time_offset = positive_quantity(*v, Dimension::time);
  if (auto v = prior.find("table_lever_arm")) settings.extra.table_lever_arm = positive_quantity(*v, Dimension::length);
  if (auto v = prior.find("scale_factor_asymmetry")) {
    settings.extra.scale_factor_asymmetry = positive_quantity(*v, Dimension::dimensionless);
  }
  if (auto v = prior.find("rate_scale_factor")) settings.extra.rate_scale_factor = positive_quantity(*v, Dimension::rate_scale_factor);
  if (auto v = prior.find("cubic_scale_factor")) settings.extra.cubic_scale_factor = positive_quantity(*v, Dimension::cubic_scale_factor);
  if (auto v = prior.find("cross_coupling")) settings.extra.cross_coupling = positive_quantity(*v, Dimension::quadratic_scale_factor);
  if (auto v = prior.find("attitude")) settings.attitude_sigma = read_non_negative_quantity(*v, Dimension::angle);
  if (auto v = prior.find("velocity_mps")) settings.velocity_sigma = positive_number(*v);
  if (auto v = prior.find("gyro")) read_triad_prior(*v, Dimension::angular_rate, settings.gyro);
  if (auto v = prior.find("accelerometer")) read_triad_prior(*v, Dimension::acceleration, settings.accel);
}

// "initial_estimate": a parameter file (relative to the config's folder) or the parameters inline.
void read_initial_estimate(const JsonView& v, const std::string& base_folder, InitialEstimate& initial) {
  ImuParameters parameters;
  if (v.is_string()) {
    std::filesystem::path p(v.string());
    if (p.is_relative()) p = std::filesystem::path(base_folder) / p;
    parameters = load_imu_parameters(p.string());
    initial.extra = load_imu_extra(p.string());
  } else {
    parameters = read_imu_parameters(v);
    if (auto extra = v.find("real_data_terms")) initial.extra = read_imu_extra(*extra);
  }
  initial.gyro = parameters.gyro;
  initial.accel = parameters.accelerometer;
}

}  // namespace

void apply_calibration_config(const JsonView& root, const std::string& base_folder, CalibrationConfig& config) {
  reject_unknown_config_members(root, {"description", "filter_rate_hz", "noise", "prior", "initial_estimate", "bias_random_walk",
                                "gate_probability", "max_consecutive_rejections", "passes", "history_interval_s",
                                "terms", "turntable", "rest_detection", "table_lever_arm", "imu_range",
                                "glitch_detection", "self_alignment"});
  // A note for the reader of the file (what IMU, whose settings), not read further.
  if (auto v = root.find("description"); v && !v->is_string()) v->fail_expected("a string");
  apply_glitch_config(root, config.glitches);
  if (auto v = root.find("terms")) config.extra_terms = read_extra_terms(*v);
  if (auto v = root.find("table_lever_arm")) config.table_lever_arm = read_table_lever_arm(*v);
  if (auto v = root.find("turntable")) config.turntable = read_turntable(*v);
  if (auto v = root.find("rest_detection")) read_rest_detection(*v, config.rest_detection);
  if (auto v = root.find("self_alignment")) read_self_alignment(*v, config.self_alignment);
  if (auto v = root.find("filter_rate_hz")) config.filter_rate_hz = positive_number(*v);
  if (auto v = root.find("noise")) read_noise(*v, config.noise);
  if (auto v = root.find("prior")) read_prior(*v, config.prior);
  if (auto v = root.find("initial_estimate")) read_initial_estimate(*v, base_folder, config.initial);
  if (auto rw = root.find("bias_random_walk")) {
    reject_unknown_config_members(*rw, {"gyro", "accelerometer"});
    if (auto v = rw->find("gyro")) config.noise.gyro_bias_random_walk = v->number_in(0.0, 1.0);
    if (auto v = rw->find("accelerometer")) config.noise.accel_bias_random_walk = v->number_in(0.0, 1.0);
  }
  if (auto v = root.find("gate_probability")) {
    config.gate.probability = v->number_in(0.0, 1.0);
    if (config.gate.probability >= 1.0) v->fail("expected a probability below 1 (0 disables the gate)");
  }
  if (auto v = root.find("max_consecutive_rejections")) {
    const std::uint64_t n = v->unsigned_integer();
    if (n < 1 || n > 1000000) v->fail("expected a whole number in [1, 1000000], got " + std::to_string(n));
    config.gate.max_consecutive_rejections = static_cast<int>(n);
  }
  if (auto passes = root.find("passes")) {
    reject_unknown_config_members(*passes, {"max", "convergence_sigma", "prior_inflation"});
    if (auto v = passes->find("prior_inflation")) config.passes.prior_inflation = positive_number(*v);
    if (auto v = passes->find("max")) {
      const std::uint64_t n = v->unsigned_integer();
      if (n < 1 || n > 100) v->fail("expected a whole number of passes in [1, 100], got " + std::to_string(n));
      config.passes.max = static_cast<int>(n);
    }
    if (auto v = passes->find("convergence_sigma")) config.passes.convergence = positive_number(*v);
  }
  if (auto v = root.find("history_interval_s")) config.history_interval = positive_number(*v);
}

void load_calibration_config(const std::string& path, CalibrationConfig& config) {
  const nlohmann::json doc = load_json_file(path);
  const std::string folder = std::filesystem::path(path).parent_path().string();
  apply_calibration_config(JsonView(doc, path), folder.empty() ? "." : folder, config);
}

CalibrationConfig command_config(const std::string& config_path, InstallationModel model,
                                 const std::optional<ImuExtraTerms>& terms) {
  CalibrationConfig config;
  if (!config_path.empty()) load_calibration_config(config_path, config);
  config.model = model;
  if (terms) config.extra_terms = *terms;
  return config;
}

nlohmann::json calibration_settings_to_json(const CalibrationConfig& config) {
  nlohmann::json j;
  j["observe"] = std::string(observation_name(config.observe));
  j["model"] = std::string(installation_model_name(config.model));
  j["filter_rate_hz"] = config.filter_rate_hz;
  j["noise"] = {{"gyro_arw_rad_per_sqrt_s", vector_json(config.noise.gyro_arw)},
                {"accel_vrw_mps_per_sqrt_s", vector_json(config.noise.accel_vrw)},
                {"velocity_observation_mps", config.noise.velocity_observation},
                {"attitude_observation_rad", config.noise.attitude_observation}};
  const auto triad = [](const TriadSigma& s) {
    return nlohmann::json{{"bias", s.bias}, {"scale_factor_error", s.scale_factor_error}, {"installation", s.installation}};
  };
  j["prior_sigma"] = {{"attitude_rad", config.prior.attitude_sigma},
                      {"velocity_mps", config.prior.velocity_sigma},
                      {"gyro", triad(config.prior.gyro)},
                      {"accelerometer", triad(config.prior.accel)}};
  j["initial_estimate"] = imu_parameters_to_json(ImuParameters{config.initial.gyro, config.initial.accel});
  j["bias_random_walk"] = {{"gyro", config.noise.gyro_bias_random_walk}, {"accelerometer", config.noise.accel_bias_random_walk}};
  // Real-data terms: only when used, so that SPEC-model results are unchanged.
  if (config.extra_terms.any() || config.initial.extra.any()) {
    j["terms"] = to_string(config.extra_terms);
    j["prior_sigma"]["lever_arm_m"] = config.prior.extra.lever_arm;
    j["prior_sigma"]["quadratic_scale_factor_per_mps2"] = config.prior.extra.quadratic_scale_factor;
    j["prior_sigma"]["g_sensitivity_radps_per_mps2"] = config.prior.extra.g_sensitivity;
    j["prior_sigma"]["time_offset_s"] = config.prior.extra.time_offset;
    j["initial_estimate"]["real_data_terms"] = imu_extra_to_json(config.initial.extra);
  }
  // The optional model terms' priors: only when estimated (results without them unchanged).
  if (config.extra_terms.scale_factor_asymmetry) j["prior_sigma"]["scale_factor_asymmetry"] = config.prior.extra.scale_factor_asymmetry;
  if (config.extra_terms.rate_scale_factor) j["prior_sigma"]["rate_scale_factor_per_radps"] = config.prior.extra.rate_scale_factor;
  if (config.extra_terms.cubic_scale_factor) j["prior_sigma"]["cubic_scale_factor_per_mps2_squared"] = config.prior.extra.cubic_scale_factor;
  if (config.extra_terms.cross_coupling) j["prior_sigma"]["cross_coupling_per_mps2"] = config.prior.extra.cross_coupling;
  if (config.extra_terms.table_lever_arm || !config.table_lever_arm.isZero(0.0)) {
    // Known value (term off) or initial estimate (term on) of the table lever arm.
    j["table_lever_arm"] = {{"value_m", {config.table_lever_arm.x(), config.table_lever_arm.y(), config.table_lever_arm.z()}},
                            {"estimated", config.extra_terms.table_lever_arm}};
    j["prior_sigma"]["table_lever_arm_m"] = config.prior.extra.table_lever_arm;
  }
  j["gate_probability"] = config.gate.probability;
  j["imu_range"] = {{"gyro_radps", config.glitches.range.max_rate},
                    {"accelerometer_mps2", config.glitches.range.max_specific_force}};
  j["max_passes"] = config.passes.max;
  j["pass_convergence_sigma"] = config.passes.convergence;
  j["pass_prior_inflation"] = config.passes.prior_inflation;
  j["rest_detection"] = {{"window_s", config.rest_detection.window},
                         // null: the threshold is taken from the data
                         {"gyro_threshold_radps", threshold_json(config.rest_detection.gyro_threshold)},
                         {"accel_threshold_mps2", threshold_json(config.rest_detection.accel_threshold)},
                         {"min_rest_s", config.rest_detection.min_rest_duration}};
  if (config.rest_detection.level_from_still_data) j["rest_detection"]["gyro_level"] = "still_data";
  if (config.self_alignment.heading_fixed_at_first_rest || config.self_alignment.multi_position_start) {
    j["self_alignment"] = {{"heading", config.self_alignment.heading_fixed_at_first_rest ? "first_rest" : "earth_rate"},
                           {"initial_estimate", config.self_alignment.multi_position_start ? "multi_position" : "config"}};
  }
  if (config.turntable) {
    const TurntableGeometry& g = *config.turntable;
    const auto axis = [](const GimbalAxis& a) { return std::string(a.sign < 0.0 ? "-" : "+") + "xyz"[a.index]; };
    j["turntable"] = {{"axes", {{"outer", axis(g.outer)}, {"middle", axis(g.middle)}, {"inner", axis(g.inner)}}},
                      {"zero_offsets_rad", {g.zero_offset(0), g.zero_offset(1), g.zero_offset(2)}},
                      {"azimuth_rad", g.azimuth},
                      {"level_rad", {g.level_x, g.level_y}}};
  }
  if (config.prior.attitude_sigma_n) {
    j["prior_sigma"]["attitude_enu_rad"] = {config.prior.attitude_sigma_n->x(), config.prior.attitude_sigma_n->y(),
                                            config.prior.attitude_sigma_n->z()};
  }
  j["site"] = {{"latitude_rad", config.site.latitude}, {"longitude_rad", config.site.longitude}, {"height_m", config.site.height}};
  if (config.gravity.surveyed_gravity) {
    j["gravity_mps2"] = *config.gravity.surveyed_gravity;
  } else {
    j["gravity_mps2"] = nullptr;
  }
  return j;
}

}  // namespace sinscal::io
