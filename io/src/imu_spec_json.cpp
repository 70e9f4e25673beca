#include "sinscal/io/imu_spec_json.hpp"

#include <stdexcept>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/unit_strings.hpp"

namespace sinscal::io {

namespace {

// A fixed vector: [3] of quantities or one quantity for all axes.
Vector3 read_vector(const JsonView& value, Dimension dimension, bool non_negative) {
  const auto one = [&](const JsonView& v) {
    return non_negative ? read_non_negative_quantity(v, dimension) : read_quantity(v, dimension);
  };
  if (value.is_array()) {
    if (value.size() != 3) {
      value.fail_expected("an array of 3 values or one value for all three axes");
    }
    return Vector3(one(value.at(0)), one(value.at(1)), one(value.at(2)));
  }
  if (value.is_number() || value.is_string()) {
    return Vector3::Constant(one(value));
  }
  value.fail_expected("an array of 3 values, one value, or {\"sigma\": ...}");
}

// A 3x3 installation matrix with zero diagonal; `allow_scalar` for sigmas (all six off-diagonals).
Matrix3 read_installation(const JsonView& value, bool non_negative, bool allow_scalar) {
  const auto one = [&](const JsonView& v) {
    return non_negative ? read_non_negative_quantity(v, Dimension::angle) : read_quantity(v, Dimension::angle);
  };
  Matrix3 M = Matrix3::Zero();
  if (allow_scalar && (value.is_number() || value.is_string())) {
    const double s = one(value);
    M.setConstant(s);
    M.diagonal().setZero();
    return M;
  }
  bool shape = value.is_array() && value.size() == 3;
  for (std::size_t i = 0; shape && i < 3; ++i) {
    shape = value.raw()[i].is_array() && value.raw()[i].size() == 3;
  }
  if (!shape) {
    value.fail_expected(allow_scalar ? "a 3x3 array or one value for the six off-diagonal entries"
                                     : "a 3x3 array (zero diagonal) or {\"sigma\": ...}");
  }
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      const JsonView entry = value.at(i).at(j);
      const double x = one(entry);
      if (i == j && x != 0.0) {
        entry.fail("expected 0 on the diagonal of an installation matrix (dC has a zero diagonal)");
      }
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = x;
    }
  }
  return M;
}

bool is_draw(const JsonView& value) { return value.is_object(); }

void read_vector_term(const JsonView& triad, const std::string& name, Dimension dimension, Vector3& fixed,
                      Vector3& sigma) {
  const std::optional<JsonView> term = triad.find(name);
  if (!term) return;
  if (is_draw(*term)) {
    reject_unknown_members(*term, {"value", "sigma"});
    sigma = read_vector(term->at("sigma"), dimension, true);
    if (const std::optional<JsonView> value = term->find("value")) {
      fixed = read_vector(*value, dimension, false);
    }
  } else {
    fixed = read_vector(*term, dimension, false);
  }
}

// A 3 x 3 matrix [[row 0], [row 1], [row 2]] of quantities.
Matrix3 read_matrix(const JsonView& value, Dimension dimension) {
  bool shape = value.is_array() && value.size() == 3;
  for (std::size_t i = 0; shape && i < 3; ++i) shape = value.at(i).is_array() && value.at(i).size() == 3;
  if (!shape) value.fail_expected("a 3 x 3 array [[..], [..], [..]]");
  Matrix3 M;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      M(static_cast<int>(i), static_cast<int>(j)) = read_quantity(value.at(i).at(j), dimension);
    }
  }
  return M;
}

