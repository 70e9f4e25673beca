#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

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
  CHECK(imu_error(dir, kHeader + row1 + "0.01,0,0,0,0,0,0\n") ==
        "line 3: time 0.01 s is not after the previous row's 0.01 s (times must increase)");
  CHECK(imu_error(dir, kHeader + row1 + "0.005,0,0,0,0,0,0\n") ==
        "line 3: time 0.005 s is not after the previous row's 0.01 s (times must increase)");
  CHECK(imu_error(dir, kHeader + row1 + "0.02,0,0,0,0,0,0\n0.04,0,0,0,0,0,0\n") ==
        "line 4: time step 0.02 s (from 0.02 s to 0.04 s) deviates from the nominal step 0.01 s by more than 1 % "
        "(missing samples or a time jump?)");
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
