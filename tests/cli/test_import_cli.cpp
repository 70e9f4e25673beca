// sinscal import psins, run as a process: a PSINS array of a simulated run converts into the same
// imu.csv rows; bad rows exit 1 naming the line and leave nothing behind; usage errors exit 2.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"

using namespace sinscal;
using test::CommandResult;
using test::read_text_file;
using test::run_command;
using test::TemporaryDirectory;
using test::write_text_file;

namespace {
const std::string kExe = SINSCAL_EXE;
const std::string kRoot = SINSCAL_SOURCE_DIR;
const std::string kShort = kRoot + "/data/sequences/short.json";
const std::string kNavigation = kRoot + "/data/imus/navigation_grade.json";
}  // namespace

TEST_CASE("import psins: a run written as PSINS [wm vm t] rows comes back as the same imu.csv", "[cli][import]") {
  const TemporaryDirectory dir;
  const std::string sim = dir.file("sim");
  const CommandResult simulated =
      run_command({kExe, "simulate", kShort, "--imu", kNavigation, "--out", sim, "--seed", "5", "--quiet"});
  REQUIRE(simulated.exit_status == 0);

  // The run as a PSINS text array (shortest round-trip numbers) and as a PSINS binfile.
  io::ImuCsvReader reader(sim + "/imu.csv");
  std::ofstream text(dir.path() / "imu.txt");
  std::ofstream binary(dir.path() / "imu.bin", std::ios::binary);
  text << "% imu = [wm vm t]\n";
  ImuSample s;
  while (reader.next(s)) {
    const double row[7] = {s.dtheta.x(), s.dtheta.y(), s.dtheta.z(), s.dv.x(), s.dv.y(), s.dv.z(), s.t};
    std::string line;
    for (int c = 0; c < 7; ++c) {
      if (c > 0) line += "\t";
      io::append_double(line, row[c]);
    }
    text << line << "\n";
    binary.write(reinterpret_cast<const char*>(row), sizeof(row));
  }
  text.close();
  binary.close();

  const CommandResult from_text =
      run_command({kExe, "import", "psins", dir.file("imu.txt"), "--out", dir.file("text.csv"), "--rate-hz", "100"});
  INFO(from_text.describe());
  REQUIRE(from_text.exit_status == 0);
  CHECK_THAT(from_text.out, Catch::Contains("26400 rows"));
  CHECK(read_text_file(dir.file("text.csv")) == read_text_file(sim + "/imu.csv"));

  const CommandResult from_binary =
      run_command({kExe, "import", "psins", dir.file("imu.bin"), "--binary", "--out", dir.file("binary.csv")});
  INFO(from_binary.describe());
  REQUIRE(from_binary.exit_status == 0);
  CHECK(read_text_file(dir.file("binary.csv")) == read_text_file(sim + "/imu.csv"));
}

TEST_CASE("import psins: bad rows exit 1 naming the line, nothing written, usage errors exit 2", "[cli][import]") {
  const TemporaryDirectory dir;
  write_text_file(dir.path() / "bad.txt", "0 0 0 0 0 0.098 0.01\n0 0 0 0 0 0.098 0.02\n0 0 0 0 0 x 0.03\n");
  const CommandResult bad = run_command({kExe, "import", "psins", dir.file("bad.txt"), "--out", dir.file("imu.csv")});
  CHECK(bad.exit_status == 1);
  CHECK_THAT(bad.err, Catch::Contains("bad.txt: line 3") && Catch::Contains("field 6: expected a number, got \"x\""));
  CHECK(dir.entries() == std::vector<std::string>{"bad.txt"});  // no imu.csv, no temporary

  CHECK(run_command({kExe, "import", "kalibr", dir.file("bad.txt"), "--out", dir.file("imu.csv")}).exit_status == 2);
  CHECK(run_command({kExe, "import", "psins", dir.file("bad.txt")}).exit_status == 2);
  CHECK(run_command({kExe, "import", "psins", dir.file("bad.txt"), "--out", dir.file("imu.csv"), "--rate-hz", "-5"})
            .exit_status == 2);
}

