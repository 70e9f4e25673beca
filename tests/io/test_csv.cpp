#include <catch2/catch.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "../cli/run_command.hpp"
#include "sinscal/io/detail/csv_number.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/reference_csv.hpp"

using namespace sinscal;
using namespace sinscal::io;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kHeader = "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n";
// The first interval 0.02 - 0.01 of the decimal time stamps differs from 0.01 by an ulp of 0.02.
constexpr double kIntervalRelative = 1e-12;

std::size_t read_all(const std::string& path, TimeSeriesOptions options = {}) {
  ImuCsvReader reader(path, options);
  ImuSample s;
  std::size_t rows = 0;
  while (reader.next(s)) ++rows;
  return rows;
}

std::string imu_error(const TemporaryDirectory& dir, const std::string& content, TimeSeriesOptions options = {}) {
  const std::string path = dir.file("imu.csv");
  write_text_file(path, content);
  try {
    read_all(path, options);
  } catch (const InputError& e) {
    const std::string message = e.what();
    // Messages start with the file name; return the rest for compact expectations.
    REQUIRE(message.rfind(path + ": ", 0) == 0);
    return message.substr(path.size() + 2);
  }
  return "no error";
}
}  // namespace

TEST_CASE("IMU CSV round trip: shortest doubles, exact, deterministic", "[csv]") {
  const TemporaryDirectory dir;
  std::vector<ImuSample> samples;
  for (int k = 1; k <= 2000; ++k) {
    ImuSample s;
    s.t = k / 100.0;
    s.dtheta = Vector3(std::sin(k) * 1e-3, -1.0 / 3.0 * 1e-7, 5e-324);
    s.dv = Vector3(0.1, std::exp(-k) , -0.0);
    samples.push_back(s);
  }
  std::ostringstream first;
  std::ostringstream second;
  {
    ImuCsvWriter a(first);
    ImuCsvWriter b(second);
    for (const ImuSample& s : samples) {
      a.write(s);
      b.write(s);
    }
    a.flush();
    b.flush();
    CHECK(a.rows() == samples.size());
  }
  CHECK(first.str() == second.str());
  CHECK(first.str().rfind(kHeader + "0.01,", 0) == 0);
  write_text_file(dir.file("imu.csv"), first.str());
  ImuCsvReader reader(dir.file("imu.csv"));
  ImuSample s;
  std::size_t k = 0;
  bool exact = true;
  while (reader.next(s)) {
    exact = exact && s.t == samples[k].t && s.dtheta == samples[k].dtheta && s.dv == samples[k].dv;
    ++k;
  }
  CHECK(exact);
  CHECK(k == samples.size());
  CHECK(reader.line() == samples.size() + 1);
  CHECK(*reader.nominal_interval() == Approx(0.01).epsilon(kIntervalRelative));
  ImuSample bad;
  bad.dv.x() = std::numeric_limits<double>::quiet_NaN();
  std::ostringstream sink;
  ImuCsvWriter writer(sink);
  CHECK_THROWS_AS(writer.write(bad), std::invalid_argument);
}

TEST_CASE("IMU CSV accepts CRLF, a BOM, blanks and a last line without newline", "[csv]") {
  const TemporaryDirectory dir;
  CHECK(imu_error(dir, "\xEF\xBB\xBF" + std::string("t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\r\n") +
                           "0.01, 1e-6 ,0,0,0,0,9.8e-2\r\n0.02,1,2,3,4,5,6") == "no error");
  CHECK(imu_error(dir, kHeader) == "no error");  // header only: zero samples
}

