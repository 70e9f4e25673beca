#include "sinscal/interop/logger_import.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "sinscal/io/detail/csv_number.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::interop {

namespace {

using sinscal::units::kDeg;

// docs/formats.md "Gaps and clock jitter": the reader's tolerance.
constexpr double kGapTolerance = io::TimeSeriesOptions{}.gap_tolerance;
// The nominal step from the median of this many first steps when no rate is given.
constexpr std::size_t kNominalSteps = 1000;
// A longer line is not one of these files' rows.
constexpr std::size_t kMaxLineLength = 1 << 16;

std::string number_text(double x) { return io::format_significant(x, 10); }
std::string line_text(std::size_t line) { return "line " + std::to_string(line); }

// The lines of a text file, numbered from 1; InputError if it cannot be read.
class TextLines {
 public:
  explicit TextLines(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw io::InputError(path + ": cannot open the file for reading");
  }
  bool next(std::string& line) {
    if (!std::getline(in_, line)) {
      if (in_.bad()) throw io::InputError(path_ + ": " + line_text(number_ + 1) + ": read error");
      return false;
    }
    ++number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (number_ == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (line.size() > kMaxLineLength) fail("a line of " + std::to_string(line.size()) + " bytes: expected a text row");
    if (line.find('\0') != std::string::npos) fail("binary data (NUL bytes): expected a text file");
    return true;
  }
  std::size_t number() const { return number_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what) const { io::throw_input_error(path_, line_text(number_), what); }

 private:
  std::string path_;
  std::ifstream in_;
  std::size_t number_ = 0;
};

bool blank(const std::string& line) {
  return std::all_of(line.begin(), line.end(), [](char c) { return c == ' ' || c == '\t'; });
}

// The fields of a line split at any of `separators` (runs of blanks count once).
std::vector<std::string> fields_of(const std::string& line, const std::string& separators, bool merge) {
  std::vector<std::string> out;
  std::string field;
  bool have = false;
  for (char c : line) {
    if (separators.find(c) != std::string::npos) {
      if (have || !merge) out.push_back(field);
      field.clear();
      have = false;
    } else {
      field += c;
      have = true;
    }
  }
  if (have || !merge) out.push_back(field);
  return out;
}

std::string trimmed(const std::string& s) {
  const std::size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

// A finite number, else the line's error naming the column.
double number_field(const TextLines& lines, const std::string& text, std::size_t column, const std::string& name) {
  const std::string t = trimmed(text);
  double value = 0.0;
  const auto result = io::detail::parse_csv_number(t.data(), t.data() + t.size(), value);
  if (t.empty() || result.ec != std::errc() || result.ptr != t.data() + t.size() || !std::isfinite(value)) {
    lines.fail("column " + std::to_string(column + 1) + " (" + name + "): expected a finite number, got \"" + t + "\"");
  }
  return value;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// One row of a logger file: its time, six raw values and the line it came from.
struct RawRow {
  double t = 0.0;
  Vector3 gyro = Vector3::Zero();
  Vector3 accel = Vector3::Zero();
  std::size_t line = 0;
};

// The nominal interval of rows (the rate's, else the median of the first steps) and the time checks:
// increasing, no gap and no time jump (docs/formats.md "Gaps and clock jitter").
double checked_nominal(const std::vector<RawRow>& rows, std::optional<double> rate_hz, bool allow_gaps,
                       const std::string& path, LoggerImportSummary& summary, const std::string& unit = "line") {
  const auto line_text = [&unit](std::size_t line) { return unit + " " + std::to_string(line); };
  for (std::size_t k = 1; k < rows.size(); ++k) {
    if (!(rows[k].t > rows[k - 1].t)) {
      io::throw_input_error(path, line_text(rows[k].line),
                            "time " + number_text(rows[k].t) + " s is not after the previous row's " +
                                number_text(rows[k - 1].t) + " s (times must increase)");
    }
  }
  double nominal = 0.0;
  if (rate_hz) {
    nominal = 1.0 / *rate_hz;
  } else if (rows.size() >= 2) {
    std::vector<double> steps;
    for (std::size_t k = 1; k < rows.size() && k <= kNominalSteps; ++k) steps.push_back(rows[k].t - rows[k - 1].t);
    nominal = median_of(steps);
  }
  summary.nominal_interval = nominal;
  summary.shortest_step = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const double step = rows[k].t - rows[k - 1].t;
    summary.shortest_step = std::min(summary.shortest_step, step);
    summary.longest_step = std::max(summary.longest_step, step);
    if (std::abs(step - nominal) > kJitterReported * nominal) ++summary.jitter_steps;
    if (const std::optional<std::string> problem = io::time_step_problem(rows[k - 1].t, rows[k].t, nominal, kGapTolerance)) {
      if (!allow_gaps || step < nominal) io::throw_input_error(path, line_text(rows[k].line), *problem);
      ++summary.gaps;
    }
  }
  if (rows.size() < 2) summary.shortest_step = 0.0;
  return nominal;
}

// Writes the rows as imu.csv: increments (the rate times each row's own interval, the first row
// the nominal one) or, with `as_counts`, the raw values unchanged.
void write_rows(const std::vector<RawRow>& rows, double nominal, const CountConversion* counts, std::ostream& out,
                LoggerImportSummary& summary) {
  io::ImuCsvWriter writer(out);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const RawRow& r = rows[k];
    ImuSample s;
    s.t = r.t;
    if (counts == nullptr) {
      s.dtheta = r.gyro;
      s.dv = r.accel;
    } else {
      const double dt = k == 0 ? nominal : r.t - rows[k - 1].t;
      s.dtheta = (r.gyro - counts->gyro_zero) * (counts->gyro_weight * dt);
      s.dv = (r.accel - counts->accel_zero) * (counts->accel_weight * dt);
    }
    writer.write(s);
  }
  writer.flush();
  summary.rows = rows.size();
  if (!rows.empty()) {
    summary.t_first = rows.front().t;
    summary.t_last = rows.back().t;
  }
}

// The `t x y z` rows of one imu_tk file (blank lines and lines starting with # or % skipped).
std::vector<RawRow> imu_tk_rows(const std::string& path, bool gyro) {
  TextLines lines(path);
  std::vector<RawRow> rows;
  std::string line;
  static const char* const kNames[] = {"t", "x", "y", "z"};
  while (lines.next(line)) {
    const std::string t = trimmed(line);
    if (t.empty() || t[0] == '#' || t[0] == '%') continue;
    const std::vector<std::string> f = fields_of(t, " \t", true);
    if (f.size() != 4) {
      lines.fail(std::to_string(f.size()) + " fields: expected 4 (t x y z, separated by spaces: imu_tk's layout)");
    }
    RawRow r;
    r.line = lines.number();
    r.t = number_field(lines, f[0], 0, kNames[0]);
    Vector3 v;
    for (int i = 0; i < 3; ++i) v(i) = number_field(lines, f[static_cast<std::size_t>(i) + 1], static_cast<std::size_t>(i) + 1, kNames[i + 1]);
    (gyro ? r.gyro : r.accel) = v;
    rows.push_back(r);
  }
  if (rows.empty()) throw io::InputError(path + ": no data rows: expected rows of t x y z");
  return rows;
}

}  // namespace

LoggerImportSummary import_imu_tk(const std::string& acc_path, const std::string& gyro_path,
                                  const ImuTkImportOptions& options, std::ostream& out) {
  if (!options.keep_counts && (!(options.counts.gyro_weight > 0.0) || !(options.counts.accel_weight > 0.0))) {
    throw std::invalid_argument(
        "the counts' weights are needed to convert them (--count-weight gyro=W,accelerometer=W, e.g. imu_tk's demo "
        "start gyro=1.598e-4 rad/s); or keep the counts (--keep-counts, with a manifest that carries the weights)");
  }
  std::vector<RawRow> rows = imu_tk_rows(gyro_path, true);
  const std::vector<RawRow> acc = imu_tk_rows(acc_path, false);
  if (acc.size() != rows.size()) {
    throw io::InputError(acc_path + ": " + std::to_string(acc.size()) + " rows against " + std::to_string(rows.size()) +
                         " in " + gyro_path + ": expected the accelerometer and the gyro sampled together (one row each)");
  }
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (acc[k].t != rows[k].t) {
      io::throw_input_error(acc_path, line_text(acc[k].line),
                            "time " + number_text(acc[k].t) + " s against " + number_text(rows[k].t) + " s at " +
                                gyro_path + " " + line_text(rows[k].line) +
                                ": expected the same time stamps in both files (imu_tk's pair)");
    }
    rows[k].accel = acc[k].accel;
  }
  LoggerImportSummary summary;
  const double nominal = checked_nominal(rows, options.rate_hz, options.allow_gaps, gyro_path, summary);
  write_rows(rows, nominal, options.keep_counts ? nullptr : &options.counts, out, summary);
  return summary;
}

