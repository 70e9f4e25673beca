// Parallel parsing of a numeric CSV file's rows, ahead of the reader (internal to io/).
//
// Worker threads take turns reading the file sequentially in blocks (CsvReadOptions::parallel_block_bytes, each ending at a newline:
// the partial line at a block's end is carried into the next block), then parse their block's rows
// with the fast path (parse_complete_row) at the same time as the other workers; a consumer waiting
// for its next block parses a later one itself meanwhile. The consumer takes the blocks in file order, so rows come out in order and the caller counts lines exactly. The fast path only
// accepts rows that pass every check; anything else — a row the fast path rejects, a final line without
// a newline, a line longer than a block's carry, a read error — ends the parallel part: the consumer is
// told the file offset of that row and the serial reader (NumericCsvReader) takes over from there, so
// every message, its line number and the first error in file order are those of the serial reader.
// Memory: (threads + 2) blocks whatever the file size. A file that grows while it is read is seen up
// to (threads + 2) blocks ahead of the rows delivered (as the serial reader sees one buffer ahead). Values do not depend on the number of threads
// or on scheduling (each row is parsed by the same function, once).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace sinscal::io::detail {

/// The fast path of one row: `row` starts a line that ends with a newline before `limit`
/// (limit[-1] == '\n'). Parses `columns` numbers into values; returns one past the row's newline, or
/// nullptr if any check of the serial reader would fail or is not certain to pass (then the serial
/// reader parses the row again and gives its message). Defined in imu_csv.cpp.
const char* parse_complete_row(const char* row, const char* limit, std::size_t columns, double* values);

class ParallelCsvBlocks {
 public:
  /// Starts `threads` (1 .. kMaxCsvParseThreads) workers reading fd from file offset `start` in
  /// blocks of `block_bytes` (1 .. kMaxParallelCsvBlockBytes) new bytes; `columns` numbers per row.
  /// Throws std::system_error if a thread cannot be started (the ones started are joined) or
  /// std::bad_alloc; the caller then reads serially from `start`.
  ParallelCsvBlocks(int fd, std::uint64_t start, std::size_t columns, unsigned threads, std::size_t block_bytes);
  /// Stops and joins the workers (also when the caller stops early on an error).
  ~ParallelCsvBlocks();
  ParallelCsvBlocks(const ParallelCsvBlocks&) = delete;
  ParallelCsvBlocks& operator=(const ParallelCsvBlocks&) = delete;

  enum class Next {
    kRow,     // values holds the next row
    kSerial,  // the serial reader must continue at file offset `serial_offset` (the start of a line)
    kEnd,     // end of the file, every row delivered
  };
  Next next(double* values, std::uint64_t& serial_offset);

 private:
  enum class State { kFree, kFilling, kReady };
  struct Block {
    std::unique_ptr<char[]> text;      // block_bytes_ + kMaxCarry bytes
    std::unique_ptr<double[]> values;  // rows * columns parsed numbers (left uninitialised)
    std::size_t value_capacity = 0;    // doubles of values
    std::size_t size = 0;              // bytes of text up to and including its last newline
    std::uint64_t file_offset = 0;     // file offset of text[0]
    std::size_t rows = 0;              // rows parsed by the fast path
    std::size_t serial_from = 0;       // text offset where the serial reader takes over, if `serial`
    bool serial = false;
    bool end = false;  // the last block of the file (after its rows: the end)
    State state = State::kFree;
  };

  void work();
  /// Claims the next block of the file, reads and parses it: a worker (wait) waits for its turn to
  /// read and for a free buffer; the consumer (no wait) only if neither is needed. False if it did not.
  bool process_next_block(bool wait);
  void fill(Block& block);   // under read_mutex_
  void parse(Block& block);  // outside any lock: the block is the worker's alone

  const int fd_;
  const std::size_t columns_;
  const std::size_t block_bytes_;
  std::vector<Block> blocks_;  // a ring: block k of the file is blocks_[k % size]

  std::mutex read_mutex_;  // one worker reads the file at a time; guards the members below
  std::uint64_t read_offset_;
  std::unique_ptr<char[]> carry_;  // the partial line after the last block's final newline
  std::size_t carry_size_ = 0;

  std::mutex state_mutex_;  // guards the blocks' state and the members below
  std::condition_variable block_free_;
  std::condition_variable block_ready_;
  std::uint64_t next_fill_ = 0;     // the next block of the file to be read
  bool reading_done_ = false;       // the last block is read (end, or the serial reader takes over)
  bool stop_ = false;

  // The consumer's position (its thread only).
  std::uint64_t next_consume_ = 0;
  Block* current_ = nullptr;
  std::size_t current_row_ = 0;

  std::vector<std::thread> workers_;
};

}  // namespace sinscal::io::detail
