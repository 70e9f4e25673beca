// Test sources shared by the read-ahead and memoized-source tests: numbered IMU samples and a
// source that counts what it gives and throws where a CSV reader meets a malformed row.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sinscal/filter/sources.hpp"

namespace sinscal::test {

inline std::vector<ImuSample> numbered_samples(std::size_t count) {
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

inline bool same_sample(const ImuSample& a, const ImuSample& b) { return a.t == b.t && a.dtheta == b.dtheta && a.dv == b.dv; }

}  // namespace sinscal::test