TEST_CASE("IMU CSV rejections name the file, the line and what was expected", "[csv]") {
  const TemporaryDirectory dir;
  const std::string row1 = "0.01,0,0,0,0,0,0.098\n";
  CHECK(imu_error(dir, "") == "empty file: expected the header line \"t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\" or \"t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z,temp_c\"");
  CHECK(imu_error(dir, "t,wx,wy,wz,ax,ay,az\n" + row1) ==
        "line 1: expected the header line \"t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\" or \"t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z,temp_c\", got \"t,wx,wy,wz,ax,ay,az\"");
  CHECK(imu_error(dir, kHeader + row1 + "0.02,0,0,0,0,0\n") == "line 3: expected 7 comma-separated numbers, got 6 fields");
  CHECK(imu_error(dir, kHeader + row1 + "0.02,0,0,0,0,0,0,0\n") == "line 3: expected 7 comma-separated numbers, got 8 fields");
  CHECK(imu_error(dir, kHeader + "0.01,0,abc,0,0,0,0\n") == "line 2: column 3 (dtheta_y): expected a number, got \"abc\"");
  CHECK(imu_error(dir, kHeader + "0.01,0,1.5x,0,0,0,0\n") == "line 2: column 3 (dtheta_y): expected a number, got \"1.5x\"");
  CHECK(imu_error(dir, kHeader + "0.01,0,0,0,nan,0,0\n") == "line 2: column 5 (dv_x): expected a finite number, got \"nan\"");
  CHECK(imu_error(dir, kHeader + "0.01,0,0,0,0,0,-inf\n") == "line 2: column 7 (dv_z): expected a finite number, got \"-inf\"");
  CHECK(imu_error(dir, kHeader + "0.01,1e400,0,0,0,0,0\n") ==
        "line 2: column 2 (dtheta_x): expected a finite number within the range of a double, got \"1e400\"");
  // Underflows and overflows that a parser could round to 0 or infinity instead of rejecting.
  CHECK(imu_error(dir, kHeader + "0.01,0,-1e-400,0,0,0,0\n") ==
        "line 2: column 3 (dtheta_y): expected a finite number within the range of a double, got \"-1e-400\"");
  CHECK(imu_error(dir, kHeader + "0.01,0,0,0,0,2.4e-324,0\n") ==
        "line 2: column 6 (dv_y): expected a finite number within the range of a double, got \"2.4e-324\"");
  CHECK(imu_error(dir, kHeader + "0.01,0,0,0,0,0,1.7976931348623159e308\n") ==
        "line 2: column 7 (dv_z): expected a finite number within the range of a double, got \"1.7976931348623159e308\"");
  CHECK(imu_error(dir, kHeader + "0.01,+1,0,0,0,0,0\n") == "line 2: column 2 (dtheta_x): expected a number, got \"+1\"");
  CHECK(imu_error(dir, kHeader + "0.01,0,0,0,0,0,0\r \n") == "line 2: column 7 (dv_z): expected a number, got \"0\r \"");
  CHECK(imu_error(dir, kHeader + row1 + "0.01,0,0,0,0,0,0\n") ==
        "line 3: time 0.01 s is not after the previous row's 0.01 s (times must increase)");
  CHECK(imu_error(dir, kHeader + row1 + "0.005,0,0,0,0,0,0\n") ==
        "line 3: time 0.005 s is not after the previous row's 0.01 s (times must increase)");
  CHECK(imu_error(dir, kHeader + row1 + "0.02,0,0,0,0,0,0\n0.04,0,0,0,0,0,0\n") ==
        "line 4: time step 0.02 s (from 0.02 s to 0.04 s) is more than 1.5 times the nominal step 0.01 s: a gap of "
        "about 1 missing sample(s) (missing samples or a time jump?)");
  // A step under half the nominal: a time jump, named as such.
  CHECK(imu_error(dir, kHeader + row1 + "0.02,0,0,0,0,0,0\n0.024,0,0,0,0,0,0\n") ==
        "line 4: time step 0.004 s (from 0.02 s to 0.024 s) is less than 0.5 times the nominal step 0.01 s: a time "
        "jump (a clock reset or a duplicated sample?)");
  CHECK_THAT(imu_error(dir, kHeader + row1 + "0.02,0,0,0,0,0,0\n", TimeSeriesOptions{0.005, 0.01}),
             Catch::StartsWith("line 3: time step 0.01 s") && Catch::Contains("nominal step 0.005 s"));
  CHECK(imu_error(dir, kHeader + row1 + "0.04,0,0,0,0,0,0\n", TimeSeriesOptions{std::nullopt, std::numeric_limits<double>::infinity()}) ==
        "no error");
  CHECK(imu_error(dir, kHeader + row1 + "\n0.02,0,0,0,0,0,0\n") == "line 3: empty row: expected 7 comma-separated numbers");
  CHECK(imu_error(dir, kHeader + "0.01,0,0,\x01\x02,0,0,0\n") == "line 2: binary data (NUL or control bytes): expected a text CSV row");
  CHECK(imu_error(dir, std::string("\x7f" "ELF\x02\x01\x01\0\0\0", 10) + "\n") ==
        "line 1: binary data: expected a text CSV file with the header line \"t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\" or \"t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z,temp_c\"");
  CHECK(imu_error(dir, kHeader + row1 + std::string(3 << 20, '1') + "\n") ==
        "line 3: line longer than 1048576 bytes (binary data or a missing newline?)");
  // A 3 MB line even with newlines further on; and a long line that fits in the buffer.
  CHECK_THAT(imu_error(dir, kHeader + std::string((1 << 20) + 10, '2') + "\n" + row1), Catch::StartsWith("line 2: line longer than"));
}

