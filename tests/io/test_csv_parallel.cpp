// The parallel part of the CSV readers (io/src/csv_blocks.hpp) against the serial reader: the same
// values bit for bit, the same rows, and for every defect the same message with the same line
// number, whatever the number of threads and wherever the block boundaries fall. Small blocks
// (parallel_block_bytes of tens to thousands of bytes) put many boundaries into small files.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "../cli/run_command.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/reference_csv.hpp"

using namespace sinscal;
using namespace sinscal::io;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {

const std::string kHeader = "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n";

std::string shortest(double x) {
  char text[64];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, x);
  return std::string(text, r.ptr);
}

// Rows at 100 Hz with numbers of varied length (1 to 17 significant digits, signs, exponents).
std::string imu_rows(std::size_t rows, std::uint32_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> digits(1, 17);
  std::string text;
  for (std::size_t k = 1; k <= rows; ++k) {
    text += shortest(static_cast<double>(k) / 100.0);
    for (int c = 0; c < 6; ++c) {
      char field[64];
      const double x = unit(random) * (c < 3 ? 1e-5 : 0.1);
      const std::to_chars_result r =
          std::to_chars(field, field + sizeof field, x, std::chars_format::general, digits(random));
      text += ',';
      text.append(field, r.ptr);
    }
    text += '\n';
  }
  return text;
}

struct ReadOutcome {
  std::vector<std::uint64_t> bits;  // every value of every row read, as bits
  std::size_t rows = 0;
  std::string error;  // the InputError's message, empty if the whole file was read
};

ReadOutcome read_imu(const std::string& path, CsvReadOptions options) {
  ReadOutcome outcome;
  try {
    ImuCsvReader reader(path, {}, options);
    ImuSample s;
    while (reader.next(s)) {
      const double v[7] = {s.t, s.dtheta.x(), s.dtheta.y(), s.dtheta.z(), s.dv.x(), s.dv.y(), s.dv.z()};
      for (double x : v) {
        std::uint64_t b = 0;
        std::memcpy(&b, &x, sizeof b);
        outcome.bits.push_back(b);
      }
      ++outcome.rows;
    }
    CHECK_FALSE(reader.next(s));  // the end stays the end
  } catch (const InputError& e) {
    outcome.error = e.what();
  }
  return outcome;
}

CsvReadOptions serial() {
  CsvReadOptions options;
  options.parse_threads = 0u;
  return options;
}

CsvReadOptions parallel(unsigned threads, std::size_t block_bytes) {
  CsvReadOptions options;
  options.parse_threads = threads;
  options.min_parallel_bytes = 0;
  options.parallel_block_bytes = block_bytes;
  return options;
}

// The serial reader's outcome and the parallel one's for several thread counts and block sizes
// (from shorter than a row to the whole file).
void check_same_as_serial(const std::string& path, const std::vector<unsigned>& thread_counts = {1, 2, 3},
                          const std::vector<std::size_t>& block_sizes = {7, 150, 1000, 65536}) {
  const ReadOutcome expected = read_imu(path, serial());
  for (unsigned threads : thread_counts) {
    for (std::size_t block_bytes : block_sizes) {
      INFO("threads " << threads << ", block bytes " << block_bytes);
      const ReadOutcome got = read_imu(path, parallel(threads, block_bytes));
      CHECK(got.error == expected.error);
      CHECK(got.rows == expected.rows);
      CHECK(got.bits == expected.bits);
    }
  }
}

}  // namespace

TEST_CASE("parallel CSV parsing gives the serial reader's values bit for bit", "[csv][parallel]") {
  const TemporaryDirectory dir;
  const std::string path = dir.file("imu.csv");
  write_text_file(path, kHeader + imu_rows(3000, 11));
  const ReadOutcome expected = read_imu(path, serial());
  REQUIRE(expected.error.empty());
  REQUIRE(expected.rows == 3000);
  check_same_as_serial(path);
}

