// detail::parse_decimal (issue 8) against libstdc++'s std::from_chars: the same ec, the same end
// pointer and the same bits of the value, for texts of many shapes. No tolerance: both round
// correctly, so any difference is a bug.
#include <catch2/catch.hpp>

#include <charconv>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "sinscal/io/detail/fast_decimal.hpp"

using sinscal::io::detail::parse_decimal;

namespace {

// The value before the call: an error must leave it as std::from_chars leaves it.
constexpr std::uint64_t kSentinelBits = 0x7ff4dead0000beefu;  // a signalling NaN nobody parses
constexpr std::size_t kMaxReportedMismatches = 10;

std::uint64_t bits_of(double x) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  return bits;
}

double from_bits(std::uint64_t bits) {
  double x = 0.0;
  std::memcpy(&x, &bits, sizeof x);
  return x;
}

struct Outcome {
  std::errc ec;
  std::ptrdiff_t length;  // ptr - first
  std::uint64_t bits;
  bool operator==(const Outcome& o) const { return ec == o.ec && length == o.length && bits == o.bits; }
};

template <typename Parse>
Outcome outcome(Parse parse, const char* first, const char* last) {
  double value = from_bits(kSentinelBits);
  const std::from_chars_result r = parse(first, last, value);
  return Outcome{r.ec, r.ptr - first, bits_of(value)};
}

// Compares both parsers on [first, last); text after last (if any) stays in memory, so a read past
// last would show up as a different result.
class Comparison {
 public:
  void check(const char* first, const char* last) {
    ++cases_;
    const Outcome expected = outcome(
        [](const char* f, const char* l, double& v) { return std::from_chars(f, l, v); }, first, last);
    const Outcome got = outcome(
        [](const char* f, const char* l, double& v) { return parse_decimal(f, l, v); }, first, last);
    if (!(got == expected)) {
      if (reported_.size() < kMaxReportedMismatches) {
        char line[200];
        std::snprintf(line, sizeof line, " -> std: ec %d len %td bits %016" PRIx64 ", parse_decimal: ec %d len %td bits %016" PRIx64,
                      static_cast<int>(expected.ec), expected.length, expected.bits, static_cast<int>(got.ec),
                      got.length, got.bits);
        reported_.push_back("\"" + std::string(first, last) + "\"" + line);
      }
      ++mismatches_;
    }
  }
  void check(const std::string& text) { check(text.data(), text.data() + text.size()); }
  // The text and every prefix of it: with the rest of the text behind the end, and alone in a heap
  // block of its size (where the sanitizer build sees any read past the end).
  void check_prefixes(const std::string& text) {
    for (std::size_t n = 0; n <= text.size(); ++n) {
      check(text.data(), text.data() + n);
      const std::unique_ptr<char[]> alone(new char[n == 0 ? 1 : n]);
      std::memcpy(alone.get(), text.data(), n);
      check(alone.get(), alone.get() + n);
    }
  }

  std::size_t cases() const { return cases_; }
  std::size_t mismatches() const { return mismatches_; }
  const std::vector<std::string>& reported() const { return reported_; }

 private:
  std::size_t cases_ = 0;
  std::size_t mismatches_ = 0;
  std::vector<std::string> reported_;
};

void require_no_mismatch(const Comparison& comparison) {
  for (const std::string& line : comparison.reported()) UNSCOPED_INFO(line);
  CHECK(comparison.mismatches() == 0);
}

std::string to_chars_text(double x, std::chars_format format) {
  char text[1100];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, x, format);
  return std::string(text, r.ptr);
}

std::string to_chars_text(double x, std::chars_format format, int precision) {
  char text[1100];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, x, format, precision);
  return std::string(text, r.ptr);
}

// A finite double with uniformly random bits: every binary exponent equally likely, subnormals too.
double random_finite_double(std::mt19937_64& random) {
  for (;;) {
    const double x = from_bits(random());
    if (std::isfinite(x)) return x;
  }
}

