// Fast streaming readers and writers of the docs/formats.md section 4 CSV files.
//
// IMU data (imu.csv), header line exactly:  t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z
//   t = end of the sample interval [s]; increments over (t_prev, t] in rad and m/s, sensor axes.
// or, with the IMU's temperature sensor, exactly: t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z,temp_c
//   temp_c = the IMU temperature at t [degC], within [kMinTemperatureC, kMaxTemperatureC] (a value in
//   kelvin or fahrenheit is caught by the upper bound). The reader keeps its mean/min/max
//   (TemperatureStats); the increments are unchanged.
//
// Reading: the file is read in blocks of 1 MiB with read(2); each line is found with memchr and its
// fields converted in place (detail::parse_csv_number: fast_float, the same correctly rounded doubles
// and the same verdicts as std::from_chars), with no per-line allocation and no iostreams. Memory stays
// bounded whatever the file size. Accepted: "\n" or "\r\n" line ends, a final line without newline,
// a UTF-8 byte-order mark, spaces or tabs around fields. Every rejection is an io::InputError "FILE: line N: ...":
//   - the header is not exactly the expected one (or the file is empty, a directory, missing);
//   - a row with fewer or more fields than the header, an empty row, a field that is not a number,
//     NaN or infinity, binary data (NUL or control bytes), a line longer than kMaxCsvLineLength;
//   - a time not after the previous row's; a time step longer than (1 + gap_tolerance) * nominal
//     (a gap: default 1.5 times, one missing sample makes 2) or shorter than (1 - gap_tolerance) *
//     nominal (a time jump). Steps in between are clock jitter (a host clock's steps of a few per
//     cent) and are accepted: increments are over each row's own interval, rates are integrated over
//     it (io/imu_layout.hpp). The nominal step is the caller's, or else the first interval of the file.
// Writing: one row per sample, numbers in the shortest form that reads back to the same double
// (std::to_chars), so files are deterministic and round-trip exactly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "sinscal/mechanization/imu_sample.hpp"

namespace sinscal::io {

inline constexpr const char* kImuCsvHeader = "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z";
/// The header of an IMU file with a temperature column (degC).
inline constexpr const char* kImuCsvTemperatureHeader = "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z,temp_c";
/// Accepted temperature range [degC]: absolute zero, and 200 degC (above any IMU's storage range;
/// 273 and more would be kelvin).
inline constexpr double kMinTemperatureC = -273.15;
inline constexpr double kMaxTemperatureC = 200.0;
/// Longer lines are rejected (a line of a SPEC CSV is below 200 bytes).
inline constexpr std::size_t kMaxCsvLineLength = 1 << 20;

/// Checks of the time column shared by the IMU and the reference readers.
struct TimeSeriesOptions {
  std::optional<double> nominal_interval;  // [s]; empty: the first interval of the file
  // allowed |dt - nominal| / nominal [-] (clock jitter); infinity: no check. 0.5: a missing sample
  // (a step of 2 nominal) is a gap, a host clock's 10 % steps are jitter.
  double gap_tolerance = 0.5;
};

/// One accepted header of a CSV file and the names of its fields (for messages).
struct CsvLayout {
  std::string header;
  std::vector<std::string> columns;
};

/// A numeric CSV with a fixed header, row by row (the engine of the IMU and reference readers).
class NumericCsvReader {
 public:
  /// Opens the file and checks the header line; `columns` names the fields for messages.
  NumericCsvReader(std::string path, std::string header, std::vector<std::string> columns);
  /// The same with several accepted headers (layout() says which one the file has).
  NumericCsvReader(std::string path, std::vector<CsvLayout> layouts);
  ~NumericCsvReader();
  NumericCsvReader(const NumericCsvReader&) = delete;
  NumericCsvReader& operator=(const NumericCsvReader&) = delete;

  /// Parses the next data row into values[0 .. columns-1]; false at the end of the file.
  bool next_row(double* values);
  /// Line number of the last line read (1 = header).
  std::size_t line() const { return line_; }
  const std::string& path() const { return path_; }
  std::size_t columns() const { return columns_.size(); }
  /// The name of field c (0-based) in the accepted layout, as messages show it.
  const std::string& column_name(std::size_t c) const { return columns_[c]; }
  /// Index of the accepted layout the file's header matched.
  std::size_t layout() const { return layout_; }
  /// Throws InputError "path: line N: what" for the last line read.
  [[noreturn]] void fail(const std::string& what) const;