LoggerImportSummary import_imucal(const std::string& path, const ImucalImportOptions& options, std::ostream& out) {
  if (!(options.rate_hz > 0.0)) throw std::invalid_argument("imucal's CSV has a sample index, no time: expected --rate-hz");
  TextLines lines(path);
  std::string line;
  if (!lines.next(line)) throw io::InputError(path + ": empty file: expected imucal's CSV with a header line");
  const std::vector<std::string> header = fields_of(line, ",", false);
  std::map<std::string, std::size_t> column;
  for (std::size_t c = 0; c < header.size(); ++c) column.emplace(trimmed(header[c]), c);
  const std::string index_name = column.count("n_samples") ? "n_samples" : "samples";
  const std::vector<std::string> needed = {index_name, "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"};
  std::vector<std::size_t> at;
  for (const std::string& name : needed) {
    const auto it = column.find(name);
    if (it == column.end()) {
      lines.fail("no column \"" + name + "\": expected imucal's header with n_samples, acc_x, acc_y, acc_z [m/s^2] "
                 "and gyr_x, gyr_y, gyr_z [deg/s]");
    }
    at.push_back(it->second);
  }
  const double dt = 1.0 / options.rate_hz;
  std::vector<RawRow> rows;
  std::optional<double> previous_index;
  LoggerImportSummary summary;
  while (lines.next(line)) {
    if (blank(line)) continue;
    const std::vector<std::string> f = fields_of(line, ",", false);
    if (f.size() != header.size()) {
      lines.fail(std::to_string(f.size()) + " fields: expected " + std::to_string(header.size()) + " as in the header");
    }
    double v[7];
    for (std::size_t i = 0; i < 7; ++i) v[i] = number_field(lines, f[at[i]], at[i], needed[i]);
    if (v[0] != std::floor(v[0]) || v[0] < 0.0) {
      lines.fail("column " + std::to_string(at[0] + 1) + " (" + index_name + "): expected a sample index (a whole "
                 "number), got " + number_text(v[0]));
    }
    RawRow r;
    r.line = lines.number();
    r.t = v[0] * dt;
    // deg/s and m/s^2 as rates: the increments over the index step (a gap: over the whole gap).
    const double steps = previous_index ? v[0] - *previous_index : 1.0;
    if (previous_index && !(steps > 0.0)) {
      lines.fail("sample index " + number_text(v[0]) + " is not after the previous row's " + number_text(*previous_index) +
                 " (the index must increase)");
    }
    if (steps > 1.0) {
      if (!options.allow_gaps) {
        lines.fail("sample index " + number_text(v[0]) + " after " + number_text(*previous_index) + ": " +
                   number_text(steps - 1.0) + " missing sample(s) (a gap; --allow-gaps keeps it)");
      }
      ++summary.gaps;
    }
    previous_index = v[0];
    r.gyro = Vector3(v[1], v[2], v[3]) * (kDeg * steps * dt);
    r.accel = Vector3(v[4], v[5], v[6]) * (steps * dt);
    rows.push_back(r);
  }
  if (rows.empty()) throw io::InputError(path + ": no data rows after the header");
  summary.nominal_interval = dt;
  summary.shortest_step = rows.size() >= 2 ? std::numeric_limits<double>::infinity() : 0.0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    summary.shortest_step = std::min(summary.shortest_step, rows[k].t - rows[k - 1].t);
    summary.longest_step = std::max(summary.longest_step, rows[k].t - rows[k - 1].t);
  }
  write_rows(rows, dt, nullptr, out, summary);
  return summary;
}