// A random decimal text: sign, 1-25 digits with leading zeros and a point anywhere, an exponent of
// 1-5 digits (or none, or a dangling e).
std::string random_digit_text(std::mt19937_64& random) {
  std::string text;
  const std::uint64_t shape = random();
  if (shape % 4 == 0) text += '-';
  if (shape % 61 == 1) text += '+';
  const int leading_zeros = (shape >> 4) % 3 == 0 ? static_cast<int>((shape >> 8) % 25) : 0;
  text.append(static_cast<std::size_t>(leading_zeros), '0');
  const int digits = 1 + static_cast<int>((shape >> 16) % 25);
  std::string mantissa;
  for (int k = 0; k < digits; ++k) mantissa += static_cast<char>('0' + random() % 10);
  const std::size_t point = (shape >> 24) % static_cast<std::uint64_t>(mantissa.size() + 2);
  if (point <= mantissa.size() && (shape >> 32) % 5 != 0) mantissa.insert(point, 1, '.');
  text += mantissa;
  switch ((shape >> 36) % 6) {
    case 0:
    case 1:
      break;
    case 2:
      text += "e";  // dangling, or with a sign only
      if ((shape >> 40) % 2 == 0) text += (shape >> 41) % 2 == 0 ? "-" : "+";
      break;
    default: {
      text += (shape >> 40) % 2 == 0 ? 'e' : 'E';
      const int sign = static_cast<int>((shape >> 41) % 3);
      if (sign == 1) text += '-';
      if (sign == 2) text += '+';
      const int exponent_digits = 1 + static_cast<int>((shape >> 44) % 5);
      for (int k = 0; k < exponent_digits; ++k) text += static_cast<char>('0' + random() % 10);
    }
  }
  return text;
}

// What may follow a number in a file: a separator, a line end, garbage, or nothing.
const char* random_suffix(std::mt19937_64& random) {
  static const char* const suffixes[] = {"", "", "", ",", ",1.5", "\n", "\r\n", " ", "x", "e", "E+", "e-", ".", "..5", "-1", "#"};
  return suffixes[random() % (sizeof suffixes / sizeof suffixes[0])];
}

}  // namespace

TEST_CASE("parse_decimal equals std::from_chars for hand-picked texts and all their prefixes", "[fast_decimal]") {
  const char* const texts[] = {
      "", "-", "+", ".", "-.", "e5", "-e5", "0", "-0", "0.0", "-0.0", "0e0", "0.000e-5", "000", "00012.5000",
      ".5", "-.5", "5.", "-5.", "5.e3", ".5e-3", "1e", "1e+", "1e-", "1E", "1e+5", "1E-05", "1e0005",
      "1e00005", "+1", "++1", "--1", "-+1", "inf", "-inf", "INF", "infinity", "-Infinity", "nan", "-nan",
      "NaN(123)", "nan(", "0x1p3", "0X10", "1e400", "-1e400", "1e-400", "-1e-400", "1e308", "1.7976931348623157e308",
      "1.7976931348623158e308", "1.7976931348623159e308", "2.2250738585072011e-308", "2.2250738585072012e-308",
      "2.2250738585072014e-308", "4.9406564584124654e-324", "5e-324", "2.4703282292062327e-324",
      "2.4703282292062328e-324", "3e-324", "1e-323", "9007199254740992", "9007199254740993", "9007199254740994",
      "9007199254740995", "90071992547409930", "9007199254740993e-16", "1.00000000000000011102230246251565404236316680908203125",
      "1.00000000000000011102230246251565404236316680908203124", "1.00000000000000011102230246251565404236316680908203126",
      "1234567890123456789", "12345678901234567890", "1234567890123456789e-19", "0.1234567890123456789",
      "0.12345678901234567890", "18446744073709551615", "18446744073709551616", "9999999999999999999",
      "99999999999999999999", "0.000000000000000000000000000001", "1e22", "1e23", "9007199254740993e22",
      "4503599627370497e-22", "5.024458147852169e-07", "-0.0980665", "12.34", "0.1", "123456.789e-3", "1,5",
      "1.5,2", "7 ", " 7", "1e99999", "1e-99999", "12345678e3", "1234567812345678", "12345678.12345678",
      "0.0000000012345678", "1_000"};
  Comparison comparison;
  for (const char* text : texts) comparison.check_prefixes(text);
  require_no_mismatch(comparison);
}

