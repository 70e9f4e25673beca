// runs::compensate_imu_csv: the SPEC model exactly inverted row by row, dt from the time stamps, the
// first row's interval from the caller or the file.
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "../cli/run_command.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/runs/compensate.hpp"

using namespace sinscal;
using namespace sinscal::io;
using namespace sinscal::runs;
using sinscal::test::TemporaryDirectory;

namespace {

using sinscal::units::kPi;
using sinscal::units::kArcsec;
// measure_increment then compensate_increment on O(0.01-0.1) increments: an LU solve and a product
// of matrices near I, a few ulps of the increment (1e-17 to 1e-16 absolute).
constexpr double kRoundOff = 1e-15;

ImuParameters example_parameters() {
  ImuParameters p;
  p.gyro.bias = Vector3(1e-4, -2e-4, 3e-4);  // large, so a wrong dt would show
  p.gyro.scale_factor_error = Vector3(100e-6, -200e-6, 50e-6);
  p.gyro.installation << 0.0, -12.0, 18.0, 15.0, 0.0, -20.0, -10.0, 25.0, 0.0;
  p.gyro.installation *= kArcsec;
  p.accelerometer.bias = Vector3(5e-3, -4e-3, 6e-3);
  p.accelerometer.scale_factor_error = Vector3(-40e-6, 25e-6, 30e-6);
  p.accelerometer.installation << 0.0, 20.0, -15.0, -18.0, 0.0, 12.0, 22.0, -16.0, 0.0;
  p.accelerometer.installation *= kArcsec;
  return p;
}

// True increments of a few irregular intervals and the file the sensor model makes of them.
struct Recording {
  std::vector<ImuSample> truth;
  std::vector<double> dt;
  std::string csv;
};

Recording make_recording(const ImuParameters& p, double t0, const std::vector<double>& intervals) {
  Recording r;
  std::ostringstream out;
  ImuCsvWriter writer(out);
  double t = t0;
  for (std::size_t k = 0; k < intervals.size(); ++k) {
    t += intervals[k];
    ImuSample truth;
    truth.t = t;
    truth.dtheta = Vector3(0.01, -0.02, 0.005 * static_cast<double>(k)) * intervals[k] * 100.0;
    truth.dv = Vector3(0.001, 0.002, 0.098) * intervals[k] * 100.0;
    ImuSample raw = truth;
    raw.dtheta = measure_increment(p.gyro, truth.dtheta, intervals[k]);
    raw.dv = measure_increment(p.accelerometer, truth.dv, intervals[k]);
    writer.write(raw);
    r.truth.push_back(truth);
    r.dt.push_back(intervals[k]);
  }
  writer.flush();
  r.csv = out.str();
  return r;
}

std::vector<ImuSample> read_all(const std::string& csv, const TemporaryDirectory& dir) {
  sinscal::test::write_text_file(dir.path() / "out.csv", csv);
  ImuCsvReader reader(dir.file("out.csv"), TimeSeriesOptions{std::nullopt, 1e300});
  std::vector<ImuSample> samples;
  ImuSample s;
  while (reader.next(s)) samples.push_back(s);
  return samples;
}

}  // namespace

TEST_CASE("compensate_imu_csv returns the true increments, dt from the time stamps", "[compensate]") {
  const TemporaryDirectory dir;
  const ImuParameters p = example_parameters();
  const std::vector<double> intervals = {0.01, 0.01, 0.01, 0.01, 0.01, 0.01};
  const Recording r = make_recording(p, 5.0, intervals);
  sinscal::test::write_text_file(dir.path() / "imu.csv", r.csv);

  std::ostringstream out;
  const CompensationSummary summary = compensate_imu_csv(dir.file("imu.csv"), p, out);
  CHECK(summary.samples == intervals.size());
  CHECK(summary.t_first == r.truth.front().t);
  CHECK(summary.t_last == r.truth.back().t);
  CHECK(summary.first_interval == Approx(0.01).epsilon(1e-12));  // the file's first interval
  const std::vector<ImuSample> compensated = read_all(out.str(), dir);
  REQUIRE(compensated.size() == r.truth.size());
  for (std::size_t k = 0; k < compensated.size(); ++k) {
    CHECK(compensated[k].t == r.truth[k].t);
    CHECK((compensated[k].dtheta - r.truth[k].dtheta).cwiseAbs().maxCoeff() < kRoundOff);
    CHECK((compensated[k].dv - r.truth[k].dv).cwiseAbs().maxCoeff() < kRoundOff);
  }
}