namespace {
// A random number text: shortest round-trip forms, long mantissas (more digits than a double holds:
// the slow paths of a correctly rounding parser), subnormals, zeros and the short forms of the
// grammar, with blanks around.
std::string random_number_text(std::mt19937_64& random) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-320, 300);
  std::uniform_int_distribution<int> digits(1, 40);
  const double x = unit(random) * std::pow(10.0, exponent(random));
  char text[128];
  std::string number;
  switch (random() % 8) {
    case 0:
    case 1: {
      const std::to_chars_result r = std::to_chars(text, text + sizeof text, x);
      number.assign(text, r.ptr);
      break;
    }
    case 2:
      std::snprintf(text, sizeof text, "%.*e", digits(random), x);
      number = text;
      break;
    case 3: {
      // A long double between doubles: near-halfway cases.
      const long double y = static_cast<long double>(x) * (1.0L + 1e-17L * static_cast<long double>(unit(random)));
      std::snprintf(text, sizeof text, "%.*Le", digits(random), y);
      number = text;
      break;
    }
    case 4:
      std::snprintf(text, sizeof text, "%.*e", digits(random), unit(random) * 2.2250738585072014e-308);  // subnormal
      number = text;
      break;
    case 5: {
      const char* const forms[] = {"0", "-0", "0.000", ".5", "5.", "-.25e-3", "1E+05", "00012.5000", "1e0", "7e-0"};
      number = forms[random() % (sizeof forms / sizeof forms[0])];
      break;
    }
    case 6:
      std::snprintf(text, sizeof text, "%.*f", digits(random) % 20, unit(random) * 1e3);
      number = text;
      break;
    default:
      std::snprintf(text, sizeof text, "%.17g", x);
      number = text;
      break;
  }
  const char* const blanks[] = {"", "", "", " ", "\t", "  "};
  return blanks[random() % 6] + number + blanks[random() % 6];
}
}  // namespace

namespace {
// Empty if parse_csv_number gives std::from_chars's ec, end and bits on `text`, else the difference.
std::string conversion_mismatch(const std::string& text) {
  const char* const first = text.data();
  const char* const last = first + text.size();
  double want = 0.25;  // from_chars leaves the value alone on an error: start both the same
  double got = 0.25;
  const std::from_chars_result a = std::from_chars(first, last, want);
  const std::from_chars_result b = detail::parse_csv_number(first, last, got);
  if (a.ec == b.ec && a.ptr == b.ptr && std::memcmp(&want, &got, sizeof want) == 0) return "";
  return "\"" + text + "\": std ec " + std::to_string(static_cast<int>(a.ec)) + " end " + std::to_string(a.ptr - first) +
         ", parse_csv_number ec " + std::to_string(static_cast<int>(b.ec)) + " end " + std::to_string(b.ptr - first);
}
}  // namespace

