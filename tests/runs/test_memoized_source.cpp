// MemoizedSource against the source it wraps: every pass gives the wrapped source's samples, the
// wrapped source is read once when the data fit the bound and in every pass when they do not, a
// pass stopped early still reads (checks) the rest once, and an error surfaces where the wrapped
// source throws it.
#include <catch2/catch.hpp>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "imu_test_sources.hpp"
#include "sinscal/runs/memoized_source.hpp"

using namespace sinscal;
using namespace sinscal::runs;
using namespace sinscal::test;

namespace {
constexpr std::size_t kSamples = 1000;

// Reads up to `count` samples; true if they are samples[0..] in order and the pass ends where the data end.
bool reads_prefix(ImuSource& source, const std::vector<ImuSample>& samples, std::size_t count) {
  ImuSample s;
  for (std::size_t k = 0; k < count; ++k) {
    const bool more = source.next(s);
    if (more != (k < samples.size())) return false;
    if (!more) return true;
    if (!same_sample(s, samples[k])) return false;
  }
  return true;
}
}  // namespace

TEST_CASE("memoized source: data within the bound are read from the wrapped source once", "[memoized]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  CountingImuSource raw(samples);
  MemoizedImuSource source(raw, kSamples);
  source.rewind();  // before any read: nothing is read
  CHECK(raw.given == 0);
  for (int pass = 0; pass < 3; ++pass) {
    INFO("pass " << pass);
    CHECK(reads_prefix(source, samples, kSamples + 1));
    CHECK(source.in_memory());
    source.rewind();
  }
  CHECK(raw.given == kSamples);
  CHECK(raw.rewinds == 0);
}

TEST_CASE("memoized source: a first pass stopped early reads the rest once, later passes from memory",
          "[memoized]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  CountingImuSource raw(samples);
  MemoizedImuSource source(raw, kSamples);
  CHECK(reads_prefix(source, samples, 10));
  CHECK_FALSE(source.in_memory());
  source.rewind();
  CHECK(source.in_memory());
  CHECK(raw.given == kSamples);
  CHECK(reads_prefix(source, samples, 20));  // stopped early again: nothing more is read
  source.rewind();
  CHECK(reads_prefix(source, samples, kSamples + 1));
  CHECK(raw.given == kSamples);
}

TEST_CASE("memoized source: data beyond the bound stream from the wrapped source in every pass", "[memoized]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  CountingImuSource raw(samples);
  MemoizedImuSource source(raw, kSamples - 1);
  for (int pass = 0; pass < 3; ++pass) {
    INFO("pass " << pass);
    CHECK(reads_prefix(source, samples, kSamples + 1));
    CHECK_FALSE(source.in_memory());
    source.rewind();
  }
  CHECK(raw.given == 3 * kSamples);
  CHECK(raw.rewinds == 3);
  // The bound met while a rewind reads the rest of the first pass.
  CountingImuSource raw_early(samples);
  MemoizedImuSource early(raw_early, kSamples / 2);
  CHECK(reads_prefix(early, samples, 10));
  early.rewind();
  CHECK_FALSE(early.in_memory());
  CHECK(reads_prefix(early, samples, kSamples + 1));
  CHECK(raw_early.given == 2 * kSamples);
}

TEST_CASE("memoized source: an error surfaces at the sample the wrapped source fails on", "[memoized]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  const std::size_t bad = 600;
  CountingImuSource raw(samples, bad);
  MemoizedImuSource source(raw, kSamples);
  ImuSample s;
  for (std::size_t k = 0; k < bad; ++k) REQUIRE(source.next(s));
  CHECK_THROWS_WITH(source.next(s), "bad row 600");
  // Stopped before the bad row: the rewind reads the rest and meets it.
  CountingImuSource raw_early(samples, bad);
  MemoizedImuSource early(raw_early, kSamples);
  CHECK(reads_prefix(early, samples, 10));
  CHECK_THROWS_WITH(early.rewind(), "bad row 600");
}

TEST_CASE("memoized source: samples kept over several blocks of the temporary file replay in order", "[memoized]") {
  // 2.5 blocks: a full block written while recording, a partial one at the end; read back in blocks.
  const std::size_t count = 2 * kMemoizedBlock + kMemoizedBlock / 2;
  const std::vector<ImuSample> samples = numbered_samples(count);
  CountingImuSource raw(samples);
  MemoizedImuSource source(raw, count);
  for (int pass = 0; pass < 3; ++pass) {
    INFO("pass " << pass);
    CHECK(reads_prefix(source, samples, count + 1));
    CHECK(source.in_memory());
    source.rewind();
  }
  // A pass stopped inside the second block, then a full pass.
  CHECK(reads_prefix(source, samples, kMemoizedBlock + 7));
  source.rewind();
  CHECK(reads_prefix(source, samples, count + 1));
  CHECK(raw.given == count);
  CHECK(raw.rewinds == 0);
}

TEST_CASE("memoized source: an empty source replays empty", "[memoized]") {
  const std::vector<ImuSample> none;
  CountingImuSource raw(none);
  MemoizedImuSource source(raw, kSamples);
  ImuSample s;
  for (int pass = 0; pass < 2; ++pass) {
    CHECK_FALSE(source.next(s));
    source.rewind();
  }
}