TEST_CASE("compensate_imu_csv: the first row's interval and gaps", "[compensate]") {
  const TemporaryDirectory dir;
  const ImuParameters p = example_parameters();

  SECTION("a given first interval is used for the first row") {
    const Recording r = make_recording(p, 0.0, {0.02, 0.01, 0.01});
    sinscal::test::write_text_file(dir.path() / "imu.csv", r.csv);
    CompensationOptions options;
    options.first_interval = 0.02;
    options.time.nominal_interval = 0.01;
    std::ostringstream out;
    (void)compensate_imu_csv(dir.file("imu.csv"), p, out, options);
    const std::vector<ImuSample> c = read_all(out.str(), dir);
    CHECK((c[0].dtheta - r.truth[0].dtheta).cwiseAbs().maxCoeff() < kRoundOff);
    // Without it the file's first interval (0.01) would take away half the bias too little.
    std::ostringstream wrong;
    (void)compensate_imu_csv(dir.file("imu.csv"), p, wrong, CompensationOptions{{0.01, 0.01}, std::nullopt});
    CHECK((read_all(wrong.str(), dir)[0].dtheta - r.truth[0].dtheta).cwiseAbs().maxCoeff() > 1e-7);
  }
  SECTION("with gaps allowed every row uses its own interval") {
    const Recording r = make_recording(p, 0.0, {0.01, 0.01, 0.03, 0.01});
    sinscal::test::write_text_file(dir.path() / "imu.csv", r.csv);
    CompensationOptions options;
    options.time.gap_tolerance = 1e300;
    std::ostringstream out;
    (void)compensate_imu_csv(dir.file("imu.csv"), p, out, options);
    const std::vector<ImuSample> c = read_all(out.str(), dir);
    CHECK((c[2].dtheta - r.truth[2].dtheta).cwiseAbs().maxCoeff() < kRoundOff);
    CHECK((c[2].dv - r.truth[2].dv).cwiseAbs().maxCoeff() < kRoundOff);
  }
  SECTION("a gap is an input error by default") {
    const Recording r = make_recording(p, 0.0, {0.01, 0.01, 0.03, 0.01});
    sinscal::test::write_text_file(dir.path() / "imu.csv", r.csv);
    std::ostringstream out;
    CHECK_THROWS_WITH(compensate_imu_csv(dir.file("imu.csv"), p, out),
                      Catch::Contains("imu.csv: line 4") && Catch::Contains("nominal step"));
  }
  SECTION("one row needs a given interval") {
    const Recording r = make_recording(p, 0.0, {0.01});
    sinscal::test::write_text_file(dir.path() / "imu.csv", r.csv);
    std::ostringstream out;
    CHECK_THROWS_AS(compensate_imu_csv(dir.file("imu.csv"), p, out), InputError);
    CompensationOptions options;
    options.first_interval = 0.01;
    std::ostringstream ok;
    CHECK(compensate_imu_csv(dir.file("imu.csv"), p, ok, options).samples == 1);
  }
  SECTION("a header without rows is an input error") {
    sinscal::test::write_text_file(dir.path() / "imu.csv", std::string(kImuCsvHeader) + "\n");
    std::ostringstream out;
    CHECK_THROWS_WITH(compensate_imu_csv(dir.file("imu.csv"), p, out), Catch::Contains("no data rows"));
  }
  SECTION("a bad row is the reader's input error") {
    sinscal::test::write_text_file(dir.path() / "imu.csv",
                                   std::string(kImuCsvHeader) + "\n0.01,0,0,0,0,0,9.8\n0.02,0,x,0,0,0,9.8\n");
    std::ostringstream out;
    CHECK_THROWS_WITH(compensate_imu_csv(dir.file("imu.csv"), p, out), Catch::Contains("imu.csv: line 3"));
  }
}
