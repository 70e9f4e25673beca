// Usage errors of every command exit with status 2 (docs/formats.md section 7): an unknown option, a
// missing argument, an option's value that is malformed or out of range, and options that do not go
// together, whether CLI11 finds them while parsing or the command after parsing (io::UsageError).
// Bad input files stay status 1 (test_bad_input_catalogue.cpp). Each case writes nothing.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"

using sinscal::test::CommandResult;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {

const std::string kExe = SINSCAL_EXE;

struct UsageCase {
  std::vector<std::string> args;  // after the executable; "@/name" is a file in the test's folder
  std::string message;            // a part of the message on stderr that names the option
};

// The inputs the cases name: present and well-formed enough that only the usage is wrong.
void write_inputs(const TemporaryDirectory& dir) {
  write_text_file(dir.path() / "imu.csv",
                  "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n0.01,0,0,0,0,0,0.098\n0.02,0,0,0,0,0,0.098\n");
  write_text_file(dir.path() / "acc.txt", "0 0 0 1\n");
  write_text_file(dir.path() / "gyro.txt", "0 0 0 0\n");
  write_text_file(dir.path() / "result.json", "{}\n");
  write_text_file(dir.path() / "run.json", "{}\n");
}

std::vector<std::string> expand(const std::vector<std::string>& args, const TemporaryDirectory& dir) {
  std::vector<std::string> argv{kExe};
  for (const std::string& a : args) argv.push_back(a.rfind("@/", 0) == 0 ? dir.file(a.substr(2)) : a);
  return argv;
}

void check_usage_errors(const std::vector<UsageCase>& cases) {
  const TemporaryDirectory dir;
  write_inputs(dir);
  const std::vector<std::string> inputs = dir.entries();
  for (const UsageCase& c : cases) {
    const CommandResult r = run_command(expand(c.args, dir));
    INFO(r.describe());
    CHECK(r.exit_status == 2);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK(dir.entries() == inputs);  // nothing written
  }
}

}  // namespace

TEST_CASE("usage errors: the executable", "[cli][usage]") {
  check_usage_errors({{{}, "A subcommand is required"},
                      {{"calibrat"}, "unknown command \"calibrat\""},
                      {{"--bogus"}, "A subcommand is required"}});
}

TEST_CASE("usage errors: simulate", "[cli][usage]") {
  check_usage_errors({
      {{"simulate", "short", "--imu", "navigation_grade", "--out", "@/s", "--bogus"}, "--bogus"},
      {{"simulate", "short", "--imu", "navigation_grade"}, "--out is required"},
      {{"simulate", "short", "--imu", "navigation_grade", "--out", "@/s", "--seed", "abc"}, "--seed"},
      {{"simulate", "short", "--imu", "navigation_grade", "--out", "@/s", "--imu-units",
        "gyro=deg/s,accelerometer=g", "--clock-jitter", "5 kg"},
       "--clock-jitter"},
      {{"simulate", "short", "--imu", "navigation_grade", "--out", "@/s", "--clock-jitter", "1 ms"}, "--clock-jitter"},
  });
}

TEST_CASE("usage errors: calibrate", "[cli][usage]") {
  check_usage_errors({
      {{"calibrate", "@/run.json", "--out", "@/r.json", "--bogus"}, "--bogus"},
      {{"calibrate", "@/run.json"}, "--out is required"},
      {{"calibrate", "@/run.json", "--out", "@/r.json", "--observe", "attitude"}, "--observe"},
      {{"calibrate", "@/run.json", "--out", "@/r.json", "--terms", "size"}, "--terms"},
  });
}

TEST_CASE("usage errors: observability", "[cli][usage]") {
  check_usage_errors({
      {{"observability", "imupos19", "--bogus"}, "--bogus"},
      {{"observability"}, "sequence is required"},
      {{"observability", "imupos19", "--rank-safety", "-1"}, "--rank-safety"},
      {{"observability", "imupos19", "--program-sigma-deg", "0.001"}, "--program-sigma-deg"},
  });
}