TEST_CASE("parallel CSV parsing: every defect gives the serial reader's message and line, at any block boundary",
          "[csv][parallel]") {
  const TemporaryDirectory dir;
  const std::string path = dir.file("imu.csv");
  const std::string good = imu_rows(400, 12);
  // Line starts of the data rows (offset in `good`), so that a defect replaces or follows a row.
  std::vector<std::size_t> row_starts = {0};  // and the end of the last row
  for (std::size_t i = 0; i < good.size(); ++i) {
    if (good[i] == '\n') row_starts.push_back(i + 1);
  }
  const std::size_t rows = row_starts.size() - 1;
  struct Defect {
    const char* name;
    std::string row;  // inserted before a good row
  };
  const std::vector<Defect> defects = {
      {"not a number", "9.5,1,2,x,4,5,6\n"},
      {"NaN", "9.5,1,2,nan,4,5,6\n"},
      {"too few fields", "9.5,1,2,3,4,5\n"},
      {"too many fields", "9.5,1,2,3,4,5,6,7\n"},
      {"empty row", "\n"},
      {"binary byte", std::string("9.5,1,2,\x01,4,5,6\n")},
      {"out of range", "9.5,1,2,1e400,4,5,6\n"},
      {"time not increasing", "0.001,1,2,3,4,5,6\n"},
      // Accepted by the serial reader, so they must be accepted here too (the parallel part hands
      // them to it): a CRLF row, blanks around fields, a zero, and a line longer than a block's carry.
      {"CRLF row", ""},
      {"blanks", ""},
      {"zeros", ""},
      {"long line", ""},
  };
  std::mt19937 random(13);
  constexpr int kTrials = 5;  // per defect: the first and the last data row, then random rows
  for (const Defect& defect : defects) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const std::size_t at = trial == 0   ? 0
                             : trial == 1 ? rows - 1
                                          : std::uniform_int_distribution<std::size_t>(1, rows - 2)(random);
      const std::size_t begin = row_starts[at];
      const std::size_t end = row_starts[at + 1];
      std::string row = good.substr(begin, end - begin);
      const std::string name = defect.name;
      std::string text;
      if (name == "CRLF row") {
        text = good.substr(0, end - 1) + "\r\n" + good.substr(end);
      } else if (name == "blanks") {
        const std::size_t comma = row.find(',');
        text = good.substr(0, begin) + " " + row.substr(0, comma) + " ,\t" + row.substr(comma + 1) + good.substr(end);
      } else if (name == "zeros") {
        const std::size_t comma = row.find(',');
        text = good.substr(0, begin) + row.substr(0, comma) + ",0,-0,0.0,0e5,0,0\n" + good.substr(end);
      } else if (name == "long line") {
        // 70000 blanks before the last number: valid, and longer than the 64 KiB carry.
        const std::size_t last = row.rfind(',');
        text = good.substr(0, begin) + row.substr(0, last + 1) + std::string(70000, ' ') + row.substr(last + 1) +
               good.substr(end);
      } else {
        text = good.substr(0, begin) + defect.row + good.substr(begin);
      }
      write_text_file(path, kHeader + text);
      INFO(name << " before data row " << at + 1);
      const ReadOutcome expected = read_imu(path, serial());
      const bool accepted = name == "CRLF row" || name == "blanks" || name == "zeros" || name == "long line";
      CHECK(expected.error.empty() == accepted);
      check_same_as_serial(path, {1, 2}, {90, 700});
    }
  }
}

TEST_CASE("parallel CSV parsing: a final line without newline, an empty file body, a header only",
          "[csv][parallel]") {
  const TemporaryDirectory dir;
  const std::string path = dir.file("imu.csv");
  std::string body = imu_rows(200, 14);
  body.pop_back();  // no newline after the last row
  for (const std::string& text : {kHeader + body, kHeader, kHeader + imu_rows(1, 15)}) {
    write_text_file(path, text);
    check_same_as_serial(path);
  }
}

TEST_CASE("parallel CSV parsing: a reader given up early stops its threads", "[csv][parallel]") {
  const TemporaryDirectory dir;
  const std::string path = dir.file("imu.csv");
  write_text_file(path, kHeader + imu_rows(5000, 16));
  for (int k = 0; k < 20; ++k) {
    ImuCsvReader reader(path, {}, parallel(2, 300));
    ImuSample s;
    for (int i = 0; i < k * 37; ++i) REQUIRE(reader.next(s));
  }  // each destructor joins its threads; a hang would time the test out
  SUCCEED("20 readers stopped after 0 to 703 rows");
}

TEST_CASE("parallel CSV parsing of a reference file gives the serial reader's quaternions", "[csv][parallel]") {
  const TemporaryDirectory dir;
  const std::string path = dir.file("reference.csv");
  std::string text = "t,qw,qx,qy,qz\n";
  for (int k = 1; k <= 2000; ++k) {
    const double angle = 1e-3 * k;
    text += shortest(k / 100.0) + "," + shortest(std::cos(angle)) + ",0,0," + shortest(std::sin(angle)) + "\n";
  }
  write_text_file(path, text);
  auto read = [&](CsvReadOptions options) {
    std::vector<double> values;
    ReferenceCsvReader reader(path, {}, options);
    ReferenceSample s;
    while (reader.next(s)) {
      values.push_back(s.t);
      values.push_back(s.q_n_b.w());
      values.push_back(s.q_n_b.z());
    }
    return values;
  };
  const std::vector<double> expected = read(serial());
  REQUIRE(expected.size() == 6000);
  CHECK(read(parallel(2, 100)) == expected);
}