LoggerImportSummary import_psins_imu_file(const std::string& path, std::ostream& out, PsinsImuHeader& header) {
  TextLines lines(path);
  std::string line;
  if (!lines.next(line) || line.find("PSINS") == std::string::npos || line.find("SIMU") == std::string::npos) {
    lines.fail("expected PSINS's SIMU file header (a first line with \"PSINS\" and \"SIMU\", imufile.m)");
  }
  // The three header rows, then the counts.
  std::vector<std::vector<double>> head;
  std::vector<RawRow> rows;
  std::size_t columns = 0;
  double dither_us = 0.0;
  while (lines.next(line)) {
    const std::string t = trimmed(line);
    if (t.empty() || t[0] == '%') continue;
    const std::vector<std::string> f = fields_of(t, " \t,", true);
    if (head.size() < 3) {
      if (f.size() != 6 && f.size() != 7) {
        lines.fail(std::to_string(f.size()) + " fields: expected header row " + std::to_string(head.size() + 1) +
                   " of 6 numbers (imufile.m)");
      }
      std::vector<double> values;
      for (std::size_t c = 0; c < 6; ++c) values.push_back(number_field(lines, f[c], c, "header"));
      head.push_back(values);
      if (head.size() == 2) {
        header.latitude_deg = values[0];
        header.longitude_deg = values[1];
        header.height_m = values[2];
        header.t0 = values[3];
        header.interval = values[4] * 1e-3;
        header.gravity = values[5];
        if (!(header.interval > 0.0) || !(header.gravity > 9.0 && header.gravity < 10.5)) {
          lines.fail("expected [latitude, longitude, height, t0, interval (ms) > 0, g (m/s^2)], got interval " +
                     number_text(values[4]) + " ms, g " + number_text(values[5]));
        }
      }
      if (head.size() == 3) {
        for (int i = 0; i < 3; ++i) {
          header.gyro_weight(i) = values[static_cast<std::size_t>(i)] * units::kArcsec;
          header.accel_weight(i) = values[static_cast<std::size_t>(i) + 3] * 1e-6 * header.gravity;  // ug*s
        }
        if (!(header.gyro_weight.minCoeff() > 0.0) || !(header.accel_weight.minCoeff() > 0.0)) {
          lines.fail("expected positive scale factors gf (arcsec) and af (ug*s)");
        }
      }
      continue;
    }
    if (columns == 0) columns = f.size();
    if (f.size() != columns || (columns != 6 && columns != 7)) {
      lines.fail(std::to_string(f.size()) + " fields: expected " + (columns == 6 || columns == 7 ? std::to_string(columns) : "6 or 7") +
                 " pulse counts (gx gy gz ax ay az [dt])");
    }
    RawRow r;
    r.line = lines.number();
    double v[7] = {0, 0, 0, 0, 0, 0, 0};
    for (std::size_t c = 0; c < columns; ++c) v[c] = number_field(lines, f[c], c, c < 3 ? "gyro count" : c < 6 ? "accelerometer count" : "dt");
    dither_us += v[6];
    // imufile.m: t = t0 + k ts (+ cumsum(dt) 1e-6).
    r.t = header.t0 + static_cast<double>(rows.size() + 1) * header.interval + dither_us * 1e-6;
    r.gyro = Vector3(v[0], v[1], v[2]).cwiseProduct(header.gyro_weight);
    r.accel = Vector3(v[3], v[4], v[5]).cwiseProduct(header.accel_weight);
    rows.push_back(r);
  }
  if (head.size() < 3) throw io::InputError(path + ": the header ends early: expected three header rows (imufile.m)");
  if (rows.empty()) throw io::InputError(path + ": no data rows after the header");
  LoggerImportSummary summary;
  checked_nominal(rows, 1.0 / header.interval, false, path, summary);
  write_rows(rows, header.interval, nullptr, out, summary);
  return summary;
}

}  // namespace sinscal::interop