TEST_CASE("usage errors: navigate, decompose, export, report", "[cli][usage]") {
  check_usage_errors({
      {{"navigate", "@/result.json", "--bogus"}, "--bogus"},
      {{"navigate"}, "is required"},
      {{"navigate", "@/result.json", "--hours", "abc"}, "--hours"},
      {{"navigate", "@/result.json", "--latitude", "95"}, "--latitude"},
      {{"decompose", "@/result.json", "--bogus"}, "--bogus"},
      {{"decompose"}, "is required"},
      {{"export", "@/result.json", "--format", "json", "--bogus"}, "--bogus"},
      {{"export", "@/result.json"}, "--format is required"},
      {{"export", "@/result.json", "--format", "yaml"}, "--format"},
      {{"export", "@/result.json", "--format", "json", "--temperature", "abc"}, "--temperature"},
      {{"report", "@/result.json", "--out", "@/r.html", "--bogus"}, "--bogus"},
      {{"report", "@/result.json"}, "--out is required"},
      {{"report", "@/result.json", "--out", "@/r.html", "--hours", "-3"}, "--hours"},
  });
}

TEST_CASE("usage errors: compensate, campaign", "[cli][usage]") {
  check_usage_errors({
      {{"compensate", "@/run.json", "--params", "@/result.json", "--out", "@/c", "--bogus"}, "--bogus"},
      {{"compensate", "@/run.json", "--out", "@/c"}, "--params is required"},
      {{"campaign", "@/result.json", "--out", "@/m.json", "--bogus"}, "--bogus"},
      {{"campaign", "--out", "@/m.json"}, "is required"},
      {{"campaign", "@/result.json", "--out", "@/m.json", "--degree", "9"}, "--degree"},
  });
}

TEST_CASE("usage errors: import", "[cli][usage]") {
  check_usage_errors({
      {{"import", "psins", "@/acc.txt", "--out", "@/i.csv", "--bogus"}, "--bogus"},
      {{"import", "psins", "@/acc.txt"}, "--out is required"},
      {{"import", "xsens", "@/acc.txt", "--out", "@/i.csv"}, "format"},
      {{"import", "imu_tk", "@/acc.txt", "--out", "@/i.csv", "--count-weight", "gyro=1 rad/s,accelerometer=1 m/s^2"},
       "expected two files"},
      {{"import", "imu_tk", "@/acc.txt", "@/gyro.txt", "--out", "@/i.csv", "--count-weight", "gyro=1 kg"},
       "--count-weight"},
      {{"import", "imu_tk", "@/acc.txt", "@/gyro.txt", "--out", "@/i.csv", "--count-weight",
        "gyro=1 rad/s,accelerometer=1 m/s^2", "--count-zero", "zero"},
       "--count-zero"},
      {{"import", "psins", "@/acc.txt", "@/gyro.txt", "--out", "@/i.csv"}, "psins: expected one file"},
      {{"import", "imucal", "@/acc.txt", "--out", "@/i.csv", "--manifest", "@/m.json"}, "--manifest: expected --site"},
      {{"import", "imucal", "@/acc.txt", "--out", "@/i.csv", "--manifest", "@/m.json", "--site", "north"}, "--site"},
      {{"import", "imucal", "@/acc.txt", "--out", "@/i.csv", "--manifest", "@/m.json", "--site", "95,10,0"},
       "latitude"},
  });
}

TEST_CASE("usage errors: noise", "[cli][usage]") {
  check_usage_errors({
      {{"noise", "@/imu.csv", "--bogus"}, "--bogus"},
      {{"noise"}, "input is required"},
      {{"noise", "@/imu.csv", "--still-level", "fast"}, "--still-level"},
      {{"noise", "@/imu.csv", "--accel-still-level", "1 deg"}, "--accel-still-level"},
      {{"noise", "@/imu.csv", "--min-dwell", "-2 s"}, "--min-dwell"},
  });
}

TEST_CASE("usage errors: design", "[cli][usage]") {
  check_usage_errors({
      {{"design", "--duration", "10 min", "--out", "@/d.json", "--bogus"}, "--bogus"},
      {{"design", "--out", "@/d.json"}, "--duration is required"},
      {{"design", "--duration", "40 parsecs", "--out", "@/d.json"}, "--duration"},
      {{"design", "--duration", "-5 min", "--out", "@/d.json"}, "--duration"},
      {{"design", "--duration", "10 min", "--out", "@/d.json", "--frontier", "soon"}, "--frontier"},
      {{"design", "--duration", "10 min", "--out", "@/d.json", "--evaluations", "0"}, "--evaluations"},
      {{"design", "--duration", "10 min", "--out", "@/d.json", "--program-sigma-deg", "0.001"}, "--program-sigma-deg"},
  });
}