TEST_CASE("parse_decimal equals std::from_chars for random texts of many shapes", "[fast_decimal]") {
  // Seeded; ~1.9 million texts and prefixes, under a second in Release.
  constexpr int kRandomDoubles = 40000;   // each written in several forms
  constexpr int kDigitTexts = 100000;
  constexpr int kHalfwayCases = 10000;    // each cut at several lengths
  constexpr int kPrefixEvery = 16;        // every 16th text is also checked at every length
  constexpr std::size_t kMinCases = 400000;
  std::mt19937_64 random(20261215);
  Comparison comparison;
  auto check = [&](const std::string& text) {
    const std::string decorated = text + random_suffix(random);
    if (random() % kPrefixEvery == 0) {
      comparison.check_prefixes(decorated);
    } else {
      comparison.check(decorated);
    }
  };

  // Doubles over the whole exponent range (random bits) and in the IMU file's range, written as
  // std::to_chars writes them (shortest general, fixed, scientific) and with 1-25 digits.
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> imu_exponent(-12, 3);
  std::uniform_int_distribution<int> precision(0, 24);
  for (int k = 0; k < kRandomDoubles; ++k) {
    const double x = k % 2 == 0 ? random_finite_double(random) : unit(random) * std::pow(10.0, imu_exponent(random));
    check(to_chars_text(x, std::chars_format::general));
    check(to_chars_text(x, std::chars_format::scientific));
    check(to_chars_text(x, std::chars_format::scientific, precision(random)));
    check(to_chars_text(x, std::chars_format::general, 1 + precision(random)));
    if (std::fabs(x) < 1e30) {
      check(to_chars_text(x, std::chars_format::fixed));
      check(to_chars_text(x, std::chars_format::fixed, precision(random)));
    }
  }

  // Random digit strings: leading zeros, 1-25 digits (19 and 20 among them), points anywhere.
  for (int k = 0; k < kDigitTexts; ++k) check(random_digit_text(random));

  // Near-halfway cases: the exact midpoint of two adjacent doubles (a long double holds it), written
  // with all its digits and cut to 16-20 and 25 significant digits.
  for (int k = 0; k < kHalfwayCases; ++k) {
    const double x = std::fabs(k % 2 == 0 ? random_finite_double(random) : unit(random) * std::pow(10.0, imu_exponent(random)));
    const double next = std::nextafter(x, std::numeric_limits<double>::infinity());
    if (!std::isfinite(next)) continue;
    const long double midpoint = (static_cast<long double>(x) + static_cast<long double>(next)) / 2;
    char text[1200];
    std::snprintf(text, sizeof text, "%.800Le", midpoint);
    std::string exact = text;
    const std::size_t e = exact.find('e');
    std::size_t last_nonzero = exact.find_last_not_of('0', e - 1);
    if (exact[last_nonzero] == '.') --last_nonzero;
    exact = exact.substr(0, last_nonzero + 1) + exact.substr(e);
    check(exact);
    for (const int digits : {16, 17, 18, 19, 20, 25}) {
      std::snprintf(text, sizeof text, "%.*Le", digits - 1, midpoint);
      check(text);
    }
  }
  // Integers around 2^53 and 2^64 (the limits of Clinger's path and of 19 digits).
  for (std::uint64_t n = (std::uint64_t(1) << 53) - 50; n < (std::uint64_t(1) << 53) + 50; ++n) check(std::to_string(n));
  for (std::uint64_t n = 9999999999999999900u; n < 10000000000000000100u; ++n) check(std::to_string(n));

  INFO(comparison.cases() << " cases");
  CHECK(comparison.cases() >= kMinCases);
  require_no_mismatch(comparison);
}

TEST_CASE("parse_decimal equals std::from_chars on the fuzz seeds and regressions of fuzz_decimal", "[fast_decimal][fuzz]") {
  // fuzz/fuzz_decimal.cpp checks the same contract on libFuzzer's inputs; its committed seeds and any
  // input it found (tests/fuzz_regressions/decimal/) are replayed here with every prefix.
  const std::filesystem::path source(SINSCAL_SOURCE_DIR);
  Comparison comparison;
  std::size_t files = 0;
  for (const std::filesystem::path& folder : {source / "fuzz" / "corpus" / "decimal", source / "tests" / "fuzz_regressions" / "decimal"}) {
    if (!std::filesystem::is_directory(folder)) continue;
    for (const std::filesystem::directory_entry& entry : std::filesystem::directory_iterator(folder)) {
      std::ifstream in(entry.path(), std::ios::binary);
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      comparison.check_prefixes(text);
      ++files;
    }
  }
  CHECK(files >= 20);  // the committed seeds are there
  require_no_mismatch(comparison);
}
