// A data source that keeps the samples of its first complete read and replays them in every later
// pass: a file is parsed once per run instead of once per pass (the glitch pre-scan reads each file
// twice, and calibrate makes two passes or more).
//
// The samples are kept in an anonymous temporary file (std::tmpfile, deleted when closed), written
// and read back in blocks of kMemoizedBlock samples: the process's memory does not grow with the
// run (a vector of the samples made the peak RSS of a 40-min run 3 times that of a short one, and
// every page of it a page fault). The kept samples are bounded too: a source longer than
// max_samples drops what it kept at that sample and streams from the wrapped source in every pass,
// as without it; so does a source whose temporary file cannot be created or written. The samples
// replayed are those the wrapped source gave, bit for bit (their bytes), so the results do not
// depend on which of the two happened.
// rewind() in the middle of the first read finishes that read first (the CSV sources read the
// rest of the file at a rewind too, to check every row), so the data are checked exactly once;
// rewind() before any read does nothing (it would parse the whole file on the caller's thread).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "sinscal/filter/sources.hpp"

namespace sinscal::runs {

/// Samples per block written to and read back from the temporary file (256 KiB of IMU samples).
inline constexpr std::size_t kMemoizedBlock = 4096;

template <class Source, class Sample>
class MemoizedSource : public Source {
  // Kept as their bytes: a sample must be plain data (doubles, Eigen fixed-size vectors).
  static_assert(std::is_standard_layout_v<Sample>, "MemoizedSource keeps the bytes of plain samples");

 public:
  MemoizedSource(Source& source, std::size_t max_samples) : source_(source), max_samples_(max_samples) {
    block_.reserve(kMemoizedBlock);
  }
  MemoizedSource(const MemoizedSource&) = delete;
  MemoizedSource& operator=(const MemoizedSource&) = delete;
  ~MemoizedSource() override { close_spool(); }

  bool next(Sample& sample) override {
    switch (state_) {
      case State::in_memory:
        if (position_ == block_.size() && !read_block()) return false;
        sample = block_[position_++];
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
      if (kept_ == 0) return;  // nothing read yet
      Sample sample;
      while (state_ == State::recording && source_.next(sample)) record(sample);
      if (state_ == State::recording) finish_recording();
    }
    if (state_ == State::streaming) {
      source_.rewind();
      return;
    }
    if (spool_ != nullptr) std::rewind(spool_);
    unread_ = kept_;
    block_.clear();
    position_ = 0;
  }

  /// True once the data are kept (after the first complete read within the bound): every later
  /// read comes from the temporary file.
  bool in_memory() const { return state_ == State::in_memory; }

 private:
  enum class State {
    recording,  // first read, keeping every sample (none kept yet: nothing read)
    in_memory,  // the first read finished within max_samples: every later read from the kept samples
    streaming,  // the data exceeded max_samples (or no temporary file): every read from the wrapped source
  };

  void record(const Sample& sample) {
    if (kept_ < max_samples_ && (spool_ != nullptr || open_spool())) {
      block_.push_back(sample);
      ++kept_;
      if (block_.size() == kMemoizedBlock) write_block();
      if (state_ == State::recording) return;
    }
    stream();
  }

  // From here on every read is the wrapped source's (it is in the middle of a read now).
  void stream() {
    state_ = State::streaming;
    close_spool();
    std::vector<Sample>().swap(block_);
    kept_ = 0;
  }

  bool open_spool() {
    spool_ = std::tmpfile();
    // Unbuffered: the blocks are written and read whole (no second copy through stdio's buffer).
    if (spool_ != nullptr) std::setvbuf(spool_, nullptr, _IONBF, 0);
    return spool_ != nullptr;
  }

  void close_spool() {
    if (spool_ != nullptr) std::fclose(spool_);
    spool_ = nullptr;
  }

  // Writes the block to the temporary file; a file that cannot be written: streaming.
  void write_block() {
    if (std::fwrite(block_.data(), sizeof(Sample), block_.size(), spool_) != block_.size()) {
      stream();
      return;
    }
    block_.clear();
  }

  // The next block of the kept samples; false after the last one.
  bool read_block() {
    if (unread_ == 0) return false;
    const std::size_t count = std::min(unread_, kMemoizedBlock);
    block_.resize(count);
    if (std::fread(block_.data(), sizeof(Sample), count, spool_) != count) {
      throw std::runtime_error("cannot read back the samples kept in a temporary file");
    }
    unread_ -= count;
    position_ = 0;
    return true;
  }

  // At the end of the data: the rest of this pass is empty, the next pass reads the kept samples.
  void finish_recording() {
    if (!block_.empty()) write_block();
    if (state_ == State::streaming) return;
    if (spool_ != nullptr && std::fflush(spool_) != 0) {
      stream();
      return;
    }
    state_ = State::in_memory;
    unread_ = 0;
    block_.clear();
    position_ = 0;
  }

  Source& source_;
  std::size_t max_samples_;
  std::FILE* spool_ = nullptr;  // the kept samples (null: none kept yet, or streaming)
  std::vector<Sample> block_;   // being written (recording) or read (in_memory)
  std::size_t position_ = 0;    // next sample in block_ (in_memory)
  std::size_t kept_ = 0;        // samples kept
  std::size_t unread_ = 0;      // kept samples not yet read into a block in this pass (in_memory)
  State state_ = State::recording;
};

using MemoizedImuSource = MemoizedSource<ImuSource, ImuSample>;
using MemoizedReferenceSource = MemoizedSource<ReferenceSource, ReferenceSample>;

}  // namespace sinscal::runs
