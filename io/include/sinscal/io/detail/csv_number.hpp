// The number conversion of the CSV readers: decimal text to double, correctly rounded.
//
// Contract: parse_csv_number(first, last, value) returns the same ec and ptr as
// std::from_chars(first, last, value) (chars_format::general, libstdc++) and leaves value with the
// same bits, for any input; the readers' messages are defined by that result. fast_float converts
// the common case (a nonzero finite number); a zero, a non-finite value or an error is converted
// again by std::from_chars, whose verdict counts: fast_float 3.9 gives infinity for 1e400 and 0 for
// 1e-400 where libstdc++ reports result_out_of_range. fuzz/fuzz_decimal.cpp checks the contract.
#pragma once

#include <charconv>
#include <cmath>
#include <system_error>

#include <fast_float/fast_float.h>

namespace sinscal::io::detail {

inline std::from_chars_result parse_csv_number(const char* first, const char* last, double& value) noexcept {
  double parsed = 0.0;
  const fast_float::from_chars_result fast = fast_float::from_chars(first, last, parsed);
  if (fast.ec == std::errc() && std::isfinite(parsed) && parsed != 0.0) {
    value = parsed;
    return std::from_chars_result{fast.ptr, fast.ec};
  }
  return std::from_chars(first, last, value);
}

}  // namespace sinscal::io::detail
