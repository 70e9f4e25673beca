// Plain records written once in order and read back in the same order, any number of times, from an
// anonymous temporary file (std::tmpfile, deleted when closed) in blocks of kSpoolBlock records: the
// memory does not grow with the number of records (as MemoizedSource keeps samples,
// runs/memoized_source.hpp). Bounded as well: a spool given more than max_records records, or whose
// temporary file cannot be created, written or read, is no longer usable (usable() false) and its
// caller computes the records again instead. The records read back are those written, bit for bit.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <type_traits>
#include <vector>

namespace sinscal::runs {

/// Records per block written to and read back from the temporary file.
inline constexpr std::size_t kSpoolBlock = 4096;

template <class Record>
class RecordSpool {
  static_assert(std::is_trivially_copyable_v<Record>, "RecordSpool keeps the bytes of plain records");

 public:
  explicit RecordSpool(std::size_t max_records) : max_records_(max_records) { block_.reserve(kSpoolBlock); }
  RecordSpool(const RecordSpool&) = delete;
  RecordSpool& operator=(const RecordSpool&) = delete;
  ~RecordSpool() { close(); }

  /// Appends a record (before finish()).
  void append(const Record& record) {
    if (!usable_) return;
    if (written_ == max_records_ || (file_ == nullptr && !open())) {
      drop();
      return;
    }
    block_.push_back(record);
    ++written_;
    if (block_.size() == kSpoolBlock) write_block();
  }

  /// The end of the records: from here on they are read (rewind() first).
  void finish() {
    if (usable_ && !block_.empty()) write_block();
    if (usable_ && file_ != nullptr && std::fflush(file_) != 0) drop();
    finished_ = true;
    rewind();
  }

  /// Back to the first record (after finish()).
  void rewind() {
    if (usable_ && file_ != nullptr) std::rewind(file_);
    unread_ = written_;
    block_.clear();
    position_ = 0;
  }

  /// The next record; false after the last one or when the spool is not usable.
  bool next(Record& record) {
    if (!usable_ || !finished_) return false;
    if (position_ == block_.size()) {
      if (unread_ == 0) return false;
      const std::size_t count = std::min(unread_, kSpoolBlock);
      block_.resize(count);
      if (std::fread(block_.data(), sizeof(Record), count, file_) != count) {
        drop();
        return false;
      }
      unread_ -= count;
      position_ = 0;
    }
    record = block_[position_++];
    return true;
  }

  /// False once records were dropped (too many, or the temporary file failed).
  bool usable() const { return usable_; }
  std::size_t size() const { return written_; }

 private:
  bool open() {
    file_ = std::tmpfile();
    // Unbuffered: the blocks are written and read whole.
    if (file_ != nullptr) std::setvbuf(file_, nullptr, _IONBF, 0);
    return file_ != nullptr;
  }

  void close() {
    if (file_ != nullptr) std::fclose(file_);
    file_ = nullptr;
  }

  void drop() {
    usable_ = false;
    close();
    std::vector<Record>().swap(block_);
    written_ = 0;
    unread_ = 0;
    position_ = 0;
  }

  void write_block() {
    if (std::fwrite(block_.data(), sizeof(Record), block_.size(), file_) != block_.size()) {
      drop();
      return;
    }
    block_.clear();
  }

  std::size_t max_records_;
  std::FILE* file_ = nullptr;
  std::vector<Record> block_;  // being written, or read
  std::size_t written_ = 0;
  std::size_t unread_ = 0;     // records not yet read into a block in this read
  std::size_t position_ = 0;   // next record in block_ (reading)
  bool usable_ = true;
  bool finished_ = false;
};

}  // namespace sinscal::runs
