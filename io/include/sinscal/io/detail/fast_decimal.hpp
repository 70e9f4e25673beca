// Decimal text to double, correctly rounded, specialised for the numbers sinscal writes (issue 8):
// the shortest round-trip form of std::to_chars, e.g. "5.024458147852169e-07", "-0.0980665", "12.34".
//
// Contract: parse_decimal(first, last, value) returns the same ec and ptr as
// std::from_chars(first, last, value) (chars_format::general, libstdc++) and leaves value with the
// same bits, for ANY input; it never reads outside [first, last).
//
// Fast path: [-] digits [. digits] [(e|E) [+|-] digits], with 1 to 19 significant digits (leading
// zeros not counted), at most 4 exponent digits and a nonzero, finite, normal-or-subnormal result. The
// fraction's digits are read 8 at a time where 8 bytes are available (SWAR), the integer part (0-4
// digits in sinscal's files; an 8-byte load there measured slower) one at a time; then Clinger's fast
// path or the Eisel-Lemire algorithm. Everything else (zero, more digits, '+', inf/nan, hexadecimal-looking
// or malformed text, huge exponents, overflow, underflow, the rare Eisel-Lemire failures) goes to
// parse_decimal_fallback: fast_float::from_chars, and std::from_chars for a zero, a non-finite value
// or an error (where fast_float 3.9 and libstdc++ differ: 1e400 gives inf in fast_float and
// result_out_of_range in libstdc++).
//
// Rounding mode: both conversions round to nearest. Eisel-Lemire is integer arithmetic; Clinger's
// fast path relies on the FPU rounding to nearest, which is checked (fast_float's cheap
// rounds_to_nearest test); sinscal never changes the rounding mode, so the check is always true.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <system_error>

#include <fast_float/fast_float.h>

namespace sinscal::io::detail {

// The slower, general path (what the CSV readers used before issue 8): fast_float gives the correctly
// rounded double, as libstdc++ does, and the same end of the number; a zero, a non-finite value or an
// error is parsed again by std::from_chars, whose verdict counts.
// Out of line and cold: the fast path keeps a small stack frame and its code together.
__attribute__((noinline, cold)) inline std::from_chars_result parse_decimal_fallback(const char* first, const char* last,
                                                                                     double& value) noexcept {
  double parsed = 0.0;
  const fast_float::from_chars_result fast = fast_float::from_chars(first, last, parsed);
  if (fast.ec == std::errc() && std::isfinite(parsed) && parsed != 0.0) {
    value = parsed;
    return std::from_chars_result{fast.ptr, fast.ec};
  }
  return std::from_chars(first, last, value);
}

// 8 bytes as a little-endian integer (byte k of the text in bits 8k..8k+7).
inline std::uint64_t load_eight_bytes(const char* p) noexcept {
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, p, sizeof bytes);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  bytes = __builtin_bswap64(bytes);
#endif
  return bytes;
}

// The bytes that are not '0'..'9' get their top bit set: a byte above '9' overflows into it when 0x46
// is added, a byte below '0' borrows into it when 0x30 is subtracted (a carry or borrow only moves to
// later bytes, so the first flagged byte is exactly the first non-digit). Lemire, "Number parsing at
// a gigabyte per second", Software: Practice and Experience 51(8), 2021, sec. 5 (credited to @aqrit).
inline std::uint64_t non_digit_flags(std::uint64_t bytes) noexcept {
  return ((bytes + 0x4646464646464646u) | (bytes - 0x3030303030303030u)) & 0x8080808080808080u;
}

// The value of 8 ASCII digits (first digit most significant) in three multiplications: adjacent
// digits, then pairs, then quadruples are combined in parallel. Lemire, "SWAR explained: parsing eight
// digits" (blog, 2022-01-21, https://lemire.me/blog/2022/01/21/swar-explained-parsing-eight-digits/).
inline std::uint32_t eight_digits_value(std::uint64_t bytes) noexcept {
  bytes = (bytes & 0x0F0F0F0F0F0F0F0Fu) * 2561 >> 8;              // 10 * d[2k] + d[2k+1] in byte 2k
  bytes = (bytes & 0x00FF00FF00FF00FFu) * 6553601 >> 16;          // 100 * pair + pair in 16 bits
  return static_cast<std::uint32_t>((bytes & 0x0000FFFF0000FFFFu) * 42949672960001u >> 32);
}

inline bool is_digit(char c) noexcept { return static_cast<unsigned char>(c - '0') < 10; }