TEST_CASE("import psins --binary: a binfile32 (float32) run is detected, rebuilt on its time grid, and refused as "
          "float64 with the hint", "[cli][import]") {
  const TemporaryDirectory dir;
  const std::string sim = dir.file("sim");
  REQUIRE(run_command({kExe, "simulate", kShort, "--imu", kNavigation, "--out", sim, "--seed", "5", "--quiet"})
              .exit_status == 0);
  // The run as PSINS binfile32 writes it: fwrite(fid, imu', 'float').
  std::vector<ImuSample> original;
  {
    io::ImuCsvReader reader(sim + "/imu.csv");
    std::ofstream binary(dir.path() / "imu32.bin", std::ios::binary);
    ImuSample s;
    while (reader.next(s)) {
      original.push_back(s);
      const float row[7] = {static_cast<float>(s.dtheta.x()), static_cast<float>(s.dtheta.y()),
                            static_cast<float>(s.dtheta.z()), static_cast<float>(s.dv.x()),
                            static_cast<float>(s.dv.y()), static_cast<float>(s.dv.z()),
                            static_cast<float>(s.t)};
      binary.write(reinterpret_cast<const char*>(row), sizeof(row));
    }
  }
  const CommandResult detected = run_command({kExe, "import", "psins", dir.file("imu32.bin"), "--binary", "--out",
                                              dir.file("imu.csv"), "--rate", "100", "--rebuild-time"});
  INFO(detected.describe());
  REQUIRE(detected.exit_status == 0);
  CHECK_THAT(detected.out, Catch::Contains("26400 rows") && Catch::Contains("read as float32") &&
                               Catch::Contains("as float64") && Catch::Contains("time stamps rebuilt"));
  io::ImuCsvReader reader(dir.file("imu.csv"));
  ImuSample s;
  std::size_t k = 0;
  while (reader.next(s)) {
    REQUIRE(k < original.size());
    CHECK(s.t == original[k].t);  // the simulator's grid k / 100 Hz exactly
    CHECK(s.dv.z() == static_cast<double>(static_cast<float>(original[k].dv.z())));
    ++k;
  }
  CHECK(k == original.size());

  for (const std::vector<std::string>& wrong :
       {std::vector<std::string>{"--float64"}, {"--precision", "64"}, {"--precision", "64", "--allow-gaps"}}) {
    std::vector<std::string> args = {kExe, "import", "psins", dir.file("imu32.bin"), "--out", dir.file("bad.csv")};
    args.insert(args.end(), wrong.begin(), wrong.end());
    const CommandResult refused = run_command(args);
    INFO(refused.describe());
    CHECK(refused.exit_status == 1);
    CHECK_THAT(refused.err, Catch::Contains("imu32.bin: record") && Catch::Contains("try --precision 32"));
  }
  CHECK_FALSE(std::filesystem::exists(dir.file("bad.csv")));
  // Usage: rebuilding needs the rate; one precision at a time.
  CHECK(run_command({kExe, "import", "psins", dir.file("imu32.bin"), "--binary", "--rebuild-time", "--out",
                     dir.file("x.csv")})
            .exit_status == 2);
  CHECK(run_command({kExe, "import", "psins", dir.file("imu32.bin"), "--float32", "--float64", "--out",
                     dir.file("x.csv")})
            .exit_status == 2);
  CHECK(run_command({kExe, "import", "psins", dir.file("imu32.bin"), "--precision", "16", "--out", dir.file("x.csv")})
            .exit_status == 2);
}

TEST_CASE("import psins --manifest: the run manifest is written beside imu.csv with the site and the rate",
          "[cli][import]") {
  const TemporaryDirectory dir;
  write_text_file(dir.path() / "imu.txt", "0 0 0 0 0 0.098 0.01\n0 0 0 0 0 0.098 0.02\n0 0 0 0 0 0.098 0.03\n");
  std::filesystem::create_directories(dir.path() / "ps");
  const CommandResult imported =
      run_command({kExe, "import", "psins", dir.file("imu.txt"), "--rate-hz", "100", "--out", dir.file("ps/imu.csv"),
                   "--manifest", dir.file("ps/run.json"), "--site", "45.75,126.63,150"});
  INFO(imported.describe());
  REQUIRE(imported.exit_status == 0);
  CHECK_THAT(imported.out, Catch::Contains("manifest " + dir.file("ps/run.json")));
  const nlohmann::json m = nlohmann::json::parse(read_text_file(dir.file("ps/run.json")));
  CHECK(m["imu"] == "imu.csv");
  CHECK(m["reference_kind"] == "none");
  CHECK(m["rate_hz"] == 100.0);
  CHECK(m["site"]["latitude_deg"] == 45.75);
  CHECK(m["site"]["height_m"] == 150.0);
  // The psins array records no site: --manifest needs --site, and nothing is written without it.
  const CommandResult no_site = run_command(
      {kExe, "import", "psins", dir.file("imu.txt"), "--out", dir.file("b.csv"), "--manifest", dir.file("b.json")});
  CHECK(no_site.exit_status == 2);  // a usage error, as for the other formats
  CHECK_THAT(no_site.err, Catch::Contains("--manifest: expected --site"));
  CHECK_FALSE(std::filesystem::exists(dir.file("b.csv")));
  CHECK_FALSE(std::filesystem::exists(dir.file("b.json")));
}

