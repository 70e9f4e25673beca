#include "sinscal/simulator/imu_spec.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "sinscal/simulator/random.hpp"

namespace sinscal {

namespace {

void check_triad(const TriadErrors& e, const std::string& name, bool non_negative) {
  const bool finite = e.bias.allFinite() && e.scale_factor_error.allFinite() && e.installation.allFinite();
  if (!finite) {
    throw std::invalid_argument("IMU spec: " + name + " has a non-finite value");
  }
  if (e.installation.diagonal().cwiseAbs().maxCoeff() != 0.0) {
    throw std::invalid_argument("IMU spec: " + name + ".installation must have a zero diagonal");
  }
  if (non_negative && (e.bias.minCoeff() < 0.0 || e.scale_factor_error.minCoeff() < 0.0 ||
                       e.installation.minCoeff() < 0.0)) {
    throw std::invalid_argument("IMU spec: " + name + " has a negative 1-sigma");
  }
}

void check_noise(const TriadNoiseSpec& n, const std::string& name) {
  const auto bad = [](double x) { return !std::isfinite(x) || x < 0.0; };
  if (bad(n.white_noise_density) || bad(n.bias_instability) || bad(n.bias_correlation_time)) {
    throw std::invalid_argument("IMU spec: " + name + " noise values must be finite and non-negative");
  }
  if (n.bias_instability > 0.0 && !(n.bias_correlation_time > 0.0)) {
    throw std::invalid_argument("IMU spec: " + name + " bias instability needs a positive correlation time");
  }
}

TriadErrors draw(const TriadErrorSpec& spec, NormalSampler& normal) {
  TriadErrors e = spec.fixed;
  for (int i = 0; i < 3; ++i) {
    e.bias(i) += spec.sigma.bias(i) * normal();
  }
  for (int i = 0; i < 3; ++i) {
    e.scale_factor_error(i) += spec.sigma.scale_factor_error(i) * normal();
  }
  for (const auto& [i, j] : kInstallationEntries) {
    e.installation(i, j) += spec.sigma.installation(i, j) * normal();
  }
  return e;
}

}  // namespace

void validate(const ImuSpec& spec) {
  for (const double weight : {spec.quantisation.gyro, spec.quantisation.accelerometer}) {
    if (!std::isfinite(weight) || weight < 0.0) {
      throw std::invalid_argument("IMU spec: a quantisation pulse weight must be finite and non-negative");
    }
  }
  check_triad(spec.gyro.fixed, "gyro", false);
  check_triad(spec.gyro.sigma, "gyro sigma", true);
  check_triad(spec.accelerometer.fixed, "accelerometer", false);
  check_triad(spec.accelerometer.sigma, "accelerometer sigma", true);
  check_noise(spec.gyro_noise, "gyro");
  check_noise(spec.accelerometer_noise, "accelerometer");
  if (!spec.table_lever_arm.allFinite()) {
    throw std::invalid_argument("IMU spec: table_lever_arm has a non-finite value");
  }
  if (!std::isfinite(spec.reference_attitude_noise) || spec.reference_attitude_noise < 0.0) {
    throw std::invalid_argument("IMU spec: reference attitude noise must be finite and non-negative");
  }
  const ImuExtraErrors& x = spec.extra;
  if (!x.accel_lever_arm.allFinite() || !x.accel_quadratic_scale_factor.allFinite() ||
      !x.gyro_g_sensitivity.allFinite() || !std::isfinite(x.time_offset)) {
    throw std::invalid_argument("IMU spec: a real-data term (lever arm, quadratic scale factor, g-sensitivity, time offset) is not finite");
  }
  if (!x.gyro_scale_factor_asymmetry.allFinite() || !x.gyro_rate_scale_factor.allFinite() ||
      !x.accel_cubic_scale_factor.allFinite() || !x.accel_cross_coupling.allFinite()) {
    throw std::invalid_argument(
        "IMU spec: an optional model term (scale-factor asymmetry, rate scale factor, cubic scale factor, cross-coupling) is not finite");
  }
  if (!x.accel_cross_coupling.diagonal().isZero(0.0)) {
    throw std::invalid_argument("IMU spec: the accelerometer cross-coupling has a zero diagonal (the own square is quadratic_scale_factor)");
  }
  if (!x.accel_lever_arm.col(0).isZero(0.0)) {
    throw std::invalid_argument("IMU spec: the x accelerometer defines the origin of the lever arms: its lever arm must be zero");
  }
  if (spec.reference_decimation == 0) {
    throw std::invalid_argument("IMU spec: reference decimation must be at least 1");
  }
}

ImuParameters draw_parameters(const ImuSpec& spec, std::uint64_t seed) {
  validate(spec);
  NormalSampler normal(seed, RandomStream::parameters);
  ImuParameters truth;
  truth.gyro = draw(spec.gyro, normal);
  truth.accelerometer = draw(spec.accelerometer, normal);
  return truth;
}

}  // namespace sinscal
