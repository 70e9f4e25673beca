// A data source read ahead by a worker thread: parsing the files overlaps the filter.
//
// The worker calls the wrapped source's next() into chunks of kPrefetchChunk samples, at most
// kPrefetchChunks chunks ahead of the consumer (a bounded queue: memory does not grow with the
// run). The consumer sees the same samples in the same order, and an exception the wrapped source
// throws where the serial reader would have thrown it: at the sample it failed on, or in rewind()
// when the consumer stopped before that sample (the wrapped rewind() reads the rest of the data
// and would have met it there). The wrapped source is touched by one thread at a time: by the
// worker between the start of a pass and rewind() or destruction, which stop and join it.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>
#ifdef __linux__
#include <sched.h>
#endif

#include "sinscal/filter/sources.hpp"

namespace sinscal::runs {

/// Samples per chunk handed from the worker to the consumer (one lock per chunk; 64 KiB of IMU samples).
inline constexpr std::size_t kPrefetchChunk = 1024;
/// Chunks the worker may be ahead of the consumer.
inline constexpr std::size_t kPrefetchChunks = 16;

template <class Source, class Sample>
class PrefetchingSource : public Source {
 public:
  explicit PrefetchingSource(Source& source) : source_(source) {}
  PrefetchingSource(const PrefetchingSource&) = delete;
  PrefetchingSource& operator=(const PrefetchingSource&) = delete;
  ~PrefetchingSource() override { stop(); }

  bool next(Sample& sample) override {
    if (!running_ && !finished_) start();
    while (position_ == current_.samples.size()) {
      if (current_.error) std::rethrow_exception(current_.error);
      if (current_.end) return false;
      current_ = take();
      position_ = 0;
    }
    sample = current_.samples[position_++];
    return true;
  }

  void rewind() override {
    stop();
    // An error the consumer has not reached yet: the wrapped rewind() would have met it.
    if (current_.error) std::rethrow_exception(current_.error);
    for (const Chunk& chunk : queue_) {
      if (chunk.error) std::rethrow_exception(chunk.error);
    }
    queue_.clear();
    current_ = Chunk{};
    position_ = 0;
    finished_ = false;
    source_.rewind();
  }

 private:
  struct Chunk {
    std::vector<Sample> samples;
    bool end = false;             // the data end after these samples
    std::exception_ptr error;     // the wrapped source threw after these samples
  };

  void start() {
    stop_requested_ = false;
    running_ = true;
    worker_ = std::thread([this] { produce(); });
  }

  void stop() {
    if (!running_) return;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_requested_ = true;
    }
    changed_.notify_all();
    worker_.join();
    running_ = false;
  }

  // The worker: chunks until the end of the data, an error or a stop request.
  void produce() {
    for (;;) {
      Chunk chunk;
      chunk.samples.reserve(kPrefetchChunk);
      try {
        Sample sample;
        while (chunk.samples.size() < kPrefetchChunk) {
          if (!source_.next(sample)) {
            chunk.end = true;
            break;
          }
          chunk.samples.push_back(sample);
        }
      } catch (...) {
        chunk.error = std::current_exception();
      }
      const bool last = chunk.end || chunk.error;
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [this] { return stop_requested_ || queue_.size() < kPrefetchChunks; });
      if (stop_requested_) {
        // Keep an error for rewind(); drop the samples (the wrapped rewind() starts over).
        if (chunk.error) queue_.push_back(Chunk{{}, false, chunk.error});
        return;
      }
      queue_.push_back(std::move(chunk));
      lock.unlock();
      changed_.notify_all();
      if (last) return;
    }
  }

  // The next chunk (the consumer), waiting for the worker.
  Chunk take() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return !queue_.empty(); });
    Chunk chunk = std::move(queue_.front());
    queue_.pop_front();
    if (chunk.end || chunk.error) finished_ = true;
    lock.unlock();
    changed_.notify_all();
    return chunk;
  }

  Source& source_;
  std::thread worker_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Chunk> queue_;  // guarded by mutex_
  bool stop_requested_ = false;  // guarded by mutex_
  bool running_ = false;     // a worker thread exists (consumer thread only)
  bool finished_ = false;    // the worker delivered its last chunk in this pass
  Chunk current_;            // the chunk being consumed
  std::size_t position_ = 0;
};

using PrefetchingImuSource = PrefetchingSource<ImuSource, ImuSample>;
using PrefetchingReferenceSource = PrefetchingSource<ReferenceSource, ReferenceSample>;

/// CPUs (usable_cpus) from which a worker thread reads the IMU data ahead,
/// and the reference data too: one busy thread per CPU, the caller's included (on two CPUs a third
/// busy thread takes turns with the filter's: slower, docs/benchmarks.md).
inline constexpr unsigned kCpusToPrefetchImu = 2;
inline constexpr unsigned kCpusToPrefetchReference = 3;
/// The CPUs this process may run on: its affinity mask (taskset, a container's cpuset), which
/// std::thread::hardware_concurrency ignores (it counts the machine's).
inline unsigned usable_cpus() {
#ifdef __linux__
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return static_cast<unsigned>(CPU_COUNT(&set));
#endif
  return std::thread::hardware_concurrency();
}
inline bool prefetch_imu() { return usable_cpus() >= kCpusToPrefetchImu; }
inline bool prefetch_reference() { return usable_cpus() >= kCpusToPrefetchReference; }

}  // namespace sinscal::runs
