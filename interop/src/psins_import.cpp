#include "sinscal/interop/psins_import.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <system_error>
#include <vector>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::interop {

using namespace sinscal::io;  // the readers, writers and number formats these formats are made of

namespace {

constexpr std::size_t kPsinsColumns = 7;        // wm(3) vm(3) t
constexpr std::size_t kColumnsWithoutTime = 6;  // wm(3) vm(3)
constexpr std::size_t kMaxLineLength = 1 << 16;  // a PSINS row is below 200 characters
const std::array<const char*, kPsinsColumns> kColumnNames = {"wm_x", "wm_y", "wm_z", "vm_x", "vm_y", "vm_z", "t"};

std::string number_text(double x) { return format_significant(x, 12); }

bool is_separator(char c) { return c == ' ' || c == '\t' || c == ',' || c == ';' || c == '\r'; }

/// Two spacings of the stored time representation at t: the error a step between two rounded
/// time stamps can carry (float32: 2^-23 |t| a spacing; float64 and decimal text: negligible).
double time_quantisation(double t, PsinsPrecision precision) {
  if (precision != PsinsPrecision::float32) return 0.0;
  const float tf = static_cast<float>(std::abs(t));
  return 2.0 * static_cast<double>(std::nextafter(tf, std::numeric_limits<float>::infinity()) - tf);
}

/// The median of a non-empty list (the lower middle one of an even count: gaps are long steps).
double median_of(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>((values.size() - 1) / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

/// Rows kept before the nominal step is known (without --rate-hz it is the median of their steps).
constexpr std::size_t kNominalRows = 101;
constexpr double kMinPlausibleStep = 1e-6;  // [s] 1 MHz: faster than any strapdown IMU output
constexpr double kMaxPlausibleStep = 10.0;  // [s] 0.1 Hz: slower than any IMU record

/// Time checks and the conversion of one row, shared by the text and the binary reader.
class RowConverter {
 public:
  RowConverter(std::string path, const PsinsImportOptions& options, PsinsPrecision precision, std::ostream& out)
      : path_(std::move(path)), options_(options), precision_(precision), writer_(out) {
    if (options.rate_hz) {
      if (!(*options.rate_hz > 0.0) || !std::isfinite(*options.rate_hz)) {
        throw std::invalid_argument("import_psins: the rate must be a positive number of Hz");
      }
      nominal_ = 1.0 / *options.rate_hz;
    }
    if (options.rebuild_time && !options.rate_hz) {
      throw std::invalid_argument("import_psins: rebuilding the time stamps needs the rate (--rate-hz)");
    }
    if (!(options.gap_tolerance >= 0.0) || !(options.gap_tolerance < 0.5)) {
      throw std::invalid_argument("import_psins: the gap tolerance must be in [0, 0.5)");
    }
  }

  /// values: wm vm [t]; `where` locates the row for messages ("line 12", "record 3").
  void convert(const double* values, std::size_t columns, const std::string& where) {
    for (std::size_t c = 0; c < columns; ++c) {
      if (!std::isfinite(values[c])) {
        throw_input_error(path_, where,
                          std::string("column ") + kColumnNames[c] + ": expected a finite number, got " +
                              format_double(values[c]));
      }
    }
    Row row;
    row.where = where;
    ++rows_seen_;
    row.sample.t = columns == kPsinsColumns ? values[6] : static_cast<double>(rows_seen_) * *nominal_;
    row.sample.dtheta = Vector3(values[0], values[1], values[2]);
    row.sample.dv = Vector3(values[3], values[4], values[5]);
    if (nominal_) {
      emit(row);
      return;
    }
    if (!pending_.empty() && !(row.sample.t > pending_.back().sample.t)) {
      throw_input_error(path_, where, not_after_message(row.sample.t, pending_.back().sample.t));
    }
    pending_.push_back(row);
    if (pending_.size() == kNominalRows) flush_pending();
  }

  PsinsImportSummary finish(std::size_t columns) {
    flush_pending();
    writer_.flush();
    summary_.columns = columns;
    summary_.precision = precision_;
    summary_.nominal_interval = nominal_ ? *nominal_ : 0.0;
    return summary_;
  }

 private:
  struct Row {
    ImuSample sample;
    std::string where;
  };

  static std::string not_after_message(double t, double previous) {
    return "time " + number_text(t) + " s is not after the previous row's " + number_text(previous) +
           " s (times must increase)";
  }

  /// The nominal step from the median of the kept rows' steps.
  void flush_pending() {
    if (pending_.empty()) return;
    if (!nominal_ && pending_.size() >= 2) {
      std::vector<double> steps;
      for (std::size_t k = 1; k < pending_.size(); ++k) steps.push_back(pending_[k].sample.t - pending_[k - 1].sample.t);
      const double median = median_of(steps);
      if (!(median >= kMinPlausibleStep && median <= kMaxPlausibleStep)) {
        throw_input_error(path_, pending_[0].where + " to " + pending_.back().where,
                          "the median time step " + number_text(median) +
                              " s is not a sample interval of an IMU (expected 1 us to 10 s): not PSINS [wm vm t] "
                              "rows, or the wrong binary precision?");
      }
      nominal_ = median;
    }
    for (const Row& row : pending_) emit(row);
    pending_.clear();
  }

  void emit(const Row& row) {
    ImuSample sample = row.sample;
    check_time(sample.t, row.where);
    if (summary_.rows == 0) summary_.t_first = sample.t;
    summary_.t_last = sample.t;
    if (options_.rebuild_time) {
      const double rate = *options_.rate_hz;
      if (summary_.rows == 0) {
        // The grid k / rate when the first stamp lies on it within its own rounding (PSINS:
        // t = k ts), else t_1 + k / rate.
        const double k_first = std::round(sample.t * rate);
        const double rounding = time_quantisation(sample.t, precision_) + 1e-12 * std::max(1.0, std::abs(sample.t));
        if (std::abs(sample.t - k_first / rate) <= rounding) grid_first_index_ = k_first;
      }
      const double index = std::round((sample.t - summary_.t_first) * rate);
      const double t_grid =
          grid_first_index_ ? (*grid_first_index_ + index) / rate : summary_.t_first + index / rate;
      const double correction = std::abs(t_grid - sample.t);
      if (correction > 0.25 / rate) {
        throw_input_error(path_, row.where,
                          "time " + number_text(sample.t) + " s is " + number_text(correction) +
                              " s from the nearest point of the grid of " + number_text(rate) +
                              " Hz (more than a quarter step): the rate does not fit the time stamps (--rate-hz)");
      }
      summary_.largest_time_correction = std::max(summary_.largest_time_correction, correction);
      sample.t = t_grid;
    }
    ++summary_.rows;
    writer_.write(sample);
  }

  void check_time(double t, const std::string& where) {
    if (previous_) {
      const double step = t - *previous_;
      if (!(step > 0.0)) throw_input_error(path_, where, not_after_message(t, *previous_));
      summary_.largest_step = std::max(summary_.largest_step, step);
      const double allowance = options_.gap_tolerance * *nominal_ + time_quantisation(t, precision_);
      const std::string step_text = "time step " + number_text(step) + " s (from " + number_text(*previous_) +
                                    " s to " + number_text(t) + " s)";
      if (step < *nominal_ - allowance) {
        throw_input_error(path_, where,
                          step_text + " is shorter than the nominal step " + number_text(*nominal_) + " s by more than " +
                              number_text(100.0 * options_.gap_tolerance) +
                              " % (a broken time column, the wrong --rate-hz or the wrong binary precision?)");
      }
      if (step > *nominal_ + allowance) {
        if (!options_.allow_gaps) {
          throw_input_error(path_, where,
                            step_text + " deviates from the nominal step " + number_text(*nominal_) +
                                " s by more than " + number_text(100.0 * options_.gap_tolerance) +
                                " % (missing samples, a time jump, or the wrong --rate-hz?)");
        }
        if (step > kMaxGapSteps * *nominal_) {
          throw_input_error(path_, where,
                            step_text + " is " + number_text(step / *nominal_) + " nominal steps of " +
                                number_text(*nominal_) + " s: more than " + number_text(kMaxGapSteps) +
                                " steps is not a gap in the data but a broken time column");
        }
        ++summary_.gaps;
      }
    }
    previous_ = t;
  }

  std::string path_;
  PsinsImportOptions options_;
  PsinsPrecision precision_;
  ImuCsvWriter writer_;
  PsinsImportSummary summary_;
  std::vector<Row> pending_;
  std::size_t rows_seen_ = 0;
  std::optional<double> grid_first_index_;  // rebuild_time: k of the first stamp on the grid k / rate
  std::optional<double> previous_;
  std::optional<double> nominal_;
};

std::ifstream open_input(const std::string& path, bool binary) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw_input_error(path, "", "expected a PSINS IMU data file, got a directory");
  }
  std::ifstream in(path, binary ? std::ios::binary : std::ios::in);
  if (!in) {
    throw_input_error(path, "", std::string("cannot open file for reading (") + std::strerror(errno) + ")");
  }
  return in;
}

PsinsImportSummary import_text(const std::string& path, const PsinsImportOptions& options, std::ostream& out) {
  std::ifstream in = open_input(path, false);
  RowConverter converter(path, options, PsinsPrecision::float64, out);
  std::string line;
  std::size_t line_number = 0;
  std::size_t columns = 0;
  std::vector<double> values(kPsinsColumns);
  while (std::getline(in, line)) {
    ++line_number;
    const std::string where = "line " + std::to_string(line_number);
    if (line.size() > kMaxLineLength) {
      throw_input_error(path, where, "line longer than " + std::to_string(kMaxLineLength) + " characters");
    }
    if (line_number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // UTF-8 byte-order mark
    std::size_t p = 0;
    while (p < line.size() && is_separator(line[p])) ++p;
    if (p == line.size() || line[p] == '%' || line[p] == '#') continue;  // blank or comment
    std::size_t count = 0;
    while (p < line.size()) {
      std::size_t end = p;
      while (end < line.size() && !is_separator(line[end])) ++end;
      const std::string_view field(line.data() + p, end - p);
      if (count == kPsinsColumns) {
        throw_input_error(path, where,
                          "more than " + std::to_string(kPsinsColumns) + " fields: expected wm(3) vm(3) t per row");
      }
      double value = 0.0;
      const char* first = field.data();
      const char* last = field.data() + field.size();
      if (!field.empty() && *first == '+') ++first;  // from_chars does not take a leading '+'
      const std::from_chars_result result = std::from_chars(first, last, value);
      if (result.ec == std::errc::result_out_of_range) {
        throw_input_error(path, where,
                          "field " + std::to_string(count + 1) + ": expected a number within the range of a double, got " +
                              quoted_field(field));
      }
      if (result.ec != std::errc() || result.ptr != last) {
        throw_input_error(path, where, "field " + std::to_string(count + 1) + ": expected a number, got " + quoted_field(field));
      }
      values[count++] = value;
      p = end;
      while (p < line.size() && is_separator(line[p])) ++p;
    }
    if (columns == 0) {
      if (count != kPsinsColumns && count != kColumnsWithoutTime) {
        throw_input_error(path, where,
                          std::to_string(count) + " fields: expected 7 (wm_x wm_y wm_z vm_x vm_y vm_z t) or 6 "
                                                  "(without t, with --rate-hz)");
      }
      if (count == kColumnsWithoutTime && !options.rate_hz) {
        throw_input_error(path, where, "6 fields (no time column): give the sample rate with --rate-hz");
      }
      columns = count;
    } else if (count != columns) {
      throw_input_error(path, where,
                        "expected " + std::to_string(columns) + " fields like the first data row, got " +
                            std::to_string(count));
    }
    converter.convert(values.data(), columns, where);
  }
  if (in.bad()) {
    throw_input_error(path, "line " + std::to_string(line_number + 1), "read error");
  }
  if (columns == 0) {
    throw_input_error(path, "", "no data rows (expected wm(3) vm(3) t per row)");
  }
  return converter.finish(columns);
}

std::size_t record_bytes(PsinsPrecision precision) {
  return kPsinsColumns * (precision == PsinsPrecision::float32 ? sizeof(float) : sizeof(double));
}

std::string precision_name(PsinsPrecision precision) {
  return precision == PsinsPrecision::float32 ? "float32 (PSINS binfile32, 28-byte records)"
                                              : "float64 (PSINS binfile, 56-byte records)";
}

/// Reads record `values` of the given precision; false at the end of the file.
bool read_record(std::ifstream& in, PsinsPrecision precision, std::array<double, kPsinsColumns>& values) {
  if (precision == PsinsPrecision::float32) {
    std::array<float, kPsinsColumns> single{};
    if (!in.read(reinterpret_cast<char*>(single.data()), static_cast<std::streamsize>(sizeof(single)))) return false;
    for (std::size_t c = 0; c < kPsinsColumns; ++c) values[c] = static_cast<double>(single[c]);
    return true;
  }
  return static_cast<bool>(in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(sizeof(values))));
}

/// Why the file does not read as records of `precision` (empty: it does), judged on its first
/// kNominalRows records.
std::string implausibility(const std::string& path, std::uintmax_t size, PsinsPrecision precision) {
  const std::size_t bytes = record_bytes(precision);
  if (size % bytes != 0) {
    return std::to_string(size) + " bytes is not a whole number of " + std::to_string(bytes) + "-byte records";
  }
  constexpr double kMaxIncrementAngle = units::kPi;  // [rad] half a turn in one sample
  constexpr double kMaxIncrementVelocity = 1e3;              // [m/s] in one sample
  std::ifstream in = open_input(path, true);
  std::array<double, kPsinsColumns> values{};
  std::vector<double> times;
  for (std::size_t k = 1; k <= kNominalRows && read_record(in, precision, values); ++k) {
    const std::string record = "record " + std::to_string(k);
    for (std::size_t c = 0; c < kPsinsColumns; ++c) {
      if (!std::isfinite(values[c])) return record + ": " + kColumnNames[c] + " is not a finite number";
      const double limit = c < 3 ? kMaxIncrementAngle : kMaxIncrementVelocity;
      if (c < 6 && std::abs(values[c]) > limit) {
        return record + ": " + kColumnNames[c] + " = " + number_text(values[c]) + " is not an increment of one sample";
      }
    }
    if (!times.empty() && !(values[6] > times.back())) {
      return record + ": time " + number_text(values[6]) + " s is not after the previous record's " +
             number_text(times.back()) + " s";
    }
    times.push_back(values[6]);
  }
  if (times.size() < 2) return "";  // a single record: nothing to judge
  std::vector<double> steps;
  for (std::size_t k = 1; k < times.size(); ++k) steps.push_back(times[k] - times[k - 1]);
  const double median = median_of(steps);
  if (!(median >= kMinPlausibleStep && median <= kMaxPlausibleStep)) {
    return "the median time step of the first records, " + number_text(median) + " s, is not an IMU sample interval";
  }
  for (std::size_t k = 0; k < steps.size(); ++k) {
    if (steps[k] < 0.5 * median || steps[k] > kMaxGapSteps * median) {
      return "record " + std::to_string(k + 2) + ": time step " + number_text(steps[k]) + " s against a median of " +
             number_text(median) + " s";
    }
  }
  return "";
}

PsinsImportSummary import_binary(const std::string& path, const PsinsImportOptions& options, std::ostream& out) {
  (void)open_input(path, true);  // names a missing file or a directory
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) {
    throw_input_error(path, "", "cannot read the file size (" + ec.message() + ")");
  }
  if (size == 0) {
    throw_input_error(path, "", "empty file: expected records of 7 float32 or float64 (wm vm t)");
  }
  const PsinsPrecision f32 = PsinsPrecision::float32;
  const PsinsPrecision f64 = PsinsPrecision::float64;
  const std::string why_not_32 = implausibility(path, size, f32);
  const std::string why_not_64 = implausibility(path, size, f64);
  PsinsPrecision precision = options.precision;
  std::string detection;
  if (precision == PsinsPrecision::automatic) {
    if (size % record_bytes(f32) != 0) {
      throw_input_error(path, "",
                        std::to_string(size) + " bytes is not a whole number of 28-byte records of 7 float32 nor of "
                                               "56-byte records of 7 float64 (wm vm t): a truncated file, or not a "
                                               "PSINS binfile?");
    }
    if (why_not_32.empty() == why_not_64.empty()) {
      if (why_not_32.empty()) {
        throw_input_error(path, "",
                          "the records read plausibly both as float32 and as float64: choose with --precision 32 "
                          "or --precision 64");
      }
      throw_input_error(path, "",
                        "neither reading gives PSINS [wm vm t] records: as " + precision_name(f64) + ": " + why_not_64 +
                            "; as " + precision_name(f32) + ": " + why_not_32);
    }
    precision = why_not_32.empty() ? f32 : f64;
    detection = "read as " + precision_name(precision) + " (detected; as " +
                precision_name(precision == f32 ? f64 : f32) + ": " + (precision == f32 ? why_not_64 : why_not_32) + ")";
  } else {
    detection = "read as " + precision_name(precision) + " (chosen)";
  }
  const PsinsPrecision other = precision == f32 ? f64 : f32;
  const std::string hint = (other == f32 ? why_not_32 : why_not_64).empty()
                               ? " (the file reads plausibly as " + precision_name(other) + ": try --precision " +
                                     (other == f32 ? "32" : "64") + ")"
                               : "";
  const std::size_t bytes = record_bytes(precision);
  if (size % bytes != 0) {
    throw_input_error(path, "",
                      std::to_string(size) + " bytes is not a whole number of " + std::to_string(bytes) +
                          "-byte records of 7 " + (precision == f32 ? "float32" : "float64") +
                          " (wm vm t): a truncated file, or not a PSINS binfile?" + hint);
  }
  try {
    std::ifstream in = open_input(path, true);
    RowConverter converter(path, options, precision, out);
    std::array<double, kPsinsColumns> values{};
    const std::uintmax_t records = size / bytes;
    for (std::uintmax_t k = 1; k <= records; ++k) {
      if (!read_record(in, precision, values)) {
        throw_input_error(path, "record " + std::to_string(k), "read error");
      }
      converter.convert(values.data(), kPsinsColumns, "record " + std::to_string(k));
    }
    PsinsImportSummary summary = converter.finish(kPsinsColumns);
    summary.detection = detection;
    return summary;
  } catch (const InputError& e) {
    if (hint.empty()) throw;
    throw InputError(e.what() + hint);
  }
}

}  // namespace

PsinsImportSummary import_psins(const std::string& path, const PsinsImportOptions& options, std::ostream& out) {
  return options.binary ? import_binary(path, options, out) : import_text(path, options, out);
}

}  // namespace sinscal::interop
