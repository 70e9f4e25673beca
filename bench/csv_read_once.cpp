// A timed command (not Google Benchmark): one pass over a file in a fresh process, either through
// sinscal's IMU CSV reader (parse and checks, as `sinscal calibrate` reads imu.csv) or as a plain
// read(2) of the same bytes into a 1 MiB buffer. scripts/bench_csv_read.sh runs both, interleaved,
// with the page cache dropped or warm, and reports their ratio (issue 8: "the parser should run
// close to the speed of reading the file").
//
//   csv_read_once FILE [--threads N | --raw]
//
// Prints one line: "<mode> <bytes> bytes <rows> rows <ms> ms <MB/s> MB/s". Exit status 1 on bad
// input (the reader's located message), 2 on bad usage.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_csv.hpp"

namespace {

constexpr std::size_t kRawReadBytes = 1 << 20;  // as BM_RawReadNoTouch
volatile double g_sink = 0.0;                    // keeps the reader loop's work observable

int usage(const char* what) {
  std::fprintf(stderr, "csv_read_once: %s\nusage: csv_read_once FILE [--threads N | --raw]\n", what);
  return 2;
}

struct Pass {
  std::uint64_t bytes = 0;
  std::uint64_t rows = 0;
};

Pass raw_read(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) sinscal::io::throw_input_error(path, "", std::string("cannot open file for reading (") + std::strerror(errno) + ")");
  std::vector<char> buffer(kRawReadBytes);
  Pass pass;
  for (;;) {
    const ssize_t got = ::read(fd, buffer.data(), buffer.size());
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      const int error = errno;
      ::close(fd);
      sinscal::io::throw_input_error(path, "", std::string("read error (") + std::strerror(error) + ")");
    }
    if (got == 0) break;
    pass.bytes += static_cast<std::uint64_t>(got);
  }
  ::close(fd);
  return pass;
}

Pass parse(const std::string& path, const sinscal::io::CsvReadOptions& options) {
  sinscal::io::ImuCsvReader reader(path, {}, options);
  sinscal::ImuSample sample;
  Pass pass;
  double checksum = 0.0;
  while (reader.next(sample)) {
    checksum += sample.dv.z();
    ++pass.rows;
  }
  g_sink = checksum;
  std::error_code error;
  pass.bytes = std::filesystem::file_size(path, error);
  if (error) sinscal::io::throw_input_error(path, "", "cannot read the file's size (" + error.message() + ")");
  return pass;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage("expected a FILE");
  const std::string path = argv[1];
  bool raw = false;
  sinscal::io::CsvReadOptions options;
  std::string mode = "parse(default threads)";
  for (int k = 2; k < argc; ++k) {
    const std::string arg = argv[k];
    if (arg == "--raw") {
      raw = true;
      mode = "raw-read";
    } else if (arg == "--threads") {
      if (k + 1 == argc) return usage("--threads: expected a count after it");
      const std::string value = argv[++k];
      unsigned threads = 0;
      const std::from_chars_result r = std::from_chars(value.data(), value.data() + value.size(), threads);
      if (r.ec != std::errc() || r.ptr != value.data() + value.size()) return usage(("--threads: expected a count, got \"" + value + "\"").c_str());
      options.parse_threads = threads;
      mode = "parse(threads " + value + ")";
    } else {
      return usage(("unknown option \"" + arg + "\"").c_str());
    }
  }
  try {
    const auto start = std::chrono::steady_clock::now();
    const Pass pass = raw ? raw_read(path) : parse(path, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%s %llu bytes %llu rows %.2f ms %.0f MB/s\n", mode.c_str(), static_cast<unsigned long long>(pass.bytes),
                static_cast<unsigned long long>(pass.rows), seconds * 1e3, static_cast<double>(pass.bytes) / seconds / 1e6);
  } catch (const sinscal::io::InputError& error) {
    std::fprintf(stderr, "csv_read_once: %s\n", error.what());
    return 1;
  }
  return 0;
}
