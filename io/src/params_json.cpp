#include "sinscal/io/params_json.hpp"

#include <Eigen/LU>
#include <stdexcept>

#include "sinscal/io/format.hpp"

namespace sinscal::io {

TriadErrors read_triad_errors(const JsonView& triad) {
  if (!triad.is_object()) {
    triad.fail_expected("an object with members \"bias\", \"scale_factor_error\", \"installation\"");
  }
  TriadErrors errors;
  errors.bias = triad.at("bias").vector3();

  const JsonView scale = triad.at("scale_factor_error");
  errors.scale_factor_error = scale.vector3();
  for (std::size_t i = 0; i < 3; ++i) {
    const double k = errors.scale_factor_error(static_cast<Eigen::Index>(i));
    if (!(k > -1.0)) {
      scale.at(i).fail("expected a scale-factor error greater than -1 (1 + k must be positive), got " +
                       format_double(k));
    }
  }

  const JsonView installation = triad.at("installation");
  errors.installation = installation.matrix3();
  for (std::size_t i = 0; i < 3; ++i) {
    const double diagonal = errors.installation(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i));
    if (diagonal != 0.0) {
      installation.at(i).at(i).fail(
          "expected 0 on the diagonal (dC has a zero diagonal; scale-factor errors belong in "
          "scale_factor_error), got " +
          format_double(diagonal));
    }
  }
  const double det = (Matrix3::Identity() + errors.installation).determinant();
  if (!(det > 0.0)) {
    installation.fail("expected I + dC to be invertible and orientation-preserving (det > 0), got det = " +
                      format_double(det));
  }
  return errors;
}

ImuParameters read_imu_parameters(const JsonView& root) {
  if (!root.is_object()) {
    root.fail_expected("an object with members \"gyro\" and \"accelerometer\"");
  }
  ImuParameters parameters;
  parameters.gyro = read_triad_errors(root.at("gyro"));
  parameters.accelerometer = read_triad_errors(root.at("accelerometer"));
  return parameters;
}

ImuParameters load_imu_parameters(const std::string& path) {
  const nlohmann::json document = load_json_file(path);
  return read_imu_parameters(JsonView(document, path));
}

nlohmann::json imu_extra_to_json(const ImuExtraErrors& extra) {
  nlohmann::json out = nlohmann::json::object();
  out["accelerometer.lever_arm"] = matrix_json(extra.accel_lever_arm.transpose());  // row i = r_i
  out["accelerometer.quadratic_scale_factor"] = vector_json(extra.accel_quadratic_scale_factor);
  out["gyro.g_sensitivity"] = matrix_json(extra.gyro_g_sensitivity);
  out["time_offset"] = extra.time_offset;
  // The optional model terms: written when not zero (files without them stay as they were).
  if (!extra.gyro_scale_factor_asymmetry.isZero(0.0)) out["gyro.scale_factor_asymmetry"] = vector_json(extra.gyro_scale_factor_asymmetry);
  if (!extra.gyro_rate_scale_factor.isZero(0.0)) out["gyro.rate_scale_factor"] = vector_json(extra.gyro_rate_scale_factor);
  if (!extra.accel_cubic_scale_factor.isZero(0.0)) out["accelerometer.cubic_scale_factor"] = vector_json(extra.accel_cubic_scale_factor);
  if (!extra.accel_cross_coupling.isZero(0.0)) out["accelerometer.cross_coupling"] = matrix_json(extra.accel_cross_coupling);
  return out;
}

namespace {
Matrix3 read_number_matrix(const JsonView& value) {
  bool shape = value.is_array() && value.size() == 3;
  for (std::size_t i = 0; shape && i < 3; ++i) shape = value.at(i).is_array() && value.at(i).size() == 3;
  if (!shape) value.fail_expected("a 3 x 3 array of numbers");
  Matrix3 M;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) M(static_cast<int>(i), static_cast<int>(j)) = value.at(i).at(j).number();
  }
  return M;
}
}  // namespace

