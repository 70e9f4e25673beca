// The samples of a stream parsed once by one thread (the writer) and read by any number of
// readers, each at its own position, while the writer is still parsing: `calibrate` parses both
// files on a worker thread that scans them for glitches afterwards, while the caller's passes
// already read the samples parsed (runs/src/calibrate_run.cpp).
//
// The samples are kept in an anonymous temporary file (std::tmpfile, deleted when closed) written
// with pwrite and read with pread at each reader's position, so the memory does not grow with the
// run (as MemoizedSource, runs/memoized_source.hpp). The writer publishes the count of samples
// written after each append; a reader waits for samples not yet written. A recording beyond
// max_samples, or whose file cannot be created or written, is abandoned: the readers then get
// RecordingAbandoned, and the caller reads the files again the serial way. The samples read back
// are those appended, bit for bit.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "sinscal/filter/sources.hpp"

namespace sinscal::runs {

/// Thrown to a reader of an abandoned SharedRecording (not an error of the data: the caller reads
/// the files again without the recording).
class RecordingAbandoned : public std::exception {
 public:
  const char* what() const noexcept override { return "the samples' recording was abandoned"; }
};

template <class Sample>
class SharedRecording {
  // Kept as their bytes: a sample must be plain data (doubles, Eigen fixed-size vectors), as in MemoizedSource.
  static_assert(std::is_standard_layout_v<Sample>, "SharedRecording keeps the bytes of plain samples");

 public:
  explicit SharedRecording(std::size_t max_samples) : max_samples_(max_samples), file_(std::tmpfile()) {
    abandoned_ = file_ == nullptr;
  }
  SharedRecording(const SharedRecording&) = delete;
  SharedRecording& operator=(const SharedRecording&) = delete;
  ~SharedRecording() {
    if (file_ != nullptr) std::fclose(file_);
  }

  /// The writer: appends `count` samples and publishes them; false once abandoned (beyond
  /// max_samples, or the file cannot be written).
  bool append(const Sample* samples, std::size_t count) {
    std::size_t written = 0;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (abandoned_) return false;
      written = count_;
    }
    if (written + count > max_samples_ || !transfer(samples, count, written, true)) {
      abandon();
      return false;
    }
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      count_ += count;
    }
    changed_.notify_all();
    return true;
  }
  /// The writer: the end of the data.
  void finish() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      finished_ = true;
    }
    changed_.notify_all();
  }
  /// The writer stops (an error of the data, a file beyond the bound): readers get RecordingAbandoned.
  void abandon() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      abandoned_ = true;
    }
    changed_.notify_all();
  }
  bool abandoned() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return abandoned_;
  }

  /// A reader: up to `max` samples from `index` on into `out`, waiting for the writer; 0 at the end
  /// of the data. Throws RecordingAbandoned.
  std::size_t read(std::size_t index, Sample* out, std::size_t max) const {
    std::size_t available = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [&] { return abandoned_ || finished_ || count_ > index; });
      if (abandoned_) throw RecordingAbandoned();
      available = count_ > index ? std::min(count_ - index, max) : 0;
    }
    if (available > 0 && !transfer(out, available, index, false)) {
      throw std::runtime_error("cannot read back the samples kept in a temporary file");
    }
    return available;
  }

 private:
  // pwrite (write) or pread of `count` samples at sample `index` of the file.
  bool transfer(const Sample* samples, std::size_t count, std::size_t index, bool write) const {
    const int fd = fileno(file_);
    // pread writes into the caller's samples (read() passes its own, writable buffer).
    char* bytes = reinterpret_cast<char*>(const_cast<Sample*>(samples));
    std::size_t left = count * sizeof(Sample);
    auto offset = static_cast<off_t>(index * sizeof(Sample));
    while (left > 0) {
      const ssize_t done = write ? ::pwrite(fd, bytes, left, offset) : ::pread(fd, bytes, left, offset);
      if (done <= 0) return false;
      bytes += done;
      left -= static_cast<std::size_t>(done);
      offset += done;
    }
    return true;
  }

  std::size_t max_samples_;
  std::FILE* file_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::size_t count_ = 0;   // samples written and published (guarded by mutex_)
  bool finished_ = false;   // guarded by mutex_
  bool abandoned_ = false;  // guarded by mutex_
};

/// A reader of a SharedRecording as a data source: its own position, blocks of kReaderBlock samples;
/// rewind() starts again at the first sample.
template <class Source, class Sample>
class RecordingReader : public Source {
 public:
  static constexpr std::size_t kReaderBlock = 4096;
  explicit RecordingReader(const SharedRecording<Sample>& recording) : recording_(recording), block_(kReaderBlock) {}

  bool next(Sample& sample) override {
    if (position_ == filled_) {
      filled_ = recording_.read(index_, block_.data(), block_.size());
      position_ = 0;
      if (filled_ == 0) return false;
      index_ += filled_;
    }
    sample = block_[position_++];
    return true;
  }
  void rewind() override {
    index_ = 0;
    position_ = 0;
    filled_ = 0;
  }

 private:
  const SharedRecording<Sample>& recording_;
  std::vector<Sample> block_;
  std::size_t index_ = 0;     // of the sample after block_
  std::size_t position_ = 0;  // next sample in block_
  std::size_t filled_ = 0;    // samples in block_
};

using SharedImuRecording = SharedRecording<ImuSample>;
using SharedReferenceRecording = SharedRecording<ReferenceSample>;
using SharedImuReader = RecordingReader<ImuSource, ImuSample>;
using SharedReferenceReader = RecordingReader<ReferenceSource, ReferenceSample>;

}  // namespace sinscal::runs
