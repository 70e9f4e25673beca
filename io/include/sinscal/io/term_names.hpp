// The names of the real-data terms as the command line (--terms) and the calibration config
// ("terms") spell them (docs/formats.md): one table, read and written here only.
#pragma once

#include <string>

#include "sinscal/filter/imu_extra_states.hpp"

namespace sinscal::io {

/// Parses "size-effect,quadratic-scale-factor,g-sensitivity,time-offset,table-lever-arm", the
/// optional model terms "scale-factor-asymmetry,rate-scale-factor,cubic-scale-factor,cross-coupling"
/// and "temperature" (any subset, "all" for the four real-data IMU terms, "nonlinear" for the four
/// optional model terms, or "none"); throws std::invalid_argument naming the unknown term.
ImuExtraTerms parse_imu_extra_terms(const std::string& list);
/// The names parse_imu_extra_terms accepts, for help texts: "size-effect,...,temperature (or all,
/// nonlinear, none)".
std::string imu_extra_term_names();
/// The list form of `terms` ("none" when empty).
std::string to_string(const ImuExtraTerms& terms);

}  // namespace sinscal::io
