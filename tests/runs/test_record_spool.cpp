// RecordSpool: the records read back are those appended, in order, in every read (more than one
// block of them); a spool given more records than its bound is not usable and reads nothing.
#include <catch2/catch.hpp>
#include <cstddef>
#include <cstring>

#include "sinscal/runs/record_spool.hpp"

using namespace sinscal::runs;

namespace {
struct Record {
  std::size_t index;
  double value[3];
};

Record numbered(std::size_t k) {
  const double x = static_cast<double>(k);
  return {k, {x / 3.0, -x * 1e-7, x * x}};
}
}  // namespace

TEST_CASE("record spool: every read gives the records appended, bit for bit, in order", "[spool]") {
  const std::size_t count = 2 * kSpoolBlock + 17;  // two full blocks and a part
  RecordSpool<Record> spool(count);
  for (std::size_t k = 0; k < count; ++k) spool.append(numbered(k));
  spool.finish();
  REQUIRE(spool.usable());
  CHECK(spool.size() == count);
  for (int read = 0; read < 2; ++read) {
    INFO("read " << read);
    std::size_t k = 0;
    Record r{};
    bool same = true;
    while (spool.next(r)) {
      const Record expected = numbered(k++);
      same = same && std::memcmp(&r, &expected, sizeof r) == 0;
    }
    CHECK(same);
    CHECK(k == count);
    spool.rewind();
  }
}

TEST_CASE("record spool: more records than the bound drop them all", "[spool]") {
  RecordSpool<Record> spool(10);
  for (std::size_t k = 0; k < 11; ++k) spool.append(numbered(k));
  spool.finish();
  CHECK_FALSE(spool.usable());
  Record r{};
  CHECK_FALSE(spool.next(r));
}
