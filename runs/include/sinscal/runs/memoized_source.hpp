// A data source that keeps the samples of its first complete read in memory and replays them in
// every later pass: a file is parsed once per run instead of once per pass (the glitch pre-scan
// reads each file twice, and calibrate makes two passes or more).
//
// Memory is bounded: a source longer than max_samples drops what it kept at that sample and
// streams from the wrapped source in every pass, as without it. The samples replayed are those the
// wrapped source gave, bit for bit, so the results do not depend on which of the two happened.
// rewind() in the middle of the first read finishes that read first (the CSV sources read the
// rest of the file at a rewind too, to check every row), so the data are checked exactly once;
// rewind() before any read does nothing (it would parse the whole file on the caller's thread).
#pragma once

#include <cstddef>
#include <vector>

#include "sinscal/filter/sources.hpp"

namespace sinscal::runs {

template <class Source, class Sample>
class MemoizedSource : public Source {
 public:
  MemoizedSource(Source& source, std::size_t max_samples) : source_(source), max_samples_(max_samples) {}
  MemoizedSource(const MemoizedSource&) = delete;
  MemoizedSource& operator=(const MemoizedSource&) = delete;

  bool next(Sample& sample) override {
    switch (state_) {
      case State::in_memory:
        if (position_ == samples_.size()) return false;
        sample = samples_[position_++];
        return true;
      case State::recording:
        if (!source_.next(sample)) {
          finish_recording();
          return false;
        }
        record(sample);
        return true;
      case State::streaming:
        break;
    }
    return source_.next(sample);
  }

  void rewind() override {
    if (state_ == State::recording) {
      if (samples_.empty()) return;  // nothing read yet
      Sample sample;
      while (state_ == State::recording && source_.next(sample)) record(sample);
      if (state_ == State::recording) finish_recording();
    }
    if (state_ == State::streaming) {
      source_.rewind();
      return;
    }
    position_ = 0;
  }

  /// True once the data are held in memory (after the first complete read within the bound).
  bool in_memory() const { return state_ == State::in_memory; }

 private:
  enum class State {
    recording,  // first read, keeping every sample (none kept yet: nothing read)
    in_memory,  // the first read finished within max_samples: every later read from memory
    streaming,  // the data exceeded max_samples: every read from the wrapped source
  };

  void record(const Sample& sample) {
    if (samples_.size() < max_samples_) {
      samples_.push_back(sample);
      return;
    }
    state_ = State::streaming;
    std::vector<Sample>().swap(samples_);
  }

  // At the end of the data: the rest of this pass is empty, the next pass reads from memory.
  void finish_recording() {
    state_ = State::in_memory;
    position_ = samples_.size();
  }

  Source& source_;
  std::size_t max_samples_;
  std::vector<Sample> samples_;
  std::size_t position_ = 0;
  State state_ = State::recording;
};

using MemoizedImuSource = MemoizedSource<ImuSource, ImuSample>;
using MemoizedReferenceSource = MemoizedSource<ReferenceSource, ReferenceSample>;

}  // namespace sinscal::runs