void read_triad(const JsonView& triad, bool gyro, TriadErrorSpec& errors, TriadNoiseSpec& noise, ImuExtraErrors& extra) {
  const std::string white = gyro ? "angle_random_walk" : "velocity_random_walk";
  if (gyro) {
    reject_unknown_members(triad, {"bias", "scale_factor_error", "installation", white, "bias_instability", "g_sensitivity",
                                   "scale_factor_asymmetry", "rate_scale_factor"});
    if (const std::optional<JsonView> g = triad.find("g_sensitivity")) {
      extra.gyro_g_sensitivity = read_matrix(*g, Dimension::g_sensitivity);
    }
    if (const std::optional<JsonView> a = triad.find("scale_factor_asymmetry")) {
      extra.gyro_scale_factor_asymmetry = read_vector(*a, Dimension::dimensionless, false);
    }
    if (const std::optional<JsonView> c = triad.find("rate_scale_factor")) {
      extra.gyro_rate_scale_factor = read_vector(*c, Dimension::rate_scale_factor, false);
    }
  } else {
    reject_unknown_members(triad, {"bias", "scale_factor_error", "installation", white, "bias_instability", "lever_arm",
                                   "quadratic_scale_factor", "cubic_scale_factor", "cross_coupling"});
    if (const std::optional<JsonView> arm = triad.find("lever_arm")) {
      // {"y": [x, y, z], "z": [x, y, z]}: the y and z accelerometers from the x accelerometer.
      reject_unknown_members(*arm, {"y", "z"});
      if (const std::optional<JsonView> y = arm->find("y")) extra.accel_lever_arm.col(1) = read_vector(*y, Dimension::length, false);
      if (const std::optional<JsonView> z = arm->find("z")) extra.accel_lever_arm.col(2) = read_vector(*z, Dimension::length, false);
    }
    if (const std::optional<JsonView> q = triad.find("quadratic_scale_factor")) {
      extra.accel_quadratic_scale_factor = read_vector(*q, Dimension::quadratic_scale_factor, false);
    }
    if (const std::optional<JsonView> k3 = triad.find("cubic_scale_factor")) {
      extra.accel_cubic_scale_factor = read_vector(*k3, Dimension::cubic_scale_factor, false);
    }
    if (const std::optional<JsonView> k = triad.find("cross_coupling")) {
      extra.accel_cross_coupling = read_matrix(*k, Dimension::quadratic_scale_factor);
      for (std::size_t i = 0; i < 3; ++i) {
        if (extra.accel_cross_coupling(static_cast<int>(i), static_cast<int>(i)) != 0.0) {
          k->at(i).at(i).fail("expected 0 on the diagonal (accelerometer i's own square is quadratic_scale_factor)");
        }
      }
    }
  }
  const Dimension bias_dimension = gyro ? Dimension::angular_rate : Dimension::acceleration;
  read_vector_term(triad, "bias", bias_dimension, errors.fixed.bias, errors.sigma.bias);
  read_vector_term(triad, "scale_factor_error", Dimension::dimensionless, errors.fixed.scale_factor_error,
                   errors.sigma.scale_factor_error);
  if (const std::optional<JsonView> installation = triad.find("installation")) {
    if (is_draw(*installation)) {
      reject_unknown_members(*installation, {"value", "sigma"});
      errors.sigma.installation = read_installation(installation->at("sigma"), true, true);
      if (const std::optional<JsonView> value = installation->find("value")) {
        errors.fixed.installation = read_installation(*value, false, false);
      }
    } else {
      errors.fixed.installation = read_installation(*installation, false, false);
    }
  }
  if (const std::optional<JsonView> density = triad.find(white)) {
    noise.white_noise_density =
        read_non_negative_quantity(*density, gyro ? Dimension::angle_random_walk : Dimension::velocity_random_walk);
  }
  if (const std::optional<JsonView> instability = triad.find("bias_instability")) {
    reject_unknown_members(*instability, {"sigma", "correlation_time"});
    noise.bias_instability = read_non_negative_quantity(instability->at("sigma"), bias_dimension);
    const JsonView time = instability->at("correlation_time");
    noise.bias_correlation_time = read_non_negative_quantity(time, Dimension::time);
    if (!(noise.bias_correlation_time > 0.0)) {
      time.fail("expected a positive correlation time");
    }
  }
  // 1 + k must stay positive for the sensor model to be invertible.
  if ((errors.fixed.scale_factor_error.array() <= -1.0).any()) {
    triad.at("scale_factor_error").fail("expected scale-factor errors above -1 (1 + k must be positive)");
  }
}

// "temperature": {"profile": [[t, T], ...], "reference_c": T0, "gyro": {"bias_per_degc": ...,
// "scale_factor_error_per_degc": ...}, "accelerometer": {...}} (docs/simulator.md). A coefficient
// is written in its parameter's unit and means that much per degC ("0.002 deg/h": 0.002 deg/h/degC).
TemperatureSpec read_temperature(const JsonView& value) {
  if (!value.is_object()) value.fail_expected("{\"profile\": [[t, degC], ...], \"reference_c\": ..., \"gyro\": {...}, ...}");
  reject_unknown_members(value, {"profile", "reference_c", "gyro", "accelerometer"});
  TemperatureSpec t;
  const JsonView profile = value.at("profile");
  if (!profile.is_array() || profile.size() == 0) profile.fail_expected("a non-empty array of [time, degC] points");
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const JsonView point = profile.at(i);
    if (!point.is_array() || point.size() != 2) point.fail_expected("a point [time, degC] (time in s or e.g. \"10 min\")");
    const double time = read_quantity(point.at(0), Dimension::time);
    const double celsius = point.at(1).number();
    if (!(celsius >= -273.15 && celsius <= 200.0)) point.at(1).fail("expected a temperature in degC within [-273.15, 200]");
    if (i > 0 && !(time > t.profile.back()[0])) point.at(0).fail("expected times that increase along the profile");
    t.profile.push_back({time, celsius});
  }
  if (const std::optional<JsonView> reference = value.find("reference_c")) t.reference_c = reference->number();
  const auto triad = [&](const char* name, Dimension bias_dimension, Vector3& bias, Vector3& scale_factor) {
    const std::optional<JsonView> v = value.find(name);
    if (!v) return;
    reject_unknown_members(*v, {"bias_per_degc", "scale_factor_error_per_degc"});
    if (const std::optional<JsonView> b = v->find("bias_per_degc")) bias = read_vector(*b, bias_dimension, false);
    if (const std::optional<JsonView> k = v->find("scale_factor_error_per_degc")) {
      scale_factor = read_vector(*k, Dimension::dimensionless, false);
    }
  };
  triad("gyro", Dimension::angular_rate, t.gyro_bias_per_degc, t.gyro_scale_factor_per_degc);
  triad("accelerometer", Dimension::acceleration, t.accel_bias_per_degc, t.accel_scale_factor_per_degc);
  return t;
}

}  // namespace

