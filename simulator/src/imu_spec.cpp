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
  const TemperatureSpec& temperature = spec.temperature;
  for (std::size_t i = 0; i < temperature.profile.size(); ++i) {
    const std::array<double, 2>& point = temperature.profile[i];
    if (!std::isfinite(point[0]) || !std::isfinite(point[1])) {
      throw std::invalid_argument("IMU spec: temperature profile point " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && !(point[0] > temperature.profile[i - 1][0])) {
      throw std::invalid_argument("IMU spec: the temperature profile's times must increase (point " + std::to_string(i) + ")");
    }
  }
  if (!std::isfinite(temperature.reference_c) || !temperature.gyro_bias_per_degc.allFinite() ||
      !temperature.gyro_scale_factor_per_degc.allFinite() || !temperature.accel_bias_per_degc.allFinite() ||
      !temperature.accel_scale_factor_per_degc.allFinite()) {
    throw std::invalid_argument("IMU spec: a temperature coefficient or the reference temperature is not finite");
  }
  if (temperature.any() && (spec.extra.any() || !spec.table_lever_arm.isZero(0.0))) {
    throw std::invalid_argument(
        "IMU spec: a temperature profile does not combine with the real-data terms or a table lever arm in the simulator");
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

double temperature_at(const TemperatureSpec& temperature, double t) {
  const std::vector<std::array<double, 2>>& p = temperature.profile;
  if (p.empty()) throw std::invalid_argument("temperature_at: empty profile");
  if (t <= p.front()[0]) return p.front()[1];
  if (t >= p.back()[0]) return p.back()[1];
  std::size_t i = 1;
  while (p[i][0] < t) ++i;
  const double w = (t - p[i - 1][0]) / (p[i][0] - p[i - 1][0]);
  return p[i - 1][1] + w * (p[i][1] - p[i - 1][1]);
}

ImuParameters parameters_at_temperature(const ImuParameters& truth, const TemperatureSpec& temperature, double T) {
  const double dT = T - temperature.reference_c;
  ImuParameters p = truth;
  p.gyro.bias += temperature.gyro_bias_per_degc * dT;
  p.gyro.scale_factor_error += temperature.gyro_scale_factor_per_degc * dT;
  p.accelerometer.bias += temperature.accel_bias_per_degc * dT;
  p.accelerometer.scale_factor_error += temperature.accel_scale_factor_per_degc * dT;
  return p;
}

}  // namespace sinscal
