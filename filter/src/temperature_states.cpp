#include "sinscal/filter/temperature_states.hpp"

#include <string>
#include <vector>

namespace sinscal {

namespace {

// One group: its name, the triad it belongs to, and the triad state it scales (the bias or the
// scale-factor error; every installation model leads with bias[0..2], scale_factor_error[0..2]).
struct TemperatureGroup {
  const char* name;
  bool gyro;
  int triad_state;  // TriadParam::bias or TriadParam::scale_factor_error: offset in the triad block
};
constexpr TemperatureGroup kTemperatureGroups[] = {
    {kGyroBiasTemperatureGroup, true, TriadParam::bias},
    {kGyroScaleFactorTemperatureGroup, true, TriadParam::scale_factor_error},
    {kAccelBiasTemperatureGroup, false, TriadParam::bias},
    {kAccelScaleFactorTemperatureGroup, false, TriadParam::scale_factor_error}};

double prior_of(const TemperatureGroup& g, const TemperatureSettings& s) {
  if (g.gyro) return g.triad_state == TriadParam::bias ? s.gyro_bias_sigma : s.gyro_scale_factor_sigma;
  return g.triad_state == TriadParam::bias ? s.accel_bias_sigma : s.accel_scale_factor_sigma;
}

Quantity quantity_of(const TemperatureGroup& g) {
  if (g.triad_state == TriadParam::scale_factor_error) return Quantity::scale_factor_per_degc;
  return g.gyro ? Quantity::gyro_bias_per_degc : Quantity::accelerometer_bias_per_degc;
}

}  // namespace

TriadErrors at_temperature(const TriadErrors& at_reference, const TriadTemperatureCoefficients& c, double dT) {
  TriadErrors e = at_reference;
  e.bias += c.bias * dT;
  e.scale_factor_error += c.scale_factor_error * dT;
  return e;
}

void add_temperature_groups(StateLayout& layout, const TemperatureSettings& settings) {
  for (const TemperatureGroup& g : kTemperatureGroups) {
    std::vector<std::string> names;
    for (int i = 0; i < 3; ++i) names.push_back(std::string(g.name) + "[" + std::to_string(i) + "]");
    layout.add_group(g.name, quantity_of(g), names, Eigen::VectorXd::Constant(3, prior_of(g, settings)));
  }
}

bool has_temperature_groups(const StateLayout& layout) {
  return layout.find_group(kGyroBiasTemperatureGroup) != nullptr;
}

TemperatureCoefficients temperature_coefficients_from_state(const StateLayout& layout, const Eigen::VectorXd& state) {
  TemperatureCoefficients c;
  for (const TemperatureGroup& g : kTemperatureGroups) {
    const StateGroup* group = layout.find_group(g.name);
    if (group == nullptr) continue;
    TriadTemperatureCoefficients& t = g.gyro ? c.gyro : c.accelerometer;
    Vector3& v = g.triad_state == TriadParam::bias ? t.bias : t.scale_factor_error;
    v = state.segment<3>(group->offset);
  }
  return c;
}

void add_temperature_columns(const StateLayout& layout, double dT, ErrorDynamics& F) {
  const int p0 = layout.parameter_offset();
  for (const TemperatureGroup& g : kTemperatureGroups) {
    const StateGroup* group = layout.find_group(g.name);
    if (group == nullptr) continue;
    const TriadStateBlock& block = g.gyro ? layout.gyro() : layout.accelerometer();
    // d e(T) / d c = dT d e / d e0 (chain rule on e(T) = e0 + c dT): both row blocks (the gyro's
    // velocity rows and the accelerometer's attitude rows are zero in the triad's columns too).
    F.F_np.middleCols(group->offset - p0, 3) = dT * F.F_np.middleCols(block.offset + g.triad_state - p0, 3);
  }
}

}  // namespace sinscal