ImuSpec read_imu_spec(const JsonView& root) {
  if (!root.is_object()) {
    root.fail_expected("an IMU spec object {\"gyro\": {...}, \"accelerometer\": {...}, ...}");
  }
  reject_unknown_members(root, {"description", "gyro", "accelerometer", "reference_attitude_noise",
                                "reference_decimation", "time_offset", "table_lever_arm", "quantisation", "temperature"});
  if (const std::optional<JsonView> description = root.find("description")) {
    (void)description->string();
  }
  ImuSpec spec;
  if (const std::optional<JsonView> gyro = root.find("gyro")) {
    read_triad(*gyro, true, spec.gyro, spec.gyro_noise, spec.extra);
  }
  if (const std::optional<JsonView> accelerometer = root.find("accelerometer")) {
    read_triad(*accelerometer, false, spec.accelerometer, spec.accelerometer_noise, spec.extra);
  }
  if (const std::optional<JsonView> noise = root.find("reference_attitude_noise")) {
    spec.reference_attitude_noise = read_non_negative_quantity(*noise, Dimension::angle);
  }
  if (const std::optional<JsonView> offset = root.find("time_offset")) {
    spec.extra.time_offset = read_quantity(*offset, Dimension::time);  // accelerometer lag behind the gyro
  }
  if (const std::optional<JsonView> arm = root.find("table_lever_arm")) {
    // The mounting: the IMU reference point from the table's rotation centre, in b.
    if (!arm->is_array()) arm->fail_expected("an array of 3 lengths [x, y, z] (m, or e.g. \"5 cm\")");
    spec.table_lever_arm = read_vector(*arm, Dimension::length, false);
  }
  if (const std::optional<JsonView> decimation = root.find("reference_decimation")) {
    spec.reference_decimation = static_cast<std::size_t>(decimation->unsigned_integer());
    if (spec.reference_decimation == 0) {
      decimation->fail("expected a whole number >= 1, got 0");
    }
  }
  if (const std::optional<JsonView> quantisation = root.find("quantisation")) {
    // Pulse outputs in the IMU's own axes (simulator/pulse_counter.hpp): the weight of one count.
    if (!quantisation->is_object()) {
      quantisation->fail_expected("{\"gyro\": ANGLE, \"accelerometer\": VELOCITY} (e.g. \"1 arcsec\", \"1e-4 m/s\")");
    }
    reject_unknown_members(*quantisation, {"gyro", "accelerometer"});
    const auto weight = [](const JsonView& value, Dimension dimension) {
      const double w = read_quantity(value, dimension);
      if (!(w > 0.0)) value.fail("expected a positive pulse weight, got " + value.raw().dump());
      return w;
    };
    if (const std::optional<JsonView> g = quantisation->find("gyro")) spec.quantisation.gyro = weight(*g, Dimension::angle);
    if (const std::optional<JsonView> a = quantisation->find("accelerometer")) {
      spec.quantisation.accelerometer = weight(*a, Dimension::velocity);
    }
  }
  if (const std::optional<JsonView> temperature = root.find("temperature")) spec.temperature = read_temperature(*temperature);
  try {
    validate(spec);
  } catch (const std::invalid_argument& e) {
    throw_input_error(root.file(), "", e.what());
  }
  return spec;
}

ImuSpec load_imu_spec(const std::string& path) {
  const nlohmann::json document = load_json_file(path);
  return read_imu_spec(JsonView(document, path));
}

}  // namespace sinscal::io
