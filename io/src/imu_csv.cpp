#include "sinscal/io/imu_csv.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <new>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "sinscal/io/detail/fast_decimal.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"

#include "csv_blocks.hpp"

namespace sinscal::io {

namespace {

constexpr std::size_t kBlockSize = 1 << 20;          // bytes per read(2)
constexpr std::size_t kMinBufferSize = 4096;         // beyond a small file's size (room to see its end)
// The header is read with small reads: a large file's parsing threads read the rest themselves, and
// every page of the buffer read into is a page fault the first time.
constexpr std::size_t kHeaderReadSize = 1 << 16;
constexpr std::size_t kMaxShownField = 40;           // characters of a bad field quoted in messages
constexpr std::size_t kWriterFlushSize = 1 << 16;    // bytes buffered by the writers

bool is_binary_byte(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u == 0 || (u < 0x20 && c != '\t' && c != '\r' && c != '\n');
}

bool has_binary(const char* begin, const char* end) {
  for (const char* p = begin; p != end; ++p) {
    if (is_binary_byte(*p)) return true;
  }
  return false;
}

// A field for a message: printable characters only, truncated.
std::string shown(const char* begin, const char* end) {
  std::string text;
  for (const char* p = begin; p != end && text.size() < kMaxShownField; ++p) {
    text += is_binary_byte(*p) || static_cast<unsigned char>(*p) >= 0x7f ? '?' : *p;
  }
  if (static_cast<std::size_t>(end - begin) > kMaxShownField) text += "...";
  return "\"" + text + "\"";
}

std::string number_text(double x) {
  std::ostringstream out;
  out.precision(12);
  out << x;
  return out.str();
}

const char* skip_blanks(const char* p, const char* end) {
  while (p != end && (*p == ' ' || *p == '\t')) ++p;
  return p;
}

}  // namespace

namespace detail {

const char* parse_complete_row(const char* row, const char* limit, std::size_t columns, double* values) {
  // limit[-1] == '\n': no scan below passes it.
  const char* p = row;
  for (std::size_t c = 0; c < columns; ++c) {
    p = skip_blanks(p, limit);
    const std::from_chars_result result = parse_decimal(p, limit, values[c]);
    if (result.ec != std::errc() || !std::isfinite(values[c])) return nullptr;
    p = skip_blanks(result.ptr, limit);
    if (c + 1 < columns) {
      if (*p != ',') return nullptr;
    } else {
      if (*p == '\r') ++p;  // a CRLF line end
      if (*p != '\n') return nullptr;
    }
    ++p;
  }
  // p is one past the newline; the line (without it) must not be longer than the limit.
  if (static_cast<std::size_t>(p - 1 - row) > kMaxCsvLineLength) return nullptr;
  return p;
}

}  // namespace detail

NumericCsvReader::NumericCsvReader(std::string path, std::string header, std::vector<std::string> columns,
                                   CsvReadOptions options)
    : path_(std::move(path)) {
  open({CsvLayout{std::move(header), std::move(columns)}}, options);
}

NumericCsvReader::NumericCsvReader(std::string path, std::vector<CsvLayout> layouts, CsvReadOptions options)
    : path_(std::move(path)) {
  open(layouts, options);
}

void NumericCsvReader::open(const std::vector<CsvLayout>& layouts, const CsvReadOptions& options) {
  // The accepted headers for messages: "A" or "A" or "B".
  std::string expected_header = "\"" + layouts.front().header + "\"";
  for (std::size_t k = 1; k < layouts.size(); ++k) expected_header += " or \"" + layouts[k].header + "\"";
  fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    throw_input_error(path_, "", std::string("cannot open file for reading (") + std::strerror(errno) + ")");
  }
  // The destructor does not run when the constructor throws: close the file on every rejection
  // here (a rejected header used to leak one descriptor per file; found by fuzzing).
  try {
    struct stat info {};
    const bool have_info = ::fstat(fd_, &info) == 0;
    if (have_info && S_ISDIR(info.st_mode)) {
      throw_input_error(path_, "", "expected a CSV file, got a directory");
    }
    // A small regular file gets a buffer of its size (next_line() grows it to the full size if
    // the file grows while it is read).
    capacity_ = kBlockSize + kMaxCsvLineLength;
    if (have_info && S_ISREG(info.st_mode) && info.st_size >= 0 &&
        static_cast<std::size_t>(info.st_size) < capacity_ - kMinBufferSize) {
      capacity_ = static_cast<std::size_t>(info.st_size) + kMinBufferSize;
    }
    buffer_.reset(new char[capacity_]);
    const char* begin = nullptr;
    const char* end = nullptr;
    if (!next_line(begin, end)) {
      fail_row(nullptr, nullptr, "empty file: expected the header line " + expected_header);
    }
    // A UTF-8 byte-order mark before the header is tolerated.
    if (end - begin >= 3 && std::memcmp(begin, "\xEF\xBB\xBF", 3) == 0) begin += 3;
    if (has_binary(begin, end)) {
      fail("binary data: expected a text CSV file with the header line " + expected_header);
    }
    const std::string found(begin, end);
    layout_ = layouts.size();
    for (std::size_t k = 0; k < layouts.size() && layout_ == layouts.size(); ++k) {
      if (found == layouts[k].header) layout_ = k;
    }
    if (layout_ == layouts.size()) {
      fail("expected the header line " + expected_header + ", got " + shown(begin, end));
    }
    columns_ = layouts[layout_].columns;
    header_read_ = true;
    if (have_info && S_ISREG(info.st_mode) && info.st_size > 0) {
      start_parallel(options, static_cast<std::uint64_t>(info.st_size));
    }
  } catch (...) {
    parallel_.reset();  // (nothing throws after the workers start today; if it did, join them first)
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

NumericCsvReader::~NumericCsvReader() {
  parallel_.reset();  // joins the workers before their file is closed
  if (fd_ >= 0) ::close(fd_);
}

void NumericCsvReader::start_parallel(const CsvReadOptions& options, std::uint64_t file_size) {
  // Default: a worker per hardware thread but one (the caller's thread parses too while it waits for
  // a block); none on a single CPU, where a worker would only add switching.
  const unsigned hardware = std::thread::hardware_concurrency();
  const unsigned threads = std::min(
      options.parse_threads ? *options.parse_threads : (hardware >= 2 ? hardware - 1 : 0u), kMaxCsvParseThreads);
  const std::size_t block_bytes =
      std::clamp<std::size_t>(options.parallel_block_bytes, 1, kMaxParallelCsvBlockBytes);
  const std::uint64_t data_offset = position_;  // the first data line (the buffer holds the file's start)
  if (threads == 0 || file_size < data_offset || file_size - data_offset < options.min_parallel_bytes) return;
  // The workers read from the first data line on (read(2) moves the shared file offset). If the file
  // cannot seek, nothing has changed yet: stay serial.
  if (::lseek(fd_, static_cast<off_t>(data_offset), SEEK_SET) < 0) return;
  try {
    parallel_ = std::make_unique<detail::ParallelCsvBlocks>(fd_, data_offset, columns_.size(), threads, block_bytes);
  } catch (const std::system_error&) {
    restart_serial_at(data_offset);  // a thread could not be started: the serial reader parses (same results)
    return;
  } catch (const std::bad_alloc&) {
    restart_serial_at(data_offset);  // no memory for the blocks: likewise
    return;
  }
  // The serial buffer is not needed until a restart.
  buffer_.reset();
  capacity_ = position_ = filled_ = complete_ = 0;
}

void NumericCsvReader::restart_serial_at(std::uint64_t offset) {
  parallel_.reset();
  // Until the buffer and the file offset are both right, the reader delivers nothing more.
  ended_ = true;
  std::unique_ptr<char[]> buffer(new char[kBlockSize + kMaxCsvLineLength]);
  if (::lseek(fd_, static_cast<off_t>(offset), SEEK_SET) < 0) {
    throw_input_error(path_, "line " + std::to_string(line_ + 1),
                      std::string("cannot seek in the file (") + std::strerror(errno) + ")");
  }
  buffer_ = std::move(buffer);
  capacity_ = kBlockSize + kMaxCsvLineLength;
  position_ = filled_ = complete_ = 0;
  eof_ = false;
  ended_ = false;
}

void NumericCsvReader::fail(const std::string& what) const {
  throw_input_error(path_, "line " + std::to_string(line_), what);
}

void NumericCsvReader::fail_row(const char* begin, const char* end, const std::string& what) const {
  if (begin != nullptr && has_binary(begin, end)) {
    fail("binary data (NUL or control bytes): expected a text CSV row");
  }
  if (line_ <= 1 && begin == nullptr) {
    throw_input_error(path_, "", what);
  }
  fail(what);
}

bool NumericCsvReader::next_line(const char*& begin, const char*& end) {
  for (;;) {
    const char* data = buffer_.get();
    const void* newline = std::memchr(data + position_, '\n', filled_ - position_);
    if (newline != nullptr) {
      begin = data + position_;
      end = static_cast<const char*>(newline);
      position_ = static_cast<std::size_t>(end - data) + 1;
      ++line_;
      if (static_cast<std::size_t>(end - begin) > kMaxCsvLineLength) {
        fail("line longer than " + std::to_string(kMaxCsvLineLength) + " bytes");
      }
      if (end != begin && end[-1] == '\r') --end;
      return true;
    }
    const std::size_t pending = filled_ - position_;
    // Too long without a newline, once no more of the line fits (or the file ends): where the buffer
    // happens to start must not change the verdict (a line of 1.5 MiB that straddles the buffer's end
    // is read on after a compaction, and then reported, or accepted, by its length alone).
    if (pending > kMaxCsvLineLength && (eof_ || (position_ == 0 && filled_ == capacity_))) {
      ++line_;
      fail("line longer than " + std::to_string(kMaxCsvLineLength) + " bytes (binary data or a missing newline?)");
    }
    if (eof_) {
      if (pending == 0) return false;
      begin = data + position_;
      end = data + filled_;
      position_ = filled_;
      ++line_;
      if (end != begin && end[-1] == '\r') --end;
      return true;
    }
    // Keep the partial line, refill behind it.
    if (position_ > 0) {
      std::memmove(buffer_.get(), buffer_.get() + position_, pending);
      position_ = 0;
      filled_ = pending;
      complete_ = 0;
    }
    if (filled_ == capacity_) {
      // A small file's buffer is full of one partial line: the file grew since it was opened.
      const std::size_t full = kBlockSize + kMaxCsvLineLength;
      std::unique_ptr<char[]> larger(new char[full]);
      std::memcpy(larger.get(), buffer_.get(), filled_);
      buffer_ = std::move(larger);
      capacity_ = full;
    }
    const std::size_t wanted = header_read_ ? capacity_ - filled_ : std::min(capacity_ - filled_, kHeaderReadSize);
    const ssize_t got = ::read(fd_, buffer_.get() + filled_, wanted);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw_input_error(path_, "line " + std::to_string(line_ + 1),
                        std::string("read error (") + std::strerror(errno) + ")");
    }
    if (got == 0) {
      eof_ = true;
    } else {
      // The pending partial line has no newline: the last complete line ends in the new bytes.
      const void* last_newline = ::memrchr(buffer_.get() + filled_, '\n', static_cast<std::size_t>(got));
      filled_ += static_cast<std::size_t>(got);
      if (last_newline != nullptr) {
        complete_ = static_cast<std::size_t>(static_cast<const char*>(last_newline) - buffer_.get()) + 1;
      }
    }
  }
}

bool NumericCsvReader::next_row(double* values) {
  if (ended_) return false;
  if (parallel_) {
    std::uint64_t serial_offset = 0;
    switch (parallel_->next(values, serial_offset)) {
      case detail::ParallelCsvBlocks::Next::kRow:
        ++line_;
        return true;
      case detail::ParallelCsvBlocks::Next::kEnd:
        parallel_.reset();
        ended_ = true;  // every later call returns false (the serial buffer is gone)
        return false;
      case detail::ParallelCsvBlocks::Next::kSerial:
        restart_serial_at(serial_offset);
        break;
    }
  }
  if (position_ < complete_ && next_complete_row(values)) return true;
  return next_row_checked(values);
}

// The fast path, a single pass over the buffer: the row at position_ ends with a newline before
// complete_, so no search for the end of the line is needed before the fields are parsed. It accepts
// the row only if every check of next_row_checked() passes (field count, numbers, finite values,
// separators, blanks, the line length); otherwise it leaves position_ and line_ as they are and
// next_row_checked() parses the row again and gives its located message.
bool NumericCsvReader::next_complete_row(double* values) {
  const char* const row = buffer_.get() + position_;
  const char* const next = detail::parse_complete_row(row, buffer_.get() + complete_, columns_.size(), values);
  if (next == nullptr) return false;
  position_ = static_cast<std::size_t>(next - buffer_.get());
  ++line_;
  return true;
}

bool NumericCsvReader::next_row_checked(double* values) {
  const char* begin = nullptr;
  const char* end = nullptr;
  if (!next_line(begin, end)) return false;
  const std::size_t n = columns_.size();
  if (begin == end) {
    fail("empty row: expected " + std::to_string(n) + " comma-separated numbers");
  }
  const char* p = begin;
  for (std::size_t c = 0; c < n; ++c) {
    p = skip_blanks(p, end);
    const char* field_begin = p;
    const std::from_chars_result result = detail::parse_decimal(p, end, values[c]);
    const char* after = skip_blanks(result.ptr, end);
    const bool separator_ok = c + 1 < n ? (after != end && *after == ',') : after == end;
    if (result.ec == std::errc::result_out_of_range && separator_ok) {
      // A well-formed number that no double holds (1e400, or an underflow such as 1e-400).
      fail_row(begin, end, "column " + std::to_string(c + 1) + " (" + columns_[c] +
                               "): expected a finite number within the range of a double, got " +
                               shown(field_begin, result.ptr));
    }
    if (result.ec != std::errc() || !separator_ok) {
      // Diagnose: wrong field count, or a field that is not a number.
      std::size_t fields = 1;
      for (const char* q = begin; q != end; ++q) fields += *q == ',' ? 1 : 0;
      if (fields != n) {
        fail_row(begin, end, "expected " + std::to_string(n) + " comma-separated numbers, got " +
                                 std::to_string(fields) + " fields");
      }
      const char* field_end = static_cast<const char*>(std::memchr(field_begin, ',', static_cast<std::size_t>(end - field_begin)));
      if (field_end == nullptr) field_end = end;
      fail_row(begin, end, "column " + std::to_string(c + 1) + " (" + columns_[c] + "): expected a number, got " +
                               shown(field_begin, field_end));
    }
    if (!std::isfinite(values[c])) {
      fail_row(begin, end, "column " + std::to_string(c + 1) + " (" + columns_[c] + "): expected a finite number, got " +
                               shown(field_begin, result.ptr));
    }
    p = after + 1;
  }
  return true;
}

void TimeSeriesChecker::check(const NumericCsvReader& reader, double t) {
  if (previous_) {
    const double step = t - *previous_;
    if (!(step > 0.0)) {
      reader.fail("time " + number_text(t) + " s is not after the previous row's " + number_text(*previous_) +
                  " s (times must increase)");
    }
    if (!nominal_) {
      nominal_ = options_.nominal_interval ? *options_.nominal_interval : step;
    }
    if (std::abs(step - *nominal_) > options_.gap_tolerance * *nominal_) {
      reader.fail("time step " + number_text(step) + " s (from " + number_text(*previous_) + " s to " + number_text(t) +
                  " s) deviates from the nominal step " + number_text(*nominal_) + " s by more than " +
                  number_text(100.0 * options_.gap_tolerance) + " % (missing samples or a time jump?)");
    }
  } else if (options_.nominal_interval) {
    nominal_ = options_.nominal_interval;
  }
  previous_ = t;
}

ImuCsvReader::ImuCsvReader(const std::string& path, TimeSeriesOptions options, CsvReadOptions read)
    : reader_(path,
              {CsvLayout{kImuCsvHeader, {"t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z"}},
               CsvLayout{kImuCsvTemperatureHeader,
                         {"t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z", "temp_c"}}},
              read),
      checker_(options) {}

bool ImuCsvReader::next(ImuSample& sample) {
  double v[8];
  if (!reader_.next_row(v)) return false;
  checker_.check(reader_, v[0]);
  sample.t = v[0];
  sample.dtheta = Vector3(v[1], v[2], v[3]);
  sample.dv = Vector3(v[4], v[5], v[6]);
  if (has_temperature()) {
    const double temperature_c = v[7];
    if (!(temperature_c >= kMinTemperatureC && temperature_c <= kMaxTemperatureC)) {
      reader_.fail("column 8 (temp_c): expected a temperature in degC within [" + number_text(kMinTemperatureC) +
                   ", " + number_text(kMaxTemperatureC) + "], got " + number_text(temperature_c) +
                   " (kelvin or fahrenheit?)");
    }
    if (temperature_.samples == 0) {
      temperature_.min = temperature_c;
      temperature_.max = temperature_c;
    }
    temperature_.min = std::min(temperature_.min, temperature_c);
    temperature_.max = std::max(temperature_.max, temperature_c);
    ++temperature_.samples;
    // Kahan summation: the mean of 10^7 samples stays exact to round-off.
    const double term = temperature_c - temperature_compensation_;
    const double sum = temperature_sum_ + term;
    temperature_compensation_ = (sum - temperature_sum_) - term;
    temperature_sum_ = sum;
  }
  return true;
}

TemperatureStats ImuCsvReader::temperature() const {
  TemperatureStats stats = temperature_;
  if (stats.samples > 0) stats.mean = temperature_sum_ / static_cast<double>(stats.samples);
  return stats;
}

NumericCsvWriter::NumericCsvWriter(std::ostream& out, const std::string& header) : out_(&out) {
  buffer_.reserve(kWriterFlushSize + 512);
  buffer_ += header;
  buffer_ += '\n';
}

NumericCsvWriter::~NumericCsvWriter() {
  try {
    flush();
  } catch (...) {
    // A destructor must not throw; the caller's explicit flush() reports errors.
  }
}

void NumericCsvWriter::write_row(const double* values, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(values[i])) {
      throw std::invalid_argument("CSV writer: non-finite value in row " + std::to_string(rows_ + 1) + ", column " +
                                  std::to_string(i + 1));
    }
  }
  for (std::size_t i = 0; i < count; ++i) {
    if (i > 0) buffer_ += ',';
    append_double(buffer_, values[i]);
  }
  buffer_ += '\n';
  ++rows_;
  if (buffer_.size() >= kWriterFlushSize) flush();
}

void NumericCsvWriter::flush() {
  if (!buffer_.empty()) {
    out_->write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
  }
}

void ImuCsvWriter::write(const ImuSample& s) {
  const double v[7] = {s.t, s.dtheta.x(), s.dtheta.y(), s.dtheta.z(), s.dv.x(), s.dv.y(), s.dv.z()};
  writer_.write_row(v, 7);
}

}  // namespace sinscal::io
