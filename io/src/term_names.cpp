#include "sinscal/io/term_names.hpp"

#include <sstream>
#include <stdexcept>
#include <string>

namespace sinscal::io {

ImuExtraTerms parse_imu_extra_terms(const std::string& list) {
  ImuExtraTerms terms;
  std::stringstream stream(list);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item == "size-effect") {
      terms.size_effect = true;
    } else if (item == "quadratic-scale-factor") {
      terms.quadratic_scale_factor = true;
    } else if (item == "g-sensitivity") {
      terms.g_sensitivity = true;
    } else if (item == "time-offset") {
      terms.time_offset = true;
    } else if (item == "scale-factor-asymmetry") {
      terms.scale_factor_asymmetry = true;
    } else if (item == "rate-scale-factor") {
      terms.rate_scale_factor = true;
    } else if (item == "cubic-scale-factor") {
      terms.cubic_scale_factor = true;
    } else if (item == "cross-coupling") {
      terms.cross_coupling = true;
    } else if (item == "nonlinear") {
      // The optional IEEE model terms (docs/formats.md "Optional model terms"); not part of "all".
      terms.scale_factor_asymmetry = terms.rate_scale_factor = terms.cubic_scale_factor = terms.cross_coupling = true;
    } else if (item == "table-lever-arm") {
      terms.table_lever_arm = true;
    } else if (item == "temperature") {
      terms.temperature = true;
    } else if (item == "all") {
      // The IMU's terms; the table lever arm (the mounting) is named on its own.
      terms.size_effect = terms.quadratic_scale_factor = terms.g_sensitivity = terms.time_offset = true;
    } else if (item == "none") {
    } else {
      throw std::invalid_argument("unknown term '" + item +
                                  "' (expected a comma-separated list of size-effect, quadratic-scale-factor, "
                                  "g-sensitivity, time-offset, table-lever-arm, scale-factor-asymmetry, rate-scale-factor, "
                                  "cubic-scale-factor, cross-coupling, temperature, or all, nonlinear, none)");
    }
  }
  return terms;
}

std::string to_string(const ImuExtraTerms& terms) {
  std::string list;
  const auto add = [&](bool on, const char* name) {
    if (on) list += (list.empty() ? "" : ",") + std::string(name);
  };
  add(terms.size_effect, "size-effect");
  add(terms.quadratic_scale_factor, "quadratic-scale-factor");
  add(terms.g_sensitivity, "g-sensitivity");
  add(terms.time_offset, "time-offset");
  add(terms.table_lever_arm, "table-lever-arm");
  add(terms.scale_factor_asymmetry, "scale-factor-asymmetry");
  add(terms.rate_scale_factor, "rate-scale-factor");
  add(terms.cubic_scale_factor, "cubic-scale-factor");
  add(terms.cross_coupling, "cross-coupling");
  add(terms.temperature, "temperature");
  return list.empty() ? "none" : list;
}

}  // namespace sinscal::io