// Appends the digits at p to w and returns the end of the digits. Where 8 bytes are available they
// are read at once: the first non-digit byte gives the count n, and the n digits are moved to the end
// of the word behind 8 - n '0' bytes, so that one SWAR conversion and one multiplication by 10^n take
// them all without a branch per digit. Near last, one digit at a time. w may overflow for more than
// 19 digits; the caller counts them and falls back.
inline const char* accumulate_digits(const char* p, const char* last, std::uint64_t& w) noexcept {
  static constexpr std::uint64_t kPowersOfTen[8] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000};
  while (last - p >= 8) {
    const std::uint64_t bytes = load_eight_bytes(p);
    const std::uint64_t flags = non_digit_flags(bytes);
    if (flags == 0) {
      w = w * 100000000 + eight_digits_value(bytes);
      p += 8;
      continue;
    }
    const int n = __builtin_ctzll(flags) / 8;  // digits before the first non-digit, 0..7
    if (n > 0) {
      const int shift = 8 * (8 - n);
      w = w * kPowersOfTen[n] + eight_digits_value((bytes << shift) | (0x3030303030303030u >> (64 - shift)));
    }
    return p + n;
  }
  while (p != last && is_digit(*p)) {
    w = w * 10 + static_cast<std::uint64_t>(*p - '0');
    ++p;
  }
  return p;
}

inline std::from_chars_result parse_decimal(const char* first, const char* last, double& value) noexcept {
  constexpr int kMaxDigits = 19;          // 10^19 - 1 < 2^64: the significand w is exact
  constexpr int kMaxExponentDigits = 4;   // |explicit exponent| <= 9999: no overflow of q below
  constexpr int kMaxExactPower = 22;      // 10^22 is the largest power of ten a double holds exactly
  constexpr std::uint64_t kMaxExactInteger = std::uint64_t(1) << 53;
  // 10^0 .. 10^22, all exact doubles.
  static constexpr double kPowersOfTen[kMaxExactPower + 1] = {
      1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
      1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

  const char* p = first;
  const bool negative = p != last && *p == '-';
  if (negative) ++p;

  // Integer part; leading zeros are not significant digits.
  const char* const integer_begin = p;
  while (p != last && *p == '0') ++p;
  std::uint64_t w = 0;
  const char* const significant_begin = p;
  while (p != last && is_digit(*p)) { w = w * 10 + static_cast<std::uint64_t>(*p - '0'); ++p; }
  std::int64_t significant_digits = p - significant_begin;
  bool any_digit = p != integer_begin;

  // Fraction: q counts its digits (value = w * 10^q).
  std::int64_t q = 0;
  if (p != last && *p == '.') {
    ++p;
    const char* const fraction_begin = p;
    if (significant_digits == 0) {
      while (p != last && *p == '0') ++p;  // still leading zeros: 0.000123
    }
    const char* const fraction_significant = p;
    p = accumulate_digits(p, last, w);
    significant_digits += p - fraction_significant;
    q = -(p - fraction_begin);
    any_digit = any_digit || p != fraction_begin;
  }
  // No digit ("-", ".", "+1", "inf", ...), zero, or too many digits for w: the general path decides.
  if (!any_digit || significant_digits == 0 || significant_digits > kMaxDigits) {
    return parse_decimal_fallback(first, last, value);
  }

  // Exponent: an 'e' without digits after it ("1e", "1e+") is not part of the number.
  if (p != last && (*p == 'e' || *p == 'E')) {
    const char* e = p + 1;
    const bool negative_exponent = e != last && *e == '-';
    if (e != last && (*e == '-' || *e == '+')) ++e;
    if (e != last && is_digit(*e)) {
      const char* const exponent_begin = e;
      std::int64_t exponent = 0;
      while (e != last && is_digit(*e)) {
        if (e - exponent_begin == kMaxExponentDigits) return parse_decimal_fallback(first, last, value);
        exponent = exponent * 10 + (*e - '0');
        ++e;
      }
      q += negative_exponent ? -exponent : exponent;
      p = e;
    }
  }

  // Clinger (1990), "How to read floating point numbers accurately": w and 10^|q| are exact doubles,
  // so one correctly rounded multiplication or division gives the correctly rounded result.
  if (q >= -kMaxExactPower && q <= kMaxExactPower && w <= kMaxExactInteger &&
      fast_float::detail::rounds_to_nearest()) {
    double x = static_cast<double>(w);
    x = q < 0 ? x / kPowersOfTen[-q] : x * kPowersOfTen[q];
    value = negative ? -x : x;
    return std::from_chars_result{p, std::errc()};
  }

  // Eisel-Lemire: Lemire, "Number parsing at a gigabyte per second" (2021), sec. 6, as implemented by
  // fast_float. power2 < 0: the 128-bit product could not decide the rounding; power2 == 0 with a
  // zero mantissa: underflow; infinite_power: overflow. All three go to the general path.
  using Format = fast_float::binary_format<double>;
  const fast_float::adjusted_mantissa am = fast_float::compute_float<Format>(q, w);
  if (am.power2 < 0 || am.power2 >= Format::infinite_power() || (am.power2 == 0 && am.mantissa == 0)) {
    return parse_decimal_fallback(first, last, value);
  }
  fast_float::to_float(negative, am, value);
  return std::from_chars_result{p, std::errc()};
}

}  // namespace sinscal::io::detail
