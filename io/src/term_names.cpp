#include "sinscal/io/term_names.hpp"

#include <array>
#include <sstream>
#include <stdexcept>
#include <string>

namespace sinscal::io {

namespace {

struct TermName {
  const char* name;
  bool ImuExtraTerms::*member;
};

// The single terms, in the order of the list form (to_string) and of the help text.
constexpr std::array<TermName, 10> kTerms{{
    {"size-effect", &ImuExtraTerms::size_effect},
    {"quadratic-scale-factor", &ImuExtraTerms::quadratic_scale_factor},
    {"g-sensitivity", &ImuExtraTerms::g_sensitivity},
    {"time-offset", &ImuExtraTerms::time_offset},
    {"table-lever-arm", &ImuExtraTerms::table_lever_arm},
    {"scale-factor-asymmetry", &ImuExtraTerms::scale_factor_asymmetry},
    {"rate-scale-factor", &ImuExtraTerms::rate_scale_factor},
    {"cubic-scale-factor", &ImuExtraTerms::cubic_scale_factor},
    {"cross-coupling", &ImuExtraTerms::cross_coupling},
    {"temperature", &ImuExtraTerms::temperature},
}};

// The groups: "all" is the IMU's four real-data terms (the table lever arm, the mounting, is named
// on its own); "nonlinear" the optional IEEE model terms (docs/formats.md "Optional model terms").
constexpr std::array<bool ImuExtraTerms::*, 4> kAll{&ImuExtraTerms::size_effect, &ImuExtraTerms::quadratic_scale_factor,
                                                    &ImuExtraTerms::g_sensitivity, &ImuExtraTerms::time_offset};
constexpr std::array<bool ImuExtraTerms::*, 4> kNonlinear{
    &ImuExtraTerms::scale_factor_asymmetry, &ImuExtraTerms::rate_scale_factor, &ImuExtraTerms::cubic_scale_factor,
    &ImuExtraTerms::cross_coupling};

}  // namespace

std::string imu_extra_term_names() {
  std::string list;
  for (const TermName& t : kTerms) list += (list.empty() ? "" : ",") + std::string(t.name);
  return list + " (or all, nonlinear, none)";
}

ImuExtraTerms parse_imu_extra_terms(const std::string& list) {
  ImuExtraTerms terms;
  std::stringstream stream(list);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item == "none") continue;
    if (item == "all" || item == "nonlinear") {
      for (bool ImuExtraTerms::*member : item == "all" ? kAll : kNonlinear) terms.*member = true;
      continue;
    }
    bool known = false;
    for (const TermName& t : kTerms) {
      if (item == t.name) terms.*(t.member) = known = true;
    }
    if (!known) {
      throw std::invalid_argument("unknown term '" + item + "' (expected a comma-separated list of " +
                                  imu_extra_term_names() + ")");
    }
  }
  return terms;
}

std::string to_string(const ImuExtraTerms& terms) {
  std::string list;
  for (const TermName& t : kTerms) {
    if (terms.*(t.member)) list += (list.empty() ? "" : ",") + std::string(t.name);
  }
  return list.empty() ? "none" : list;
}

}  // namespace sinscal::io
