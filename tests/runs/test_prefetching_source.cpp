// PrefetchingSource against the serial source it wraps: the same samples in the same order over
// passes (read to the end or stopped early), errors where the serial reader throws them, and no
// hang when the consumer stops while the worker waits for room.
#include <catch2/catch.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "imu_test_sources.hpp"
#include "sinscal/runs/prefetching_source.hpp"
#include "sinscal/filter/vector_sources.hpp"

using namespace sinscal;
using namespace sinscal::runs;
using namespace sinscal::test;

namespace {
// More samples than the worker may hold ahead (kPrefetchChunks chunks), not a whole number of chunks.
const std::size_t kSamples = kPrefetchChunk * (kPrefetchChunks + 3) + 17;

// Reads up to `count` samples from both sources; true if they agree sample by sample and end together.
bool same_stream(ImuSource& a, ImuSource& b, std::size_t count) {
  ImuSample sa;
  ImuSample sb;
  for (std::size_t k = 0; k < count; ++k) {
    const bool more_a = a.next(sa);
    const bool more_b = b.next(sb);
    if (more_a != more_b) return false;
    if (!more_a) return true;
    if (!same_sample(sa, sb)) return false;
  }
  return true;
}
}  // namespace

TEST_CASE("prefetching source delivers the wrapped samples over passes", "[prefetch]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  VectorImuSource serial(samples);
  VectorImuSource wrapped(samples);
  PrefetchingImuSource ahead(wrapped);
  // A pass to the end, a pass stopped early (inside the first chunk, then past the queue), another to the end.
  for (const std::size_t count : {kSamples + 1, std::size_t{5}, kPrefetchChunk * (kPrefetchChunks + 1) + 3, kSamples + 1}) {
    serial.rewind();
    ahead.rewind();
    CHECK(same_stream(serial, ahead, count));
  }
  // At the end it stays at the end.
  ImuSample s;
  CHECK_FALSE(ahead.next(s));
  CHECK_FALSE(ahead.next(s));
}

TEST_CASE("prefetching source throws where the serial source throws", "[prefetch]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  const std::size_t bad = kPrefetchChunk + 10;
  SECTION("at the sample the wrapped source fails on, after the samples before it") {
    CountingImuSource wrapped(samples, bad);
    PrefetchingImuSource ahead(wrapped);
    ImuSample s;
    std::size_t delivered = 0;
    CHECK_THROWS_WITH(
        [&] {
          while (ahead.next(s)) ++delivered;
        }(),
        "bad row " + std::to_string(bad));
    CHECK(delivered == bad);
    CHECK(s.t == samples[bad - 1].t);
  }
  SECTION("in rewind when the consumer stopped before it (the serial rewind reads on to it)") {
    CountingImuSource serial(samples, bad);
    CountingImuSource wrapped(samples, bad);
    PrefetchingImuSource ahead(wrapped);
    CHECK(same_stream(serial, ahead, 3));
    CHECK_THROWS_WITH(serial.rewind(), "bad row " + std::to_string(bad));
    CHECK_THROWS_WITH(ahead.rewind(), "bad row " + std::to_string(bad));
  }
}

TEST_CASE("prefetching source stops its worker when destroyed mid-pass", "[prefetch]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  VectorImuSource wrapped(samples);
  {
    PrefetchingImuSource ahead(wrapped);
    ImuSample s;
    REQUIRE(ahead.next(s));  // the worker now fills the queue and waits for room
  }
  // The wrapped source is free again, mid-pass: rewound, it starts at the first sample.
  wrapped.rewind();
  ImuSample s;
  REQUIRE(wrapped.next(s));
  CHECK(same_sample(s, samples.front()));
}