ImuExtraErrors read_imu_extra(const JsonView& object) {
  if (!object.is_object()) object.fail_expected("an object of real-data terms");
  ImuExtraErrors extra;
  if (auto v = object.find("accelerometer.lever_arm")) {
    extra.accel_lever_arm = read_number_matrix(*v).transpose();
    if (!extra.accel_lever_arm.col(0).isZero(0.0)) {
      v->at(0).fail("expected zeros (the x accelerometer is the origin of the lever arms)");
    }
  }
  if (auto v = object.find("accelerometer.quadratic_scale_factor")) {
    if (!v->is_array() || v->size() != 3) v->fail_expected("an array of 3 numbers");
    extra.accel_quadratic_scale_factor = Vector3(v->at(0).number(), v->at(1).number(), v->at(2).number());
  }
  if (auto v = object.find("gyro.g_sensitivity")) extra.gyro_g_sensitivity = read_number_matrix(*v);
  const auto read_number_vector = [](const JsonView& value) {
    if (!value.is_array() || value.size() != 3) value.fail_expected("an array of 3 numbers");
    return Vector3(value.at(0).number(), value.at(1).number(), value.at(2).number());
  };
  if (auto v = object.find("gyro.scale_factor_asymmetry")) extra.gyro_scale_factor_asymmetry = read_number_vector(*v);
  if (auto v = object.find("gyro.rate_scale_factor")) extra.gyro_rate_scale_factor = read_number_vector(*v);
  if (auto v = object.find("accelerometer.cubic_scale_factor")) extra.accel_cubic_scale_factor = read_number_vector(*v);
  if (auto v = object.find("accelerometer.cross_coupling")) {
    extra.accel_cross_coupling = read_number_matrix(*v);
    for (std::size_t i = 0; i < 3; ++i) {
      if (extra.accel_cross_coupling(static_cast<int>(i), static_cast<int>(i)) != 0.0) {
        v->at(i).at(i).fail("expected 0 on the diagonal (accelerometer i's own square is the quadratic scale factor)");
      }
    }
  }
  if (auto v = object.find("time_offset")) extra.time_offset = v->number();
  return extra;
}

ImuExtraErrors load_imu_extra(const std::string& path) {
  const nlohmann::json document = load_json_file(path);
  const JsonView root(document, path);
  if (root.is_object()) {
    if (auto v = root.find("real_data_terms")) return read_imu_extra(*v);
  }
  return ImuExtraErrors{};
}

Vector3 load_table_lever_arm(const std::string& path) {
  const nlohmann::json document = load_json_file(path);
  const JsonView root(document, path);
  Vector3 r = Vector3::Zero();
  if (!root.is_object()) return r;
  if (auto v = root.find("table_lever_arm")) {
    if (!v->is_array() || v->size() != 3) v->fail_expected("an array of 3 numbers [x, y, z] in m");
    for (std::size_t i = 0; i < 3; ++i) r(static_cast<int>(i)) = v->at(i).number();
  }
  return r;
}

nlohmann::json triad_errors_to_json(const TriadErrors& triad) {
  if (triad.installation.diagonal() != Vector3::Zero()) {
    throw std::invalid_argument("triad_errors_to_json: the installation matrix dC must have a zero diagonal");
  }
  nlohmann::json out = nlohmann::json::object();
  out["bias"] = vector_json(triad.bias);
  out["scale_factor_error"] = vector_json(triad.scale_factor_error);
  out["installation"] = matrix_json(triad.installation);
  return out;
}

nlohmann::json imu_parameters_to_json(const ImuParameters& parameters) {
  nlohmann::json out = nlohmann::json::object();
  out["gyro"] = triad_errors_to_json(parameters.gyro);
  out["accelerometer"] = triad_errors_to_json(parameters.accelerometer);
  return out;
}

nlohmann::json decomposition_angles_to_json(const DecompositionAngles& angles) {
  nlohmann::json out = nlohmann::json::object();
  out["mu"] = vector_json(angles.mu);
  out["eta"] = vector_json(angles.eta);
  out["mu_inf"] = angles.mu_inf;
  out["mu_l2"] = angles.mu_l2;
  out["eta_inf"] = angles.eta_inf;
  out["eta_l2"] = angles.eta_l2;
  return out;
}

nlohmann::json polar_decomposition_to_json(const PolarDecomposition& decomposition) {
  nlohmann::json out = nlohmann::json::object();
  out["exact"] = decomposition_angles_to_json(decomposition.exact);
  out["first_order"] = decomposition_angles_to_json(decomposition.first_order);
  return out;
}

nlohmann::json decomposition_to_json(const PolarDecomposition& gyro, const PolarDecomposition& accelerometer) {
  nlohmann::json out = nlohmann::json::object();
  out["gyro"] = polar_decomposition_to_json(gyro);
  out["accelerometer"] = polar_decomposition_to_json(accelerometer);
  return out;
}

nlohmann::json decomposition_to_json(const ImuParameters& parameters) {
  return decomposition_to_json(decompose_installation(parameters.gyro.installation),
                               decompose_installation(parameters.accelerometer.installation));
}

}  // namespace sinscal::io