 private:
  bool next_line(const char*& begin, const char*& end);
  [[noreturn]] void fail_row(const char* begin, const char* end, const std::string& what) const;
  void open(const std::vector<CsvLayout>& layouts);

  std::string path_;
  std::vector<std::string> columns_;
  std::size_t layout_ = 0;
  int fd_ = -1;
  // kReadBlockSize + kMaxCsvLineLength bytes, left uninitialised (read(2) fills what is used).
  std::unique_ptr<char[]> buffer_;
  std::size_t position_ = 0;  // next unread byte in buffer_
  std::size_t filled_ = 0;    // bytes of buffer_ holding file data
  bool eof_ = false;
  std::size_t line_ = 0;
};

/// The message of a step from `previous` to `t` that is a gap or a time jump against `nominal` with
/// the allowed |dt - nominal| / nominal `tolerance` (docs/formats.md "Gaps and clock jitter"); none
/// for clock jitter. Times that do not increase are the caller's check.
std::optional<std::string> time_step_problem(double previous, double t, double nominal, double tolerance);

/// Time checks of a series (increasing, no gaps).
class TimeSeriesChecker {
 public:
  explicit TimeSeriesChecker(TimeSeriesOptions options) : options_(options) {}
  /// Checks the time of the next row; throws through reader.fail() on a violation.
  void check(const NumericCsvReader& reader, double t);
  std::optional<double> nominal_interval() const { return nominal_; }

 private:
  TimeSeriesOptions options_;
  std::optional<double> previous_;
  std::optional<double> nominal_;
};

/// Mean, min and max of the temperature column of an IMU file [degC].
struct TemperatureStats {
  std::size_t samples = 0;
  double mean = 0.0;
  double min = 0.0;
  double max = 0.0;
};

/// Streaming reader of imu.csv.
///   ImuCsvReader reader("run/imu.csv");
///   ImuSample s;
///   while (reader.next(s)) { ... s.t, s.dtheta, s.dv ... }
class ImuCsvReader {
 public:
  explicit ImuCsvReader(const std::string& path, TimeSeriesOptions options = {});
  /// The next sample; false at the end of the file. Throws InputError on a bad row.
  bool next(ImuSample& sample);
  /// Line of the last row read (header = 1); rows read = line() - 1.
  std::size_t line() const { return reader_.line(); }
  const std::string& path() const { return reader_.path(); }
  /// The nominal sample interval: the caller's, or the first interval once two rows are read.
  std::optional<double> nominal_interval() const { return checker_.nominal_interval(); }
  /// True if the file has the temp_c column.
  bool has_temperature() const { return reader_.layout() == 1; }
  /// The temperature of the rows read so far (samples = 0 without the column).
  TemperatureStats temperature() const;

 private:
  NumericCsvReader reader_;
  TimeSeriesChecker checker_;
  double temperature_sum_ = 0.0;  // [degC], Kahan-compensated
  double temperature_compensation_ = 0.0;
  TemperatureStats temperature_;
};

/// Buffered CSV row writer with shortest round-trip numbers (the engine of the writers).
class NumericCsvWriter {
 public:
  NumericCsvWriter(std::ostream& out, const std::string& header);
  ~NumericCsvWriter();
  NumericCsvWriter(const NumericCsvWriter&) = delete;
  NumericCsvWriter& operator=(const NumericCsvWriter&) = delete;
  /// Writes one row; throws std::invalid_argument on a non-finite value (nothing is written).
  void write_row(const double* values, std::size_t count);
  /// Hands the buffered text to the stream (the caller checks the stream / commits the file).
  void flush();
  std::size_t rows() const { return rows_; }

 private:
  std::ostream* out_;
  std::string buffer_;
  std::size_t rows_ = 0;
};

/// Writes imu.csv rows to a stream (header first). Call flush() before committing the file.
class ImuCsvWriter {
 public:
  /// `temperature`: with the temp_c column (kImuCsvTemperatureHeader; every sample's
  /// temperature_c must then be finite).
  explicit ImuCsvWriter(std::ostream& out, bool temperature = false)
      : writer_(out, temperature ? kImuCsvTemperatureHeader : kImuCsvHeader), temperature_(temperature) {}
  void write(const ImuSample& sample);
  void flush() { writer_.flush(); }
  std::size_t rows() const { return writer_.rows(); }

 private:
  NumericCsvWriter writer_;
  bool temperature_ = false;
};

}  // namespace sinscal::io
