// Differential libFuzzer target of the CSV readers' number conversion: for any bytes,
// sinscal::io::detail::parse_csv_number (fast_float, std::from_chars for zeros, non-finite values
// and errors) must give what std::from_chars gives — the same error code, the same end of the number
// and the same bits of the double (its contract, io/include/sinscal/io/detail/csv_number.hpp). The input is copied into a heap block of exactly
// its size, so AddressSanitizer reports any read past the end. A mismatch aborts with both results.
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <system_error>

#include "sinscal/io/detail/csv_number.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::unique_ptr<char[]> text(new char[size == 0 ? 1 : size]);
  if (size > 0) std::memcpy(text.get(), data, size);
  const char* const first = text.get();
  const char* const last = first + size;
  double expected = 0.25;  // from_chars leaves the value alone on an error: start both the same
  double parsed = 0.25;
  const std::from_chars_result want = std::from_chars(first, last, expected);
  const std::from_chars_result got = sinscal::io::detail::parse_csv_number(first, last, parsed);
  std::uint64_t want_bits = 0;
  std::uint64_t got_bits = 0;
  std::memcpy(&want_bits, &expected, sizeof want_bits);
  std::memcpy(&got_bits, &parsed, sizeof got_bits);
  if (want.ec != got.ec || want.ptr != got.ptr || want_bits != got_bits) {
    std::fprintf(stderr,
                 "parse_csv_number differs from std::from_chars on %zu bytes: ec %d vs %d, end %td vs %td, "
                 "bits %016llx vs %016llx\n",
                 size, static_cast<int>(got.ec), static_cast<int>(want.ec), got.ptr - first, want.ptr - first,
                 static_cast<unsigned long long>(got_bits), static_cast<unsigned long long>(want_bits));
    std::abort();
  }
  return 0;
}