TEST_CASE("IMU CSV: a host clock's jitter is accepted, gaps and time jumps are named", "[csv][clock]") {
  // imu_tk's xsens clock (docs/formats.md "Gaps and clock jitter"): steps of 0.01 s, 0.0099 s once a
  // second and 0.009 s every ten seconds; nothing is missing.
  const TemporaryDirectory dir;
  std::string text = kHeader;
  double t = 0.02984;
  constexpr int kRows = 2500;
  for (int k = 1; k <= kRows; ++k) {
    t += k % 1000 == 0 ? 0.009 : k % 100 == 0 ? 0.0099 : 0.01;
    text += std::to_string(t) + ",0,0,0,0,0,0\n";
  }
  write_text_file(dir.file("imu.csv"), text);
  CHECK(read_all(dir.file("imu.csv"), TimeSeriesOptions{0.01}) == static_cast<std::size_t>(kRows));
  CHECK(read_all(dir.file("imu.csv")) == static_cast<std::size_t>(kRows));
  // A step of 1.6 nominal (one sample lost, with jitter) is still a gap; the line is the row after it.
  const std::string row = "0.01,0,0,0,0,0,0\n";
  CHECK_THAT(imu_error(dir, kHeader + row + "0.02,0,0,0,0,0,0\n0.036,0,0,0,0,0,0\n", TimeSeriesOptions{0.01}),
             Catch::StartsWith("line 4: time step 0.016 s") && Catch::Contains("a gap of about 1 missing sample"));
  // 1.45 nominal is jitter at the default tolerance.
  CHECK(imu_error(dir, kHeader + row + "0.02,0,0,0,0,0,0\n0.0345,0,0,0,0,0,0\n", TimeSeriesOptions{0.01}) == "no error");
}

