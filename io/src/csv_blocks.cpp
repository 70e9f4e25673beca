#include "csv_blocks.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <new>
#include <system_error>

namespace sinscal::io::detail {

namespace {
// The longest partial line carried into the next block; a longer line ends the parallel part (the
// serial reader reports or accepts it). A SPEC CSV line is below 200 bytes.
constexpr std::size_t kMaxCarry = 1 << 16;
// Values first allocated per block: one per 16 bytes of text (a SPEC row has ~18 bytes per number);
// a block of shorter numbers grows its buffer.
constexpr std::size_t kTextBytesPerValue = 16;
}  // namespace

ParallelCsvBlocks::ParallelCsvBlocks(int fd, std::uint64_t start, std::size_t columns, unsigned threads,
                                     std::size_t block_bytes)
    : fd_(fd),
      columns_(columns),
      block_bytes_(std::max<std::size_t>(block_bytes, 1)),
      blocks_(threads + 2),
      read_offset_(start),
      carry_(new char[kMaxCarry]) {
  const std::size_t capacity = block_bytes_ + kMaxCarry;
  for (Block& block : blocks_) {
    block.text.reset(new char[capacity]);
    block.value_capacity = std::max<std::size_t>(capacity / kTextBytesPerValue, columns_);
    block.values.reset(new double[block.value_capacity]);
  }
  try {
    for (unsigned k = 0; k < threads; ++k) workers_.emplace_back([this] { work(); });
  } catch (...) {
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      stop_ = true;
    }
    block_free_.notify_all();
    for (std::thread& worker : workers_) worker.join();
    throw;
  }
}

ParallelCsvBlocks::~ParallelCsvBlocks() {
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    stop_ = true;
  }
  block_free_.notify_all();
  for (std::thread& worker : workers_) worker.join();
}

void ParallelCsvBlocks::work() {
  while (process_next_block(true)) {
  }
}

bool ParallelCsvBlocks::process_next_block(bool wait) {
  // Blocks are read in file order: the reader of block k holds read_mutex_ until block k is read and
  // its partial last line carried, so block k + 1 starts where block k ends. The consumer, helping,
  // only goes ahead if no worker is reading and the next buffer is free: it never waits here, so it
  // cannot hold up the workers or itself.
  std::unique_lock<std::mutex> read_lock(read_mutex_, std::defer_lock);
  if (wait) {
    read_lock.lock();
  } else if (!read_lock.try_lock()) {
    return false;
  }
  Block* const block = &blocks_[next_fill_ % blocks_.size()];
  {
    std::unique_lock<std::mutex> lock(state_mutex_);
    if (wait) block_free_.wait(lock, [&] { return stop_ || reading_done_ || block->state == State::kFree; });
    if (stop_ || reading_done_ || block->state != State::kFree) return false;
    block->state = State::kFilling;
    ++next_fill_;
  }
  fill(*block);
  read_lock.unlock();
  parse(*block);
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    block->state = State::kReady;
  }
  block_ready_.notify_all();
  return true;
}

void ParallelCsvBlocks::fill(Block& block) {
  block.file_offset = read_offset_ - carry_size_;
  block.rows = 0;
  block.serial = false;
  block.serial_from = 0;
  block.end = false;
  std::memcpy(block.text.get(), carry_.get(), carry_size_);
  std::size_t size = carry_size_;
  carry_size_ = 0;
  const std::size_t target = size + block_bytes_;
  bool eof = false;
  bool error = false;
  while (size < target) {
    const ssize_t got = ::read(fd_, block.text.get() + size, target - size);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      eof = got == 0;
      error = got < 0;
      break;
    }
    size += static_cast<std::size_t>(got);
    read_offset_ += static_cast<std::uint64_t>(got);
  }
  const void* last_newline = size > 0 ? ::memrchr(block.text.get(), '\n', size) : nullptr;
  const std::size_t complete =
      last_newline == nullptr ? 0 : static_cast<std::size_t>(static_cast<const char*>(last_newline) - block.text.get()) + 1;
  const std::size_t tail = size - complete;
  block.size = complete;
  bool last = false;
  if (error) {
    // The serial reader reads this block again and reports the error (or reads it).
    block.size = 0;
    block.serial = true;
    last = true;
  } else if (eof || tail > kMaxCarry) {
    // A final line without a newline, or a line longer than the carry: the serial reader's.
    block.serial = tail > 0;
    block.serial_from = complete;
    block.end = tail == 0;
    last = true;
  } else {
    std::memcpy(carry_.get(), block.text.get() + complete, tail);
    carry_size_ = tail;
  }
  if (last) {
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      reading_done_ = true;
    }
    block_free_.notify_all();
  }
}

void ParallelCsvBlocks::parse(Block& block) {
  const char* const text = block.text.get();
  const char* const limit = text + block.size;
  const char* row = text;
  std::size_t rows = 0;
  while (row != limit) {
    if ((rows + 1) * columns_ > block.value_capacity) {
      const std::size_t capacity = 2 * block.value_capacity;
      std::unique_ptr<double[]> larger(new (std::nothrow) double[capacity]);
      if (!larger) {
        // Out of memory in a worker: the serial reader, which needs no values buffer, continues here.
        block.serial = true;
        block.serial_from = static_cast<std::size_t>(row - text);
        block.end = false;
        break;
      }
      std::memcpy(larger.get(), block.values.get(), rows * columns_ * sizeof(double));
      block.values = std::move(larger);
      block.value_capacity = capacity;
    }
    const char* const next = parse_complete_row(row, limit, columns_, block.values.get() + rows * columns_);
    if (next == nullptr) {
      // The first row the fast path does not accept: the serial reader continues from it.
      block.serial = true;
      block.serial_from = static_cast<std::size_t>(row - text);
      block.end = false;
      break;
    }
    row = next;
    ++rows;
  }
  block.rows = rows;
}

ParallelCsvBlocks::Next ParallelCsvBlocks::next(double* values, std::uint64_t& serial_offset) {
  for (;;) {
    if (current_ != nullptr) {
      if (current_row_ < current_->rows) {
        std::memcpy(values, current_->values.get() + current_row_ * columns_, columns_ * sizeof(double));
        ++current_row_;
        return Next::kRow;
      }
      if (current_->serial) {
        serial_offset = current_->file_offset + current_->serial_from;
        return Next::kSerial;
      }
      if (current_->end) return Next::kEnd;
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        current_->state = State::kFree;
      }
      block_free_.notify_all();
      current_ = nullptr;
    }
    Block* const block = &blocks_[next_consume_ % blocks_.size()];
    // While the block is not parsed yet, the consumer parses a later one itself (it is consumed when
    // its turn comes); only when it cannot does it sleep.
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(state_mutex_);
        if (block->state == State::kReady) break;
      }
      if (!process_next_block(false)) {
        std::unique_lock<std::mutex> lock(state_mutex_);
        block_ready_.wait(lock, [&] { return block->state == State::kReady; });
        break;
      }
    }
    ++next_consume_;
    current_ = block;
    current_row_ = 0;
  }
}

}  // namespace sinscal::io::detail