TEST_CASE("import: an option of another format is a usage error naming the option and the format", "[cli][import]") {
  const TemporaryDirectory dir;
  write_text_file(dir.path() / "in.txt", "0 0 0 0 0 0.098 0.01\n");
  struct Wrong {
    std::string format;
    std::vector<std::string> args;  // the format's own options, then the wrong one
    std::string option;             // the option the message must name
  };
  const std::vector<Wrong> wrong = {
      {"imucal", {"--rate-hz", "100", "--binary"}, "--binary"},
      {"imu_tk", {"--float32"}, "--float32"},
      {"rosbag", {"--topic", "/imu", "--rate-hz", "100", "--rebuild-time"}, "--rebuild-time"},
      {"psins", {"--keep-counts"}, "--keep-counts"},
      {"psins", {"--topic", "/imu"}, "--topic"},
      {"psins-imu", {"--allow-gaps"}, "--allow-gaps"},
      {"psins-imu", {"--rate-hz", "100"}, "--rate-hz"},
      {"imucal", {"--rate-hz", "100", "--count-zero", "32768"}, "--count-zero"},
  };
  for (const Wrong& w : wrong) {
    std::vector<std::string> command = {kExe, "import", w.format, dir.file("in.txt")};
    if (w.format == "imu_tk") command.push_back(dir.file("in.txt"));
    command.insert(command.end(), w.args.begin(), w.args.end());
    command.insert(command.end(), {"--out", dir.file("imu.csv")});
    const CommandResult refused = run_command(command);
    INFO(refused.describe());
    CHECK(refused.exit_status == 2);
    CHECK_THAT(refused.err, Catch::Contains(w.option + " does not apply to the " + w.format + " format"));
  }
  // --site and --gravity are the manifest's.
  const CommandResult site = run_command(
      {kExe, "import", "psins", dir.file("in.txt"), "--out", dir.file("imu.csv"), "--site", "45,126,150"});
  CHECK(site.exit_status == 2);
  CHECK_THAT(site.err, Catch::Contains("--site is the manifest's"));
  CHECK(dir.entries() == std::vector<std::string>{"in.txt"});  // nothing written
}

TEST_CASE("import without --rate-hz: the manifest's rate_hz is the import's nominal step, not the first step",
          "[cli][import]") {
  // A host clock: the first step 0.01005 s, then 0.01 s (the median of the steps, the import's nominal).
  constexpr double kFirstStep = 0.01005;  // within psins's 1 % step check
  constexpr double kStep = 0.01;
  constexpr double kRateTolerance = 1e-9;  // [Hz] the median of differences of rounded time stamps
  const TemporaryDirectory dir;
  std::string imu_tk;
  std::string psins;
  double t = 0.03;
  for (int k = 0; k < 50; ++k) {
    imu_tk += io::format_double(t) + " 32768 32768 36428\n";
    psins += "0 0 0 0 0 0.098 " + io::format_double(t) + "\n";
    t += k == 0 ? kFirstStep : kStep;
  }
  write_text_file(dir.path() / "acc.mat", imu_tk);
  write_text_file(dir.path() / "gyro.mat", imu_tk);
  write_text_file(dir.path() / "imu.txt", psins);
  const std::vector<std::vector<std::string>> imports = {
      {kExe, "import", "imu_tk", dir.file("acc.mat"), dir.file("gyro.mat"), "--count-weight",
       "gyro=1.6e-4 rad/s,accelerometer=2.68e-3 m/s^2", "--count-zero", "32768", "--out", dir.file("tk.csv"),
       "--manifest", dir.file("tk.json"), "--site", "45.4,11.9,20", "--quiet"},
      {kExe, "import", "psins", dir.file("imu.txt"), "--out", dir.file("ps.csv"), "--manifest", dir.file("ps.json"),
       "--site", "45.4,11.9,20", "--quiet"},
  };
  for (const std::vector<std::string>& command : imports) {
    const CommandResult imported = run_command(command);
    INFO(imported.describe());
    REQUIRE(imported.exit_status == 0);
    const nlohmann::json m = nlohmann::json::parse(read_text_file(command[command.size() - 4]));
    REQUIRE(m.contains("rate_hz"));
    CHECK(std::abs(m["rate_hz"].get<double>() - 1.0 / kStep) < kRateTolerance);
  }
}
