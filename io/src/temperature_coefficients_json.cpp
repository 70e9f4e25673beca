#include "sinscal/io/temperature_coefficients_json.hpp"

#include <cmath>
#include <utility>

#include "sinscal/io/json_view.hpp"

namespace sinscal::io {

std::optional<LinearTemperatureModel> load_temperature_coefficients(const std::string& path) {
  const nlohmann::json document = load_json_file(path);
  const JsonView root(document, path);
  const std::optional<JsonView> t = root.find("temperature_coefficients");
  if (!t) return std::nullopt;
  if (!t->is_object()) t->fail_expected("{\"reference_temperature_c\": T0, \"gyro\": {...}, \"accelerometer\": {...}}");
  const auto vector = [](const JsonView& triad, const char* name) {
    const JsonView v = triad.at(name);
    if (!v.is_array() || v.size() != 3) v.fail_expected("an array of 3 numbers (SI per degC)");
    Vector3 x;
    for (std::size_t i = 0; i < 3; ++i) {
      x(static_cast<int>(i)) = v.at(i).number();
      if (!std::isfinite(x(static_cast<int>(i)))) v.at(i).fail("expected a finite number");
    }
    return x;
  };
  LinearTemperatureModel model;
  const JsonView reference = t->at("reference_temperature_c");
  model.reference_temperature_c = reference.number();
  if (!std::isfinite(model.reference_temperature_c)) reference.fail("expected a temperature in degC");
  for (const auto& [name, triad] : {std::pair<const char*, TriadTemperatureCoefficients*>{"gyro", &model.coefficients.gyro},
                                    {"accelerometer", &model.coefficients.accelerometer}}) {
    const JsonView v = t->at(name);
    triad->bias = vector(v, "bias_per_degc");
    triad->scale_factor_error = vector(v, "scale_factor_error_per_degc");
  }
  return model;
}

}  // namespace sinscal::io