TEST_CASE("parallel CSV parsing: long lines give the serial reader's verdict wherever its buffer starts",
          "[csv][parallel]") {
  // A line of 1 to 2 MiB straddling the end of the serial reader's 2 MiB buffer used to be reported
  // as "binary data or a missing newline?" by a serial reader that started at the file's beginning,
  // but by its length alone by one restarted at the line (as the parallel part does): now both
  // read on and report it by its length. A valid line of ~1 MiB (blanks) is accepted by both.
  const TemporaryDirectory dir;
  const std::string path = dir.file("imu.csv");
  const std::string row = "0.01,0,0,0,0,0,0\n";
  const std::string padded_row = std::string(100000 - row.size(), ' ') + row;
  write_text_file(path, kHeader + padded_row + std::string(2000000, 'x') + "\n" + imu_rows(10, 17));
  const ReadOutcome too_long = read_imu(path, serial());
  CHECK(too_long.error.find("line 3: line longer than 1048576 bytes") != std::string::npos);
  CHECK(too_long.error.find("missing newline") == std::string::npos);
  check_same_as_serial(path, {1, 2}, {1 << 18});

  const std::string long_valid = std::string(1000000, ' ') + "0.02,1,2,3,4,5,6\n";
  std::string rest = imu_rows(30000, 18);
  rest = rest.substr(rest.find('\n', rest.find("\n0.03,") + 1) + 1);  // rows from t = 0.04 s on
  write_text_file(path, kHeader + padded_row + long_valid + "0.03,0,0,0,0,0,0\n" + rest);
  const ReadOutcome accepted = read_imu(path, serial());
  CHECK(accepted.error.empty());
  check_same_as_serial(path, {1, 2}, {1 << 18});
}

TEST_CASE("parallel CSV parsing: BOM and CRLF headers, default options on a file above the threshold",
          "[csv][parallel]") {
  const TemporaryDirectory dir;
  const std::string path = dir.file("imu.csv");
  const std::string body = imu_rows(2000, 19);
  for (const std::string& header : {"\xEF\xBB\xBF" + kHeader, kHeader.substr(0, kHeader.size() - 1) + "\r\n"}) {
    write_text_file(path, header + body);
    REQUIRE(read_imu(path, serial()).rows == 2000);
    check_same_as_serial(path, {1, 2}, {150, 4096});
  }
  // The default options (one worker per CPU but one) parallelise files of kMinParallelCsvBytes and more.
  std::string large = imu_rows(60000, 20);
  REQUIRE(large.size() > kMinParallelCsvBytes);
  write_text_file(path, kHeader + large);
  const ReadOutcome expected = read_imu(path, serial());
  const ReadOutcome got = read_imu(path, CsvReadOptions{});
  CHECK(expected.rows == 60000);
  CHECK(got.rows == expected.rows);
  CHECK(got.bits == expected.bits);
}

TEST_CASE("parallel CSV parsing: out-of-range options are clamped, and readers leave no descriptor open",
          "[csv][parallel]") {
  const TemporaryDirectory dir;
  const std::string path = dir.file("imu.csv");
  write_text_file(path, kHeader + imu_rows(3000, 21));
  const ReadOutcome expected = read_imu(path, serial());
  CsvReadOptions many_threads = parallel(UINT_MAX - 1, 500);  // clamped to kMaxCsvParseThreads
  CsvReadOptions huge_blocks = parallel(2, std::size_t{1} << 45);  // clamped to kMaxParallelCsvBlockBytes
  CsvReadOptions never = parallel(2, 500);
  never.min_parallel_bytes = SIZE_MAX;  // never parallel (no overflow of the threshold test)
  for (const CsvReadOptions& options : {many_threads, huge_blocks, never}) {
    const ReadOutcome got = read_imu(path, options);
    CHECK(got.error == expected.error);
    CHECK(got.bits == expected.bits);
  }
  // The lowest free descriptor before and after 30 readers, some given up early.
  const int before = ::open("/dev/null", O_RDONLY);
  REQUIRE(before >= 0);
  ::close(before);
  for (int k = 0; k < 30; ++k) {
    ImuCsvReader reader(path, {}, parallel(1 + k % 3, 200));
    ImuSample s;
    for (int i = 0; i < k * 50 && reader.next(s); ++i) {
    }
  }
  const int after = ::open("/dev/null", O_RDONLY);
  ::close(after);
  CHECK(after == before);
}
