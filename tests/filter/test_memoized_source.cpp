// MemoizedSource against the source it wraps: every pass gives the wrapped source's samples, the
// wrapped source is read once when the data fit the bound and in every pass when they do not, a
// pass stopped early still reads (checks) the rest once, and an error surfaces where the wrapped
// source throws it.
#include <catch2/catch.hpp>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sinscal/filter/memoized_source.hpp"

using namespace sinscal;

namespace {
constexpr std::size_t kSamples = 1000;

std::vector<ImuSample> numbered_samples(std::size_t count) {
  std::vector<ImuSample> samples(count);
  for (std::size_t k = 0; k < count; ++k) {
    samples[k].t = 0.01 * static_cast<double>(k + 1);
    samples[k].dtheta = Vector3(static_cast<double>(k), 1.0, 2.0);
    samples[k].dv = Vector3(3.0, static_cast<double>(k), 4.0);
  }
  return samples;
}

// Counts the samples it gives and its rewinds; throws at sample `bad` (like a CSV reader at a
// malformed row); rewind() reads the rest of the pass first, like CsvPasses::rewind.
class CountingImuSource : public ImuSource {
 public:
  explicit CountingImuSource(const std::vector<ImuSample>& samples, std::size_t bad = SIZE_MAX)
      : samples_(samples), bad_(bad) {}
  bool next(ImuSample& sample) override {
    if (index_ == bad_) throw std::runtime_error("bad row " + std::to_string(bad_));
    if (index_ >= samples_.size()) return false;
    sample = samples_[index_++];
    ++given;
    return true;
  }
  void rewind() override {
    ImuSample rest;
    while (next(rest)) {
    }
    index_ = 0;
    ++rewinds;
  }
  std::size_t given = 0;
  int rewinds = 0;

 private:
  const std::vector<ImuSample>& samples_;
  std::size_t bad_;
  std::size_t index_ = 0;
};

bool same_sample(const ImuSample& a, const ImuSample& b) { return a.t == b.t && a.dtheta == b.dtheta && a.dv == b.dv; }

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
