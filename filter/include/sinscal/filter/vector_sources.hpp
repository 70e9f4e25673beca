// Calibration sources over samples held in memory (e.g. the simulator library's output): the
// calibrator and the observability analysis read them like the CSV sources of runs/calibration_sources.hpp.
#pragma once

#include <cstddef>
#include <vector>

#include "sinscal/filter/calibrator.hpp"

namespace sinscal {

/// IMU samples from a vector (not copied: the vector must outlive the source).
class VectorImuSource : public ImuSource {
 public:
  explicit VectorImuSource(const std::vector<ImuSample>& samples) : samples_(samples) {}
  bool next(ImuSample& sample) override {
    if (index_ >= samples_.size()) return false;
    sample = samples_[index_++];
    return true;
  }
  void rewind() override { index_ = 0; }

 private:
  const std::vector<ImuSample>& samples_;
  std::size_t index_ = 0;
};

/// Reference attitudes from a vector (not copied: the vector must outlive the source).
class VectorReferenceSource : public ReferenceSource {
 public:
  explicit VectorReferenceSource(const std::vector<ReferenceSample>& samples) : samples_(samples) {}
  bool next(ReferenceSample& sample) override {
    if (index_ >= samples_.size()) return false;
    sample = samples_[index_++];
    return true;
  }
  void rewind() override { index_ = 0; }

 private:
  const std::vector<ReferenceSample>& samples_;
  std::size_t index_ = 0;
};

}  // namespace sinscal
