// CSV reading speed: ImuCsvReader (parse + checks) against a plain read(2) of the same file, in
// MB/s (bytes_per_second); also the writer. The file (200000 simulated-looking rows, ~28 MB) is
// written once to the temporary folder; the page cache holds it, so both measure CPU cost.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "sinscal/io/imu_csv.hpp"

using namespace sinscal;

namespace {
constexpr std::size_t kRows = 200000;

const std::string& csv_file() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() / ("sinscal_bench_" + std::to_string(::getpid()) + ".csv")).string();
    std::ofstream out(p, std::ios::binary);
    io::ImuCsvWriter writer(out);
    for (std::size_t k = 1; k <= kRows; ++k) {
      const double x = static_cast<double>(k);
      ImuSample s;
      s.t = x / 100.0;
      s.dtheta = Vector3(5e-7 + 1e-9 * std::sin(x), 1.7e-3 * std::cos(x * 1e-3), -3e-9 * std::sin(0.7 * x));
      s.dv = Vector3(0.0980665 * std::sin(x * 1e-4), 1e-5 * std::cos(x), 0.098 + 1e-6 * std::sin(x));
      writer.write(s);
    }
    writer.flush();
    return p;
  }();
  return path;
}

std::int64_t file_size() { return static_cast<std::int64_t>(std::filesystem::file_size(csv_file())); }

void BM_RawRead(benchmark::State& state) {
  const std::string& path = csv_file();
  std::vector<char> buffer(1 << 20);
  for (auto _ : state) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    std::size_t newlines = 0;
    for (ssize_t got; (got = ::read(fd, buffer.data(), buffer.size())) > 0;) {
      // Touch the bytes (count lines) so that the read is not a pure memcpy benchmark.
      for (ssize_t i = 0; i < got; ++i) newlines += buffer[static_cast<std::size_t>(i)] == '\n';
    }
    ::close(fd);
    benchmark::DoNotOptimize(newlines);
  }
  state.SetBytesProcessed(state.iterations() * file_size());
}

void BM_RawReadNoTouch(benchmark::State& state) {
  const std::string& path = csv_file();
  std::vector<char> buffer(1 << 20);
  for (auto _ : state) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    std::size_t total = 0;
    for (ssize_t got; (got = ::read(fd, buffer.data(), buffer.size())) > 0;) total += static_cast<std::size_t>(got);
    ::close(fd);
    benchmark::DoNotOptimize(total);
  }
  state.SetBytesProcessed(state.iterations() * file_size());
}

void BM_ImuCsvReader(benchmark::State& state) {
  const std::string& path = csv_file();
  for (auto _ : state) {
    io::ImuCsvReader reader(path);
    ImuSample s;
    double checksum = 0.0;
    while (reader.next(s)) checksum += s.dv.z();
    benchmark::DoNotOptimize(checksum);
  }
  state.SetBytesProcessed(state.iterations() * file_size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kRows));
}

void BM_ImuCsvWriter(benchmark::State& state) {
  ImuSample s;
  s.dtheta = Vector3(5.024458147852169e-07, -1.0022678948536847e-08, 5.271325556510999e-07);
  s.dv = Vector3(0.09807126158757455, 1.7952340288711424e-06, -4.568257130157943e-06);
  for (auto _ : state) {
    std::ostringstream out;
    io::ImuCsvWriter writer(out);
    for (std::size_t k = 1; k <= 10000; ++k) {
      s.t = static_cast<double>(k) / 100.0;
      writer.write(s);
    }
    writer.flush();
    benchmark::DoNotOptimize(out.str().size());
  }
  state.SetItemsProcessed(state.iterations() * 10000);
}
}  // namespace

BENCHMARK(BM_RawReadNoTouch)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RawRead)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ImuCsvReader)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ImuCsvWriter)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove(csv_file());
  return 0;
}