// ---- ROS 1 bags ----

namespace sinscal::interop {

namespace {

constexpr char kBagMagic[] = "#ROSBAG V2.0\n";
constexpr unsigned char kOpMessageData = 0x02;
constexpr unsigned char kOpChunk = 0x05;
constexpr unsigned char kOpConnection = 0x07;
// A record header or data larger than this is a broken length field, not a bag [bytes].
constexpr std::uint64_t kMaxRecordBytes = std::uint64_t{1} << 32;

std::uint32_t le32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 | static_cast<std::uint32_t>(p[2]) << 16 |
         static_cast<std::uint32_t>(p[3]) << 24;
}

double le64_double(const unsigned char* p) {
  std::uint64_t bits = 0;
  for (int i = 7; i >= 0; --i) bits = bits << 8 | p[i];
  double value = 0.0;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

// The name=value fields of a record header.
struct BagHeader {
  std::map<std::string, std::string> fields;
  bool has(const std::string& name) const { return fields.count(name) > 0; }
};

class BagReader {
 public:
  BagReader(std::string path, const RosbagImportOptions& options) : path_(std::move(path)), options_(options) {}

  void read(std::vector<RawRow>& rows) {
    std::ifstream in(path_, std::ios::binary);
    if (!in) throw io::InputError(path_ + ": cannot open the file for reading");
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw io::InputError(path_ + ": read error");
    const std::size_t magic = sizeof kBagMagic - 1;
    if (bytes.compare(0, magic, kBagMagic) != 0) {
      throw io::InputError(path_ + ": not a ROS 1 bag of format 2.0 (expected the first line \"#ROSBAG V2.0\"; a ROS 2 "
                           "bag is a folder with an SQLite or MCAP file)");
    }
    records(reinterpret_cast<const unsigned char*>(bytes.data()), magic, bytes.size(), 0, rows);
    if (!topic_found_) {
      std::string topics;
      for (const auto& [id, topic] : topics_) topics += (topics.empty() ? "" : ", ") + topic;
      throw io::InputError(path_ + ": no connection on topic \"" + options_.topic + "\" (the bag's topics: " +
                           (topics.empty() ? std::string("none") : topics) + ")");
    }
    if (rows.empty()) throw io::InputError(path_ + ": no message on topic \"" + options_.topic + "\"");
  }

 private:
  [[noreturn]] void fail(std::size_t offset, const std::string& what) const {
    io::throw_input_error(path_, "record at byte " + std::to_string(offset), what);
  }

  // The records of data[begin, end); `base` is the offset of data[0] in the file (for messages).
  void records(const unsigned char* data, std::size_t begin, std::size_t end, std::size_t base, std::vector<RawRow>& rows) {
    std::size_t p = begin;
    while (p < end) {
      const std::size_t record = base + p;
      if (end - p < 4) fail(record, "truncated record: expected a 4-byte header length");
      const std::uint32_t header_length = le32(data + p);
      if (header_length > end - p - 4) fail(record, "header length " + std::to_string(header_length) + " beyond the end of the data");
      const BagHeader header = parse_header(data + p + 4, header_length, record);
      p += 4 + header_length;
      if (end - p < 4) fail(record, "truncated record: expected a 4-byte data length");
      const std::uint32_t data_length = le32(data + p);
      if (data_length > end - p - 4 || data_length >= kMaxRecordBytes) {
        fail(record, "data length " + std::to_string(data_length) + " beyond the end of the data");
      }
      const unsigned char* payload = data + p + 4;
      p += 4 + data_length;
      const auto op = header.fields.find("op");
      if (op == header.fields.end() || op->second.size() != 1) fail(record, "no one-byte \"op\" field in the record header");
      const auto code = static_cast<unsigned char>(op->second[0]);
      if (code == kOpChunk) {
        const std::string compression = field(header, "compression", record);
        if (compression != "none") {
          fail(record, "a chunk compressed with " + compression +
                           ": expected an uncompressed bag (`rosbag decompress BAG` writes one)");
        }
        records(payload, 0, data_length, record + 4 + header_length + 4, rows);
      } else if (code == kOpConnection) {
        connection(header, payload, data_length, record);
      } else if (code == kOpMessageData) {
        message(header, payload, data_length, record, rows);
      }
      // Bag header (0x03), index data (0x04), chunk info (0x06): not needed to read the messages.
    }
  }

  BagHeader parse_header(const unsigned char* data, std::size_t length, std::size_t record) const {
    BagHeader h;
    std::size_t p = 0;
    while (p < length) {
      if (length - p < 4) fail(record, "truncated header field");
      const std::uint32_t n = le32(data + p);
      if (n > length - p - 4) fail(record, "header field length " + std::to_string(n) + " beyond the header");
      const std::string text(reinterpret_cast<const char*>(data + p + 4), n);
      const std::size_t eq = text.find('=');
      if (eq == std::string::npos) fail(record, "header field without '=': expected name=value");
      h.fields[text.substr(0, eq)] = text.substr(eq + 1);
      p += 4 + n;
    }
    return h;
  }

  std::string field(const BagHeader& h, const std::string& name, std::size_t record) const {
    const auto it = h.fields.find(name);
    if (it == h.fields.end()) fail(record, "no \"" + name + "\" field in the record header");
    return it->second;
  }

  std::uint32_t u32_field(const BagHeader& h, const std::string& name, std::size_t record) const {
    const std::string v = field(h, name, record);
    if (v.size() != 4) fail(record, "field \"" + name + "\" of " + std::to_string(v.size()) + " bytes: expected 4");
    return le32(reinterpret_cast<const unsigned char*>(v.data()));
  }

  void connection(const BagHeader& header, const unsigned char* data, std::size_t length, std::size_t record) {
    const std::uint32_t id = u32_field(header, "conn", record);
    const std::string topic = field(header, "topic", record);
    topics_[id] = topic;
    if (topic != options_.topic) return;
    const BagHeader details = parse_header(data, length, record);
    const std::string type = field(details, "type", record);
    if (type != "sensor_msgs/Imu") {
      fail(record, "topic \"" + topic + "\" carries " + type + ": expected sensor_msgs/Imu");
    }
    topic_found_ = true;
    connections_.insert(id);
  }

  void message(const BagHeader& header, const unsigned char* data, std::size_t length, std::size_t record,
               std::vector<RawRow>& rows) {
    const std::uint32_t id = u32_field(header, "conn", record);
    if (connections_.count(id) == 0) return;
    // Header: seq, stamp.sec, stamp.nsec, frame_id (uint32 length + bytes).
    if (length < 16) fail(record, "a sensor_msgs/Imu message of " + std::to_string(length) + " bytes: too short");
    const std::uint32_t sec = le32(data + 4);
    const std::uint32_t nsec = le32(data + 8);
    const std::uint32_t frame_length = le32(data + 12);
    constexpr std::size_t kDoubles = 4 + 9 + 3 + 9 + 3 + 9;
    const std::size_t expected = 16 + static_cast<std::size_t>(frame_length) + 8 * kDoubles;
    if (frame_length > length || length != expected) {
      fail(record, "a sensor_msgs/Imu message of " + std::to_string(length) + " bytes: expected " +
                       std::to_string(expected) + " (header, orientation, rates, accelerations, covariances)");
    }
    if (nsec >= 1000000000u) fail(record, "header stamp nsec " + std::to_string(nsec) + ": expected below 1e9");
    const unsigned char* p = data + 16 + frame_length;
    const unsigned char* omega = p + 8 * (4 + 9);
    const unsigned char* accel = omega + 8 * (3 + 9);
    RawRow r;
    r.line = rows.size() + 1;  // the message's number on the topic
    r.t = static_cast<double>(sec) + 1e-9 * static_cast<double>(nsec);
    for (int i = 0; i < 3; ++i) {
      r.gyro(i) = le64_double(omega + 8 * i);
      r.accel(i) = le64_double(accel + 8 * i);
    }
    if (!r.gyro.allFinite() || !r.accel.allFinite()) {
      fail(record, "message " + std::to_string(r.line) + " on \"" + options_.topic + "\": expected finite rates and accelerations");
    }
    rows.push_back(r);
  }

  std::string path_;
  const RosbagImportOptions& options_;
  std::map<std::uint32_t, std::string> topics_;
  std::set<std::uint32_t> connections_;
  bool topic_found_ = false;
};

}  // namespace

LoggerImportSummary import_rosbag(const std::string& path, const RosbagImportOptions& options, std::ostream& out) {
  if (options.topic.empty()) throw std::invalid_argument("rosbag: expected --topic (the sensor_msgs/Imu topic)");
  std::vector<RawRow> rows;
  BagReader(path, options).read(rows);
  LoggerImportSummary summary;
  // The time checks name message N of the topic (its header stamp).
  const double nominal =
      checked_nominal(rows, options.rate_hz, options.allow_gaps, path, summary, "topic " + options.topic + " message");
  CountConversion rates;  // rad/s and m/s^2 as they are
  rates.gyro_weight = 1.0;
  rates.accel_weight = 1.0;
  write_rows(rows, nominal, &rates, out, summary);
  return summary;
}

}  // namespace sinscal::interop