TEST_CASE("the CSV number conversion gives std::from_chars's verdict on edge texts and the fuzz seeds", "[csv][fuzz]") {
  // Where fast_float 3.9 and libstdc++ differ (out of range, underflow), zeros, non-finite and
  // malformed texts, and every prefix of each (a number cut at the end of the buffer).
  std::vector<std::string> texts = {"0", "-0", "0.0e5", "1e400", "-1e400", "1e-400", "4.9e-324", "2.4e-324",
                                    "1.7976931348623157e308", "1.7976931348623159e308", "2.2250738585072011e-308",
                                    "inf", "-infinity", "nan", "nan(123)", "+1", "-", ".5", "5.", "1e", "1e+", "0x1p3",
                                    "00012.50", "1,5", " 1", "5.024458147852169e-07", "-0.0980665"};
  const std::filesystem::path seeds = std::filesystem::path(SINSCAL_SOURCE_DIR) / "fuzz" / "corpus" / "decimal";
  for (const auto& entry : std::filesystem::directory_iterator(seeds)) {
    std::ifstream in(entry.path(), std::ios::binary);
    texts.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  REQUIRE(texts.size() > 40);
  std::size_t checked = 0;
  for (const std::string& text : texts) {
    for (std::size_t length = 0; length <= text.size(); ++length) {
      const std::string mismatch = conversion_mismatch(text.substr(0, length));
      INFO(mismatch);
      CHECK(mismatch.empty());
      ++checked;
    }
  }
  CHECK(checked > texts.size());
}

TEST_CASE("IMU CSV numbers are the doubles of std::from_chars, bit for bit, over several read blocks", "[csv]") {
  // The reader's conversion (detail::parse_csv_number, fast_float with std::from_chars behind it)
  // against libstdc++'s std::from_chars of each field: both round correctly, so every bit must agree.
  // 30000 rows of about 150 bytes span several 1 MiB read blocks; CRLF and LF line ends alternate.
  const TemporaryDirectory dir;
  std::mt19937_64 random(20261215);
  constexpr int kRows = 30000;
  std::string text = kHeader;
  std::vector<double> expected;
  expected.reserve(6 * kRows);
  for (int k = 1; k <= kRows; ++k) {
    text += std::to_string(k);
    for (int c = 0; c < 6; ++c) {
      std::string field;
      double value = 0.0;
      for (;;) {
        field = random_number_text(random);
        const std::size_t first = field.find_first_not_of(" \t");
        const std::size_t last = field.find_last_not_of(" \t") + 1;
        const std::from_chars_result r = std::from_chars(field.data() + first, field.data() + last, value);
        if (r.ec == std::errc() && r.ptr == field.data() + last && std::isfinite(value)) break;
      }
      text += "," + field;
      expected.push_back(value);
    }
    text += k % 2 == 0 ? "\r\n" : "\n";
  }
  REQUIRE(text.size() > (3u << 20));
  const std::string path = dir.file("imu.csv");
  write_text_file(path, text);
  ImuCsvReader reader(path, TimeSeriesOptions{std::nullopt, std::numeric_limits<double>::infinity()});
  ImuSample s;
  std::size_t rows = 0;
  std::size_t mismatches = 0;
  while (reader.next(s)) {
    const double got[6] = {s.dtheta.x(), s.dtheta.y(), s.dtheta.z(), s.dv.x(), s.dv.y(), s.dv.z()};
    mismatches += std::memcmp(got, expected.data() + 6 * rows, sizeof got) != 0 ? 1 : 0;
    mismatches += s.t != static_cast<double>(rows + 1) ? 1 : 0;
    ++rows;
  }
  CHECK(rows == static_cast<std::size_t>(kRows));
  CHECK(mismatches == 0);
  CHECK(reader.line() == static_cast<std::size_t>(kRows) + 1);
}

TEST_CASE("IMU CSV errors far into a large file name the exact line", "[csv]") {
  // 200000 rows (5.8 MB, several read blocks): one bad row, placed at the start of the file, across
  // the ends of read blocks and near the end; the message names its line, the rows before it read.
  const TemporaryDirectory dir;
  constexpr int kRows = 200000;
  std::vector<std::string> rows;
  rows.reserve(kRows);
  // Rows that straddle 1, 2, 3 and 4 MiB: the first read fills 2 MiB, later ones what is left after
  // the partial line moved to the front.
  std::size_t bytes = kHeader.size();
  std::vector<std::size_t> straddling;
  for (int k = 1; k <= kRows; ++k) {
    char text[96];
    std::snprintf(text, sizeof text, "%.2f,1.25e-07,-3.5e-08,%d,0.0980665,-1e-05,0.098\n", k / 100.0, k);
    rows.emplace_back(text);
    const std::size_t next = bytes + rows.back().size();
    if (next >> 20 != bytes >> 20 && straddling.size() < 4) straddling.push_back(rows.size() - 1);
    bytes = next;
  }
  REQUIRE(straddling.size() == 4);
  const std::string path = dir.file("imu.csv");
  const auto error_with_bad_row = [&](std::size_t index, const std::string& bad) {
    std::string text = kHeader;
    for (std::size_t i = 0; i < rows.size(); ++i) text += i == index ? bad : rows[i];
    write_text_file(path, text);
    try {
      read_all(path);
    } catch (const InputError& e) {
      return std::string(e.what()).substr(path.size() + 2);
    }
    return std::string("no error");
  };
  CHECK(error_with_bad_row(kRows, "") == "no error");
  for (const std::size_t index : {std::size_t{0}, straddling[0], straddling[1], straddling[1] + 1, straddling[3],
                                  std::size_t{kRows - 2}}) {
    const std::string line = "line " + std::to_string(index + 2) + ": ";
    CHECK(error_with_bad_row(index, "0,0,abc,0,0,0,0\n") == line + "column 3 (dtheta_y): expected a number, got \"abc\"");
    CHECK(error_with_bad_row(index, "0,0,0,0,0,0\n") == line + "expected 7 comma-separated numbers, got 6 fields");
  }
  const std::size_t late = kRows - 2;
  CHECK(error_with_bad_row(late, "1999.98,0,0,0,0,0,0\n") ==
        "line " + std::to_string(late + 2) + ": time 1999.98 s is not after the previous row's 1999.98 s (times must increase)");
}

TEST_CASE("IMU CSV with a temp_c column: increments unchanged, mean/min/max of the temperature", "[csv][temperature]") {
  const TemporaryDirectory dir;
  // A linear ramp T_k = 20 + 0.01 k degC, k = 1..N: mean 20 + 0.01 (N + 1) / 2, min T_1, max T_N.
  constexpr int kRows = 5001;
  std::string with_temperature = kHeader.substr(0, kHeader.size() - 1) + ",temp_c\n";
  std::string without = kHeader;
  for (int k = 1; k <= kRows; ++k) {
    std::ostringstream row;
    row.precision(17);
    row << k / 100.0 << "," << 1e-6 * k << ",0,0,0,0," << 0.098 + 1e-9 * k;
    without += row.str() + "\n";
    row << "," << 20.0 + 0.01 * k;
    with_temperature += row.str() + "\n";
  }
  write_text_file(dir.file("with.csv"), with_temperature);
  write_text_file(dir.file("without.csv"), without);
  ImuCsvReader a(dir.file("with.csv"));
  ImuCsvReader b(dir.file("without.csv"));
  CHECK(a.has_temperature());
  CHECK_FALSE(b.has_temperature());
  ImuSample sa;
  ImuSample sb;
  bool same = true;
  while (a.next(sa)) {
    REQUIRE(b.next(sb));
    same = same && sa.t == sb.t && sa.dtheta == sb.dtheta && sa.dv == sb.dv;
  }
  CHECK_FALSE(b.next(sb));
  CHECK(same);
  const TemperatureStats stats = a.temperature();
  // The decimal temperatures carry round-off of ~1e-15 degC each; the Kahan sum keeps the mean to that.
  constexpr double kTemperatureRoundOff = 1e-12;  // [degC]
  CHECK(stats.samples == static_cast<std::size_t>(kRows));
  CHECK(std::abs(stats.mean - (20.0 + 0.01 * (kRows + 1) / 2.0)) < kTemperatureRoundOff);
  CHECK(std::abs(stats.min - 20.01) < kTemperatureRoundOff);
  CHECK(std::abs(stats.max - (20.0 + 0.01 * kRows)) < kTemperatureRoundOff);
  CHECK(b.temperature().samples == 0);

  // Rejections of the temperature column.
  const std::string header = kHeader.substr(0, kHeader.size() - 1) + ",temp_c\n";
  const std::string row1 = "0.01,0,0,0,0,0,0.098,21.5\n";
  CHECK(imu_error(dir, header + row1 + "0.02,0,0,0,0,0,0.098\n") == "line 3: expected 8 comma-separated numbers, got 7 fields");
  CHECK(imu_error(dir, header + row1 + "0.02,0,0,0,0,0,0.098,hot\n") ==
        "line 3: column 8 (temp_c): expected a number, got \"hot\"");
  CHECK(imu_error(dir, header + row1 + "0.02,0,0,0,0,0,0.098,nan\n") ==
        "line 3: column 8 (temp_c): expected a finite number, got \"nan\"");
  CHECK(imu_error(dir, header + row1 + "0.02,0,0,0,0,0,0.098,295.15\n") ==
        "line 3: column 8 (temp_c): expected a temperature in degC within [-273.15, 200], got 295.15 (kelvin or fahrenheit?)");
  CHECK_THAT(imu_error(dir, kHeader.substr(0, kHeader.size() - 1) + ",temperature\n" + row1),
             Catch::StartsWith("line 1: expected the header line") && Catch::Contains(",temp_c\", got \"t,dtheta_x,"));
}

TEST_CASE("CSV files that are not files", "[csv]") {
  const TemporaryDirectory dir;
  CHECK_THROWS_WITH(ImuCsvReader(dir.path().string()), Catch::EndsWith("expected a CSV file, got a directory"));
  CHECK_THROWS_WITH(ImuCsvReader(dir.file("missing.csv")), Catch::Contains("missing.csv: cannot open file for reading"));
}

TEST_CASE("reference CSV: round trip and checks", "[csv]") {
  const TemporaryDirectory dir;
  std::ostringstream text;
  {
    ReferenceCsvWriter writer(text);
    for (int k = 0; k <= 100; ++k) {
      ReferenceSample s;
      s.t = k / 10.0;
      s.q_n_b = Quaternion(Eigen::AngleAxisd(0.01 * k, Vector3(1, 2, 3).normalized()));
      writer.write(s);
    }
    writer.flush();
  }
  write_text_file(dir.file("reference.csv"), text.str());
  ReferenceCsvReader reader(dir.file("reference.csv"));
  ReferenceSample s;
  int k = 0;
  while (reader.next(s)) {
    CHECK(s.t == k / 10.0);
    ++k;
  }
  CHECK(k == 101);
  const auto reference_error = [&](const std::string& content) {
    write_text_file(dir.file("r.csv"), content);
    try {
      ReferenceCsvReader r(dir.file("r.csv"));
      while (r.next(s)) {
      }
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(reference_error("t,qw,qx,qy,qz\n0,1,0,0,0\n0.1,1,0.1,0,0\n"),
             Catch::EndsWith("r.csv: line 3: expected a unit quaternion (|q| = 1 within 1e-06), got |q| = 1.00498756211"));
  CHECK_THAT(reference_error("t,qw,qx,qy\n"), Catch::Contains("line 1: expected the header line \"t,qw,qx,qy,qz\""));
  CHECK_THAT(reference_error("t,qw,qx,qy,qz\n0,1,0,0\n"), Catch::Contains("line 2: expected 5 comma-separated numbers, got 4 fields"));
  CHECK(reference_error("t,qw,qx,qy,qz\n0,0.7071068,0.7071068,0,0\n") == "no error");  // 7 digits typed
}

TEST_CASE("gimbal reference: an angle beyond kMaxGimbalAngleRad is rejected naming its column (found by fuzzing)", "[csv][gimbal]") {
  // 1e200 rad used to give a NaN attitude (the reader's invariant in fuzz/fuzz_readers.hpp).
  const TemporaryDirectory dir;
  const std::string path = dir.file("reference.csv");
  auto error = [&](const std::string& content) {
    write_text_file(path, content);
    try {
      GimbalReferenceCsvReader reader(path, {}, TurntableGeometry{});
      ReferenceSample s;
      while (reader.next(s)) REQUIRE(s.q_n_b.coeffs().allFinite());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error("t,outer,middle,inner\n0.01,0,0,1e200\n") ==
        path + ": line 2: column 4 (inner): expected a gimbal angle within +-1000000 rad, got 1e+200");
  CHECK(error("t,outer_deg,middle_deg,inner_deg\n0.01,0,6e7,0\n") ==
        path + ": line 2: column 3 (middle_deg): expected a gimbal angle within +-57295779.5131 deg, got 60000000");
  // A multi-turn axis far round (1e5 rad, ~16,000 turns) is a valid angle.
  CHECK(error("t,outer,middle,inner\n0.01,100000,0,0\n0.02,100000.001,0,0\n").empty());
}
