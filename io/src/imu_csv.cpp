#include "sinscal/io/imu_csv.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "sinscal/io/detail/csv_number.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"

namespace sinscal::io {

namespace {

constexpr std::size_t kReadBlockSize = 1 << 20;   // bytes per read(2)
constexpr std::size_t kWriterFlushSize = 1 << 16; // bytes buffered by the writers

bool is_binary_byte(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u == 0 || (u < 0x20 && c != '\t' && c != '\r' && c != '\n');
}

bool has_binary(const char* begin, const char* end) {
  return std::any_of(begin, end, is_binary_byte);
}

std::string shown(const char* begin, const char* end) {
  return quoted_field(std::string_view(begin, static_cast<std::size_t>(end - begin)));
}

std::string number_text(double x) { return format_significant(x, 12); }

const char* skip_blanks(const char* p, const char* end) {
  while (p != end && (*p == ' ' || *p == '\t')) ++p;
  return p;
}

}  // namespace

NumericCsvReader::NumericCsvReader(std::string path, std::string header, std::vector<std::string> columns)
    : path_(std::move(path)) {
  open({CsvLayout{std::move(header), std::move(columns)}});
}

NumericCsvReader::NumericCsvReader(std::string path, std::vector<CsvLayout> layouts) : path_(std::move(path)) {
  open(layouts);
}

void NumericCsvReader::open(const std::vector<CsvLayout>& layouts) {
  // The accepted headers for messages: "A" or "A" or "B".
  std::string expected_header = "\"" + layouts.front().header + "\"";
  for (std::size_t k = 1; k < layouts.size(); ++k) expected_header += " or \"" + layouts[k].header + "\"";
  fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    throw_input_error(path_, "", std::string("cannot open file for reading (") + std::strerror(errno) + ")");
  }
  // The destructor does not run when the constructor throws: close the file on every rejection.
  try {
    struct stat info {};
    if (::fstat(fd_, &info) == 0 && S_ISDIR(info.st_mode)) {
      throw_input_error(path_, "", "expected a CSV file, got a directory");
    }
    buffer_.reset(new char[kReadBlockSize + kMaxCsvLineLength]);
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
    const auto match = std::find_if(layouts.begin(), layouts.end(), [&](const CsvLayout& l) { return l.header == found; });
    if (match == layouts.end()) {
      fail("expected the header line " + expected_header + ", got " + shown(begin, end));
    }
    layout_ = static_cast<std::size_t>(match - layouts.begin());
    columns_ = match->columns;
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

NumericCsvReader::~NumericCsvReader() {
  if (fd_ >= 0) ::close(fd_);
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
  constexpr std::size_t capacity = kReadBlockSize + kMaxCsvLineLength;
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
    // happens to start must not change the verdict (a line that straddles the buffer's end is read on
    // after the buffer is compacted, and then reported, or accepted, by its length alone).
    if (pending > kMaxCsvLineLength && (eof_ || (position_ == 0 && filled_ == capacity))) {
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
    }
    const ssize_t got = ::read(fd_, buffer_.get() + filled_, capacity - filled_);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw_input_error(path_, "line " + std::to_string(line_ + 1),
                        std::string("read error (") + std::strerror(errno) + ")");
    }
    eof_ = got == 0;
    filled_ += static_cast<std::size_t>(got);
  }
}

bool NumericCsvReader::next_row(double* values) {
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
    const std::from_chars_result result = detail::parse_csv_number(p, end, values[c]);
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
      const std::size_t fields = 1 + static_cast<std::size_t>(std::count(begin, end, ','));
      if (fields != n) {
        fail_row(begin, end, "expected " + std::to_string(n) + " comma-separated numbers, got " +
                                 std::to_string(fields) + " fields");
      }
      const char* field_end = std::find(field_begin, end, ',');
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

std::optional<std::string> time_step_problem(double previous, double t, double nominal, double tolerance) {
  const double step = t - previous;
  const auto step_text = [&] {
    return "time step " + number_text(step) + " s (from " + number_text(previous) + " s to " + number_text(t) + " s)";
  };
  // docs/formats.md "Gaps and clock jitter": within the tolerance a step is clock jitter (the
  // increments are over the row's own interval); longer is a gap, shorter a time jump.
  if (step - nominal > tolerance * nominal) {
    return step_text() + " is more than " + number_text(1.0 + tolerance) + " times the nominal step " +
           number_text(nominal) + " s: a gap of about " + number_text(std::round(step / nominal) - 1.0) +
           " missing sample(s) (missing samples or a time jump?)";
  }
  if (nominal - step > tolerance * nominal) {
    return step_text() + " is less than " + number_text(1.0 - tolerance) + " times the nominal step " +
           number_text(nominal) + " s: a time jump (a clock reset or a duplicated sample?)";
  }
  return std::nullopt;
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
    if (const std::optional<std::string> problem = time_step_problem(*previous_, t, *nominal_, options_.gap_tolerance)) {
      reader.fail(*problem);
    }
  } else if (options_.nominal_interval) {
    nominal_ = options_.nominal_interval;
  }
  previous_ = t;
}

ImuCsvReader::ImuCsvReader(const std::string& path, TimeSeriesOptions options)
    : reader_(path,
              {CsvLayout{kImuCsvHeader, {"t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z"}},
               CsvLayout{kImuCsvTemperatureHeader,
                         {"t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z", "temp_c"}}}),
      checker_(options) {}

bool ImuCsvReader::next(ImuSample& sample) {
  double v[8];
  if (!reader_.next_row(v)) return false;
  checker_.check(reader_, v[0]);
  sample.t = v[0];
  sample.dtheta = Vector3(v[1], v[2], v[3]);
  sample.dv = Vector3(v[4], v[5], v[6]);
  sample.temperature_c = kNoTemperature;
  if (has_temperature()) {
    const double temperature_c = v[7];
    sample.temperature_c = temperature_c;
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
  const double v[8] = {s.t, s.dtheta.x(), s.dtheta.y(), s.dtheta.z(), s.dv.x(), s.dv.y(), s.dv.z(), s.temperature_c};
  writer_.write_row(v, temperature_ ? 8 : 7);
}

}  // namespace sinscal::io
