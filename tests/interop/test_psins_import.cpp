// interop::import_psins: PSINS [wm vm t] rows (text and binfile) into the SPEC imu.csv, with the checks
// of the CSV readers.
#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../cli/run_command.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/interop/psins_import.hpp"

using namespace sinscal;
using namespace sinscal::io;
using namespace sinscal::interop;
using sinscal::test::TemporaryDirectory;

namespace {

std::string import_text(const TemporaryDirectory& dir, const std::string& content, PsinsImportOptions options = {}) {
  sinscal::test::write_text_file(dir.path() / "imu.txt", content);
  std::ostringstream out;
  (void)import_psins(dir.file("imu.txt"), options, out);
  return out.str();
}

std::string import_error(const TemporaryDirectory& dir, const std::string& content, PsinsImportOptions options = {}) {
  try {
    (void)import_text(dir, content, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::vector<ImuSample> read_csv(const TemporaryDirectory& dir, const std::string& csv) {
  sinscal::test::write_text_file(dir.path() / "imu.csv", csv);
  ImuCsvReader reader(dir.file("imu.csv"), TimeSeriesOptions{std::nullopt, 1e300});  // gaps checked by the import
  std::vector<ImuSample> samples;
  ImuSample s;
  while (reader.next(s)) samples.push_back(s);
  return samples;
}

}  // namespace

TEST_CASE("PSINS text rows become imu.csv rows with the same numbers", "[psins]") {
  const TemporaryDirectory dir;
  SECTION("seven columns, MATLAB save -ascii style, comments and blank lines") {
    const std::string csv = import_text(dir,
                                        "% PSINS imu = [wm vm t]\n"
                                        "\n"
                                        "   1.0000000e-06  -2.0000000e-06   3.5e-07   1.0e-04  -2.0e-04   9.7803e-02   1.0000000e-02\n"
                                        "# another comment\n"
                                        "   1.1e-06  -2.1e-06   3.6e-07   1.1e-04  -2.1e-04   9.7804e-02   2.0000000e-02\r\n");
    const std::vector<ImuSample> s = read_csv(dir, csv);
    REQUIRE(s.size() == 2);
    CHECK(s[0].t == 0.01);
    CHECK(s[0].dtheta == Vector3(1e-6, -2e-6, 3.5e-7));
    CHECK(s[0].dv == Vector3(1e-4, -2e-4, 9.7803e-2));
    CHECK(s[1].t == 0.02);
    CHECK(s[1].dv.z() == 9.7804e-2);
  }
  SECTION("commas and semicolons (dlmwrite, writematrix), a leading +") {
    const std::vector<ImuSample> s =
        read_csv(dir, import_text(dir, "1e-6,2e-6,3e-6,0.1,0.2,+0.3,100.005\n1e-6;2e-6;3e-6;0.1;0.2;0.3;100.010\n"));
    REQUIRE(s.size() == 2);
    CHECK(s[0].dv.z() == 0.3);
    CHECK(s[1].t == 100.010);
  }
  SECTION("six columns with a rate: t = k / rate") {
    PsinsImportOptions options;
    options.rate_hz = 200.0;
    const std::vector<ImuSample> s = read_csv(dir, import_text(dir, "1 2 3 4 5 6\n1 2 3 4 5 6\n1 2 3 4 5 6\n", options));
    REQUIRE(s.size() == 3);
    CHECK(s[0].t == 1.0 / 200.0);
    CHECK(s[2].t == 3.0 / 200.0);
    CHECK(s[2].dv == Vector3(4, 5, 6));
  }
}

TEST_CASE("PSINS text rows are checked like the CSV readers", "[psins]") {
  const TemporaryDirectory dir;
  const std::string row1 = "0 0 0 0 0 0.098 0.01\n";
  CHECK_THAT(import_error(dir, ""), Catch::Contains("imu.txt") && Catch::Contains("no data rows"));
  CHECK_THAT(import_error(dir, "% only a comment\n"), Catch::Contains("no data rows"));
  CHECK_THAT(import_error(dir, "0 0 0 0 0 0.01\n"), Catch::Contains("line 1") && Catch::Contains("--rate-hz"));
  CHECK_THAT(import_error(dir, "0 0 0 0 0.01\n"), Catch::Contains("line 1") && Catch::Contains("5 fields"));
  CHECK_THAT(import_error(dir, "0 0 0 0 0 0 0 0.01\n"), Catch::Contains("line 1") && Catch::Contains("more than 7"));
  CHECK_THAT(import_error(dir, row1 + "0 0 0 0 0 0.02\n"),
             Catch::Contains("line 2") && Catch::Contains("expected 7 fields like the first data row, got 6"));
  CHECK_THAT(import_error(dir, row1 + "0 0 0 0 0 abc 0.02\n"),
             Catch::Contains("line 2") && Catch::Contains("field 6: expected a number, got \"abc\""));
  CHECK_THAT(import_error(dir, row1 + "0 0 0 0 0 1e999 0.02\n"), Catch::Contains("line 2") && Catch::Contains("range"));
  CHECK_THAT(import_error(dir, row1 + "0 0 0 NaN 0 0 0.02\n"),
             Catch::Contains("line 2") && Catch::Contains("column vm_x: expected a finite number, got nan"));
  CHECK_THAT(import_error(dir, row1 + "0 0 0 0 0 0 0.01\n"),
             Catch::Contains("line 2") && Catch::Contains("not after the previous"));
  CHECK_THAT(import_error(dir, row1 + "0 0 0 0 0 0 0.02\n0 0 0 0 0 0 0.04\n"),
             Catch::Contains("line 3") && Catch::Contains("nominal step"));
  PsinsImportOptions rate;
  rate.rate_hz = 50.0;  // 0.02 s, but the file steps by 0.01 s
  CHECK_THAT(import_error(dir, row1 + "0 0 0 0 0 0 0.02\n", rate), Catch::Contains("line 2") && Catch::Contains("--rate-hz"));
  PsinsImportOptions gaps;
  gaps.allow_gaps = true;
  CHECK(read_csv(dir, import_text(dir, row1 + "0 0 0 0 0 0 0.02\n0 0 0 0 0 0 0.04\n", gaps)).size() == 3);
  std::ostringstream sink;
  CHECK_THROWS_WITH(import_psins(dir.file("missing.txt"), {}, sink), Catch::Contains("missing.txt"));
  CHECK_THROWS_WITH(import_psins(dir.path().string(), {}, sink), Catch::Contains("directory"));
}

TEST_CASE("PSINS binfile records: 7 float64 a row", "[psins]") {
  const TemporaryDirectory dir;
  const std::vector<double> data = {1e-6, 2e-6, 3e-6, 0.1, 0.2, 0.3, 0.005,
                                    1.5e-6, 2.5e-6, 3.5e-6, 0.15, 0.25, 0.35, 0.010};
  {
    std::ofstream out(dir.path() / "imu.bin", std::ios::binary);
    out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * sizeof(double)));
  }
  PsinsImportOptions options;
  options.binary = true;
  std::ostringstream csv;
  const PsinsImportSummary summary = import_psins(dir.file("imu.bin"), options, csv);
  CHECK(summary.rows == 2);
  CHECK(summary.nominal_interval == Approx(0.005).epsilon(1e-12));
  const std::vector<ImuSample> s = read_csv(dir, csv.str());
  REQUIRE(s.size() == 2);
  CHECK(s[1].dtheta == Vector3(1.5e-6, 2.5e-6, 3.5e-6));
  CHECK(s[1].t == 0.010);

  SECTION("a truncated file") {
    std::ofstream out(dir.path() / "cut.bin", std::ios::binary);
    out.write(reinterpret_cast<const char*>(data.data()), 60);
    out.close();
    std::ostringstream sink;
    CHECK_THROWS_WITH(import_psins(dir.file("cut.bin"), options, sink),
                      Catch::Contains("cut.bin") && Catch::Contains("60 bytes"));
  }
  SECTION("a bad record is named") {
    options.precision = PsinsPrecision::float64;
    std::vector<double> bad = data;
    bad[13] = 0.005;  // time of record 2 not after record 1
    std::ofstream out(dir.path() / "bad.bin", std::ios::binary);
    out.write(reinterpret_cast<const char*>(bad.data()), static_cast<std::streamsize>(bad.size() * sizeof(double)));
    out.close();
    std::ostringstream sink;
    CHECK_THROWS_WITH(import_psins(dir.file("bad.bin"), options, sink),
                      Catch::Contains("bad.bin: record 2") && Catch::Contains("not after"));
  }
}

namespace {

constexpr double kRate = 100.0;  // [Hz]
constexpr double kT0 = 1000.0;   // [s] first time stamp: float32 spacing 6.1e-5 s there

/// Records of a still IMU at kRate from t = kT0 + 0.01, with the step of record `gap_at` (1-based,
/// 0: none) replaced by `gap_step`.
std::vector<double> still_records(std::size_t count, std::size_t gap_at = 0, double gap_step = 0.0) {
  std::vector<double> data;
  double t = kT0;
  for (std::size_t k = 1; k <= count; ++k) {
    t += k == gap_at ? gap_step : 1.0 / kRate;
    const double row[7] = {1e-7 * static_cast<double>(k % 7), -2e-7, 3e-7, 1e-4, -2e-4, 0.098, t};
    data.insert(data.end(), row, row + 7);
  }
  return data;
}

template <typename Real>
void write_records(const std::filesystem::path& path, const std::vector<double>& data) {
  std::vector<Real> stored(data.begin(), data.end());
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(stored.data()), static_cast<std::streamsize>(stored.size() * sizeof(Real)));
}

PsinsImportSummary import_binary_file(const std::string& file, PsinsImportOptions options, std::string* csv = nullptr) {
  options.binary = true;
  std::ostringstream out;
  const PsinsImportSummary summary = import_psins(file, options, out);
  if (csv) *csv = out.str();
  return summary;
}

std::string binary_error(const std::string& file, const PsinsImportOptions& options) {
  try {
    (void)import_binary_file(file, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("PSINS binary files: float32 (binfile32) and float64 (binfile) detected or chosen", "[psins]") {
  const TemporaryDirectory dir;
  constexpr std::size_t kRecords = 300;  // an even count: the float32 file's size is also a multiple of 56
  const std::vector<double> data = still_records(kRecords);
  write_records<float>(dir.path() / "imu32.bin", data);
  write_records<double>(dir.path() / "imu64.bin", data);

  SECTION("detected: each file in its own layout, the message says what the other reading gave") {
    std::string csv;
    const PsinsImportSummary s32 = import_binary_file(dir.file("imu32.bin"), {}, &csv);
    CHECK(s32.precision == PsinsPrecision::float32);
    CHECK(s32.rows == kRecords);
    CHECK_THAT(s32.detection, Catch::Contains("float32") && Catch::Contains("detected") && Catch::Contains("as float64"));
    const std::vector<ImuSample> samples = read_csv(dir, csv);
    REQUIRE(samples.size() == kRecords);
    CHECK(samples[5].dv.z() == static_cast<double>(static_cast<float>(0.098)));  // the float32 value exactly
    const PsinsImportSummary s64 = import_binary_file(dir.file("imu64.bin"), {}, &csv);
    CHECK(s64.precision == PsinsPrecision::float64);
    CHECK_THAT(s64.detection, Catch::Contains("float64") && Catch::Contains("as float32"));
    CHECK(read_csv(dir, csv)[5].t == data[5 * 7 + 6]);
  }
  SECTION("chosen: the right precision reads, the wrong one fails naming the record and the right one") {
    PsinsImportOptions as32;
    as32.precision = PsinsPrecision::float32;
    CHECK(import_binary_file(dir.file("imu32.bin"), as32).rows == kRecords);
    PsinsImportOptions as64;
    as64.precision = PsinsPrecision::float64;
    const std::string wrong = binary_error(dir.file("imu32.bin"), as64);
    INFO(wrong);
    CHECK_THAT(wrong, Catch::Contains("imu32.bin: record") && Catch::Contains("try --precision 32"));
    CHECK_THAT(binary_error(dir.file("imu64.bin"), as32), Catch::Contains("try --precision 64"));
    as64.allow_gaps = true;  // gaps allowed: the nonsense steps are still refused
    CHECK_THAT(binary_error(dir.file("imu32.bin"), as64), Catch::Contains("try --precision 32"));
  }
  SECTION("float32 time stamps: their rounding passes the step check, --rebuild-time removes it") {
    PsinsImportOptions rebuild;
    rebuild.rate_hz = kRate;
    rebuild.rebuild_time = true;
    std::string csv;
    const PsinsImportSummary s = import_binary_file(dir.file("imu32.bin"), rebuild, &csv);
    // Rounding to float32 near 1000 s: at most half a spacing (3.05e-5 s) of the stored time; the
    // first stamp lies on the grid k / 100 Hz within that, so the grid is k / 100 Hz.
    constexpr double kFloat32Spacing = 6.103515625e-5;  // 2^-14 s, the spacing in [512, 1024) s
    CHECK(s.largest_time_correction > 0.0);
    CHECK(s.largest_time_correction <= kFloat32Spacing);
    const std::vector<ImuSample> samples = read_csv(dir, csv);
    REQUIRE(samples.size() == kRecords);
    for (std::size_t k = 0; k < kRecords; ++k) {
      CHECK(samples[k].t == (kT0 * kRate + static_cast<double>(k + 1)) / kRate);
    }
    PsinsImportOptions wrong_rate = rebuild;
    wrong_rate.rate_hz = 60.0;  // steps of 0.01 s are not 1/60 s
    CHECK_THAT(binary_error(dir.file("imu32.bin"), wrong_rate), Catch::Contains("--rate-hz"));
    PsinsImportOptions no_rate;
    no_rate.rebuild_time = true;
    std::ostringstream sink;
    no_rate.binary = true;
    CHECK_THROWS_AS(import_psins(dir.file("imu32.bin"), no_rate, sink), std::invalid_argument);
  }
  SECTION("neither layout: both readings are named") {
    std::vector<double> broken = data;
    for (std::size_t k = 0; k < kRecords; ++k) broken[k * 7 + 6] = 5.0;  // a constant time column
    write_records<double>(dir.path() / "broken.bin", broken);
    const std::string message = binary_error(dir.file("broken.bin"), {});
    CHECK_THAT(message, Catch::Contains("neither reading") && Catch::Contains("as float64") &&
                            Catch::Contains("as float32") && Catch::Contains("record 2"));
  }
}

TEST_CASE("PSINS binary files: --allow-gaps accepts missing samples, never nonsense steps", "[psins]") {
  const TemporaryDirectory dir;
  PsinsImportOptions gaps;
  gaps.allow_gaps = true;
  gaps.precision = PsinsPrecision::float64;
  const auto error_with_step = [&](double step) {
    write_records<double>(dir.path() / "gap.bin", still_records(200, 150, step));
    return binary_error(dir.file("gap.bin"), gaps);
  };
  // A gap of five missing samples: accepted and counted.
  write_records<double>(dir.path() / "gap.bin", still_records(200, 150, 6.0 / kRate));
  const PsinsImportSummary s = import_binary_file(dir.file("gap.bin"), gaps);
  CHECK(s.rows == 200);
  CHECK(s.gaps == 1);
  CHECK(s.largest_step == Approx(6.0 / kRate).epsilon(1e-9));
  // Without --allow-gaps the same file is refused at the record.
  PsinsImportOptions strict;
  strict.precision = PsinsPrecision::float64;
  CHECK_THAT(binary_error(dir.file("gap.bin"), strict), Catch::Contains("gap.bin: record 150") && Catch::Contains("nominal step"));
  // Steps that make no sense: errors even with --allow-gaps, located by record.
  CHECK_THAT(error_with_step(3.36e-12), Catch::Contains("record 150") && Catch::Contains("shorter than the nominal"));
  CHECK_THAT(error_with_step(-0.01), Catch::Contains("record 150") && Catch::Contains("not after"));
  CHECK_THAT(error_with_step(2.0 * kMaxGapSteps / kRate),
             Catch::Contains("record 150") && Catch::Contains("broken time column"));
}
