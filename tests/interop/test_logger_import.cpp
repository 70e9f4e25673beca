// interop/logger_import.hpp: imu_tk's ASCII pair, imucal's CSV and PSINS's .imu text file into the SPEC
// imu.csv, against values worked by hand, with the errors named by file and line; and the real
// recordings of ../shared/data/real when they are there.
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "../cli/real_data.hpp"
#include "../cli/run_command.hpp"
#include "sinscal/interop/logger_import.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/mechanization/units.hpp"

using namespace sinscal;
using namespace sinscal::interop;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {

// Products and differences of a few exact decimals: a few ulp.
constexpr double kRoundOff = 1e-12;

std::vector<ImuSample> read_back(const TemporaryDirectory& dir, const std::string& csv) {
  write_text_file(dir.file("out.csv"), csv);
  io::ImuCsvReader reader(dir.file("out.csv"), io::TimeSeriesOptions{std::nullopt, 1e300});
  std::vector<ImuSample> rows;
  ImuSample s;
  while (reader.next(s)) rows.push_back(s);
  return rows;
}

// imu_tk's clock: 0.01 s steps, a 0.009 s one at row 3.
const std::string kGyro = "0.02 32868 32768 32668\n0.03 32768 32768 32768\n0.039 32768 33768 32768\n0.049 32768 32768 32768\n";
const std::string kAcc = "0.02 32768 32768 36768\n0.03 32768 32768 36768\n0.039 32768 32768 36768\n0.049 32768 32768 36768\n";

std::string imu_tk_error(const TemporaryDirectory& dir, const std::string& acc, const std::string& gyro,
                         ImuTkImportOptions options) {
  write_text_file(dir.file("acc.mat"), acc);
  write_text_file(dir.file("gyro.mat"), gyro);
  std::ostringstream out;
  try {
    (void)import_imu_tk(dir.file("acc.mat"), dir.file("gyro.mat"), options, out);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("import imu_tk: counts to increments over each row's own interval, the pair checked row by row", "[import][imu_tk]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("acc.mat"), kAcc);
  write_text_file(dir.file("gyro.mat"), kGyro);
  ImuTkImportOptions options;
  options.rate_hz = 100.0;
  options.counts.gyro_weight = 1e-4;
  options.counts.accel_weight = 2e-3;
  options.counts.gyro_zero = Vector3::Constant(32768);
  options.counts.accel_zero = Vector3::Constant(32768);
  std::ostringstream out;
  const LoggerImportSummary summary = import_imu_tk(dir.file("acc.mat"), dir.file("gyro.mat"), options, out);
  CHECK(summary.rows == 4);
  CHECK(summary.jitter_steps == 1);
  CHECK(summary.shortest_step == Approx(0.009).epsilon(kRoundOff));
  const std::vector<ImuSample> rows = read_back(dir, out.str());
  REQUIRE(rows.size() == 4);
  // By hand: row 1 over the nominal 0.01 s, row 3 over its own 0.009 s.
  CHECK(rows[0].dtheta.x() == Approx(100 * 1e-4 * 0.01).epsilon(kRoundOff));
  CHECK(rows[0].dtheta.z() == Approx(-100 * 1e-4 * 0.01).epsilon(kRoundOff));
  CHECK(rows[2].dtheta.y() == Approx(1000 * 1e-4 * 0.009).epsilon(kRoundOff));
  CHECK(rows[2].dv.z() == Approx(4000 * 2e-3 * 0.009).epsilon(kRoundOff));
  CHECK(rows[1].dv.z() == Approx(4000 * 2e-3 * 0.01).epsilon(kRoundOff));
  CHECK(rows[3].t == 0.049);

  SECTION("kept as counts") {
    options.keep_counts = true;
    std::ostringstream counts;
    (void)import_imu_tk(dir.file("acc.mat"), dir.file("gyro.mat"), options, counts);
    const std::vector<ImuSample> raw = read_back(dir, counts.str());
    CHECK(raw[0].dtheta == Vector3(32868, 32768, 32668));
    CHECK(raw[2].dv == Vector3(32768, 32768, 36768));
  }
  SECTION("errors name the file and the line") {
    CHECK_THAT(imu_tk_error(dir, kAcc, "0.02 1 2\n", options),
               Catch::Contains("gyro.mat: line 1") && Catch::Contains("expected 4"));
    CHECK_THAT(imu_tk_error(dir, "0.02 1 2 3\n0.0301 1 2 3\n0.039 1 2 3\n0.049 1 2 3\n", kGyro, options),
               Catch::Contains("acc.mat: line 2") && Catch::Contains("same time stamps"));
    CHECK_THAT(imu_tk_error(dir, kAcc, "0.02 1 2 x\n", options),
               Catch::Contains("gyro.mat: line 1") && Catch::Contains("column 4 (z)"));
    CHECK_THAT(imu_tk_error(dir, "0.02 1 2 3\n0.04 1 2 3\n", "0.02 1 2 3\n0.04 1 2 3\n", options),
               Catch::Contains("gyro.mat: line 2") && Catch::Contains("a gap of about 1 missing sample"));
    CHECK_THAT(imu_tk_error(dir, "0.02 1 2 3\n0.02 1 2 3\n", "0.02 1 2 3\n0.02 1 2 3\n", options),
               Catch::Contains("gyro.mat: line 2") && Catch::Contains("times must increase"));
    CHECK_THAT(imu_tk_error(dir, kAcc + "0.059 1 2 3\n", kGyro, options),
               Catch::Contains("acc.mat") && Catch::Contains("5 rows against 4"));
    options.counts.gyro_weight = 0.0;
    CHECK_THROWS_AS(imu_tk_error(dir, kAcc, kGyro, options), std::invalid_argument);
  }
}

TEST_CASE("import imucal: columns by name, t = index / rate, deg/s and m/s^2 as increments, index gaps named", "[import][imucal]") {
  const TemporaryDirectory dir;
  const std::string header = "n_samples,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  write_text_file(dir.file("s.csv"), header + "0,10,0,0,0,0,9.81\n1,0,-20,0,1,0,9.81\n2,0,0,0,0,0,9.81\n");
  ImucalImportOptions options;
  options.rate_hz = 102.4;
  std::ostringstream out;
  const LoggerImportSummary summary = import_imucal(dir.file("s.csv"), options, out);
  CHECK(summary.rows == 3);
  const std::vector<ImuSample> rows = read_back(dir, out.str());
  REQUIRE(rows.size() == 3);
  const double dt = 1.0 / 102.4;
  CHECK(rows[1].t == Approx(dt).epsilon(kRoundOff));
  CHECK(rows[0].dtheta.x() == Approx(10 * units::kDeg * dt).epsilon(kRoundOff));
  CHECK(rows[1].dtheta.y() == Approx(-20 * units::kDeg * dt).epsilon(kRoundOff));
  CHECK(rows[1].dv.x() == Approx(dt).epsilon(kRoundOff));
  CHECK(rows[2].dv.z() == Approx(9.81 * dt).epsilon(kRoundOff));

  const auto error = [&](const std::string& content, ImucalImportOptions o) -> std::string {
    write_text_file(dir.file("bad.csv"), content);
    std::ostringstream sink;
    try {
      (void)import_imucal(dir.file("bad.csv"), o, sink);
    } catch (const io::InputError& e) {
      return e.what();
    }
    return "(no error)";
  };
  CHECK_THAT(error("n_samples,gyr_x,gyr_y,acc_x,acc_y,acc_z\n", options),
             Catch::Contains("bad.csv: line 1") && Catch::Contains("\"gyr_z\""));
  CHECK_THAT(error(header + "0,1,2,3,4,5,6\n3,1,2,3,4,5,6\n", options),
             Catch::Contains("bad.csv: line 3") && Catch::Contains("2 missing sample(s)"));
  CHECK_THAT(error(header + "0,1,2,3,4,5,6\n1,1,2,3,4,5\n", options),
             Catch::Contains("bad.csv: line 3") && Catch::Contains("expected 7"));
  CHECK_THAT(error(header + "0,1,2,3,4,nan,6\n", options), Catch::Contains("column 6 (acc_y)"));
  ImucalImportOptions gaps = options;
  gaps.allow_gaps = true;
  CHECK(error(header + "0,1,2,3,4,5,6\n3,1,2,3,4,5,6\n", gaps) == "(no error)");
}

TEST_CASE("import psins-imu: PSINS's .imu text file, counts times the header's scale factors", "[import][psins]") {
  const TemporaryDirectory dir;
  const std::string header =
      "% PSINS-format SIMU log file. (DO NOT EDIT!)\n% comment\n"
      "0.000000 0.000000 -90.600000 0.000000 0.000000 0.000000\n"
      "34.24604800 108.90966400 380.000 0.00000000 10.00000000 9.780327\n"
      "0.100000 0.100000 0.100000 125.000 125.000 125.000 \n";
  write_text_file(dir.file("a.imu"), header + "0 0 2 0 0 80\n-4 0 0 0 3 80\n");
  std::ostringstream out;
  PsinsImuHeader h;
  const LoggerImportSummary summary = import_psins_imu_file(dir.file("a.imu"), out, h);
  CHECK(summary.rows == 2);
  CHECK(h.latitude_deg == 34.246048);
  CHECK(h.interval == Approx(0.01).epsilon(kRoundOff));
  const std::vector<ImuSample> rows = read_back(dir, out.str());
  REQUIRE(rows.size() == 2);
  // imufile.m: t = t0 + k ts; gyro 0.1 arcsec a count, accelerometer 125 ug*s with the file's g.
  CHECK(rows[0].t == Approx(0.01).epsilon(kRoundOff));
  CHECK(rows[1].t == Approx(0.02).epsilon(kRoundOff));
  CHECK(rows[0].dtheta.z() == Approx(0.2 * units::kArcsec).epsilon(kRoundOff));
  CHECK(rows[1].dtheta.x() == Approx(-0.4 * units::kArcsec).epsilon(kRoundOff));
  CHECK(rows[0].dv.z() == Approx(80 * 125e-6 * 9.780327).epsilon(kRoundOff));
  CHECK(rows[1].dv.y() == Approx(3 * 125e-6 * 9.780327).epsilon(kRoundOff));

  write_text_file(dir.file("b.imu"), "% not it\n1 2 3\n");
  CHECK_THROWS_WITH(import_psins_imu_file(dir.file("b.imu"), out, h), Catch::Contains("b.imu: line 1") && Catch::Contains("PSINS"));
  write_text_file(dir.file("c.imu"), header + "0 0 2 0 0 80\n0 0 2 0 80\n");
  CHECK_THROWS_WITH(import_psins_imu_file(dir.file("c.imu"), out, h), Catch::Contains("c.imu: line 7") && Catch::Contains("expected 6"));
}

TEST_CASE("import: the real recordings of ../shared/data/real", "[import][real]") {
  const TemporaryDirectory dir;
  const auto acc = sinscal::test::real_recording(dir, "imutk_xsens", "xsens_acc.mat");
  const auto gyro = sinscal::test::real_recording(dir, "imutk_xsens", "xsens_gyro.mat");
  const auto imucal = sinscal::test::real_recording(dir, "imucal_ferraris", "example_ferraris_session.csv");
  const auto laser = sinscal::test::real_recording(dir, "psins_lasergyro", "lasergyro.imu");
  if (!acc || !gyro || !imucal || !laser) {
    WARN("../shared/data/real (or xz) is absent: skipped");
    return;
  }
  std::ostringstream out;
  ImuTkImportOptions tk;
  tk.rate_hz = 100.0;
  tk.keep_counts = true;
  const LoggerImportSummary xsens = import_imu_tk(*acc, *gyro, tk, out);
  // README: 51,175 rows each, t = 0.02984 ... 511.718 s, steps 0.0099 s once a second, 0.009 s every ten.
  CHECK(xsens.rows == 51175);
  CHECK(xsens.gaps == 0);
  CHECK(xsens.jitter_steps > 100);
  CHECK(xsens.shortest_step > 0.5 * 0.01);
  ImucalImportOptions cal;
  cal.rate_hz = 102.4;
  CHECK(import_imucal(*imucal, cal, out).rows == 10376);
  PsinsImuHeader h;
  const LoggerImportSummary psins = import_psins_imu_file(*laser, out, h);
  // README: 100 Hz, 1847 s.
  CHECK(h.interval == Approx(0.01).epsilon(kRoundOff));
  CHECK(psins.t_last - psins.t_first == Approx(1847).margin(1.0));
}

TEST_CASE("import rosbag: files that are not ROS 1 bags, or broken ones, are named", "[import][rosbag]") {
  // Bags written by ROS's own rosbag are read in tests/interop/test_import_rosbag_rosbag.py.
  const TemporaryDirectory dir;
  RosbagImportOptions options;
  options.topic = "/imu";
  std::ostringstream out;
  const auto error = [&](const std::string& bytes) -> std::string {
    write_text_file(dir.file("x.bag"), bytes);
    try {
      (void)import_rosbag(dir.file("x.bag"), options, out);
    } catch (const io::InputError& e) {
      return e.what();
    }
    return "(no error)";
  };
  CHECK_THAT(error("#ROSBAG V1.2\n"), Catch::Contains("x.bag") && Catch::Contains("format 2.0"));
  // A header length running past the end of the file.
  CHECK_THAT(error(std::string("#ROSBAG V2.0\n") + std::string("\xff\x00\x00\x00", 4) + "op="),
                   Catch::Contains("x.bag: record at byte 13") && Catch::Contains("beyond the end"));
  // One well-formed record without an "op" field.
  const std::string field = std::string("\x05\x00\x00\x00", 4) + "a=xyz";
  CHECK_THAT(error(std::string("#ROSBAG V2.0\n") + std::string("\x09\x00\x00\x00", 4) + field + std::string(4, '\0')),
             Catch::Contains("record at byte 13") && Catch::Contains("\"op\""));
  // No record on the topic.
  CHECK_THAT(error("#ROSBAG V2.0\n"), Catch::Contains("no connection on topic \"/imu\""));
}
