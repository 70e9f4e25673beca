// The bad-input catalogue (docs/trust.md): malformed inputs for every command, each run
// through the real executable, each checked against the whole error contract of docs/formats.md section 6:
//   - exit status 1 for bad input, 2 for bad usage; never a signal (a crash, a sanitizer abort);
//   - ONE message on stderr: for bad input exactly one line "sinscal: error: FILE: WHERE: WHAT",
//     and the case checks the three parts (the file as given, the line or JSON path, what was
//     expected); for bad usage CLI11's message (at most two lines) naming the option;
//   - nothing left behind: the case's input and output folders hold afterwards exactly the files
//     (names and bytes) they held before, so no result, no partial output, no temporary.
// Every case is one defect applied to a valid workspace (a 12 s simulated run, a sequence, a
// parameter file, an IMU spec, a config) that the commands accept: the test runs the valid
// workspace first, so a case fails only for its own defect.
//
// `tests_cli "[.print_catalogue]"` prints the catalogue with the actual messages (docs/trust.md).
#include <unistd.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "run_command.hpp"

using sinscal::test::CommandResult;
using sinscal::test::read_text_file;
using sinscal::test::run_command;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;
namespace fs = std::filesystem;

namespace {

const std::string kExe = SINSCAL_EXE;
const std::string kSource = SINSCAL_SOURCE_DIR;
const std::string kNavigationImu = kSource + "/data/imus/navigation_grade.json";
const std::string kExampleParams = kSource + "/data/params/navigation_grade_example.json";

// CLI11 usage messages: the message and "Run with --help for more information.".
constexpr std::size_t kMaxUsageLines = 2;
// A line longer than the CSV readers accept (kMaxCsvLineLength = 1 MiB): 3 MB.
constexpr std::size_t kLongLineBytes = 3'000'000;

// 12 s at 100 Hz (1200 IMU rows): a dwell, a body-axis turn and a navigation-axis turn with a
// trapezoidal profile, a dwell. Valid for simulate and observability, and its simulated run for
// calibrate and compensate.
const char* const kSequence = R"({
  "site": {"latitude_deg": 45.75, "longitude_deg": 126.63, "height_m": 150.0, "gravity_mps2": null},
  "rate_hz": 100,
  "initial_attitude": {"q_n_b": [1, 0, 0, 0]},
  "steps": [ {"dwell_s": 1},
             {"rotate": {"axis": "x", "frame": "body", "angle_deg": 90, "rate_dps": 10}},
             {"rotate": {"axis": "z", "frame": "navigation", "angle_deg": 90, "rate_dps": 90, "accel_dps2": 180}},
             {"dwell_s": 1} ] }
)";

// A run for the program reference (rests of 5 s, longer than the rest detection's 2 s): a dwell, a
// body-axis turn, a dwell, a navigation-axis turn, a dwell (21 s); its program is the sequence.
const char* const kProgramSequence = R"({
  "site": {"latitude_deg": 45.75, "longitude_deg": 126.63, "height_m": 150.0, "gravity_mps2": null},
  "rate_hz": 100,
  "steps": [ {"dwell_s": 5},
             {"rotate": {"axis": "x", "frame": "body", "angle_deg": 90, "rate_dps": 30}},
             {"dwell_s": 5},
             {"rotate": {"axis": "z", "frame": "navigation", "angle_deg": 90, "rate_dps": 30}},
             {"dwell_s": 5} ] }
)";

const char* const kConfig = R"json({"filter_rate_hz": 10, "passes": {"max": 2},
  "noise": {"gyro_arw": "0.001 deg/sqrt(h)", "attitude_observation": "2 arcsec"}}
)json";

// A turntable geometry for the gimbal-angle reference.
const char* const kGimbalConfig = R"json({"turntable": {"axes": {"outer": "z", "middle": "x", "inner": "y"},
  "azimuth": "10 deg"}, "passes": {"max": 2}}
)json";

// ---- text surgery on the valid files ----

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    lines.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  return text;
}

/// Replaces line `number` (1 = header) of a CSV text.
std::string with_line(const std::string& text, std::size_t number, const std::string& line) {
  std::vector<std::string> lines = split_lines(text);
  lines.at(number - 1) = line;
  return join_lines(lines);
}

std::string without_line(const std::string& text, std::size_t number) {
  std::vector<std::string> lines = split_lines(text);
  lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(number - 1));
  return join_lines(lines);
}

std::string first_lines(const std::string& text, std::size_t count) {
  std::vector<std::string> lines = split_lines(text);
  lines.resize(count);
  return join_lines(lines);
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = line.find(',', begin);
    fields.push_back(line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (comma == std::string::npos) return fields;
    begin = comma + 1;
  }
}

std::string join_fields(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) line += (i ? "," : "") + fields[i];
  return line;
}

/// Sets field `column` (1-based) of line `number` of a CSV text.
std::string with_field(const std::string& text, std::size_t number, std::size_t column, const std::string& value) {
  std::vector<std::string> fields = split_fields(split_lines(text).at(number - 1));
  fields.at(column - 1) = value;
  return with_line(text, number, join_fields(fields));
}

std::string field(const std::string& text, std::size_t number, std::size_t column) {
  return split_fields(split_lines(text).at(number - 1)).at(column - 1);
}

/// Replaces the first occurrence of `from` (which must be there).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("catalogue: \"" + from + "\" not in the valid file");
  return text.replace(at, from.size(), to);
}

std::string binary_bytes() {
  std::string bytes;
  for (int i = 0; i < 256; ++i) bytes += static_cast<char>((i * 37 + 11) & 0xff);
  bytes[3] = '\0';
  return bytes;
}

// ---- the workspace and the case folders ----

/// The valid inputs, made once per test case (a simulated run of kSequence, seed 7).
struct Workspace {
  TemporaryDirectory root{"sinscal_catalogue"};
  std::string imu;        // imu.csv text
  std::string reference;  // reference.csv text
  std::string manifest;   // run.json text
  std::string truth;      // truth.json text (a valid parameter file)
  std::string gimbal_reference;  // reference.csv of the same run as gimbal angles (kGimbalConfig)
  std::string gimbal_manifest;   // its run.json (reference_kind "gimbal_angles")
  std::string program_imu;       // imu.csv of kProgramSequence's run
  std::string program_manifest;  // its run.json with the program as the reference (program.json)

  Workspace() {
    write_text_file(root.file("sequence.json"), kSequence);
    const CommandResult sim = run_command({kExe, "simulate", root.file("sequence.json"), "--imu", kNavigationImu,
                                           "--out", root.file("run"), "--seed", "7", "--quiet"});
    if (sim.exit_status != 0) throw std::runtime_error("catalogue workspace: simulate failed\n" + sim.describe());
    imu = read_text_file(root.file("run/imu.csv"));
    reference = read_text_file(root.file("run/reference.csv"));
    manifest = read_text_file(root.file("run/run.json"));
    truth = read_text_file(root.file("run/truth.json"));
    write_text_file(root.file("gimbal.json"), kGimbalConfig);
    const CommandResult gimbal = run_command({kExe, "simulate", root.file("sequence.json"), "--imu", kNavigationImu,
                                              "--out", root.file("gimbal"), "--seed", "7", "--quiet", "--gimbal-angles",
                                              root.file("gimbal.json")});
    if (gimbal.exit_status != 0) throw std::runtime_error("catalogue workspace: simulate --gimbal-angles failed\n" + gimbal.describe());
    gimbal_reference = read_text_file(root.file("gimbal/reference.csv"));
    gimbal_manifest = read_text_file(root.file("gimbal/run.json"));
    write_text_file(root.file("program.json"), kProgramSequence);
    const CommandResult program = run_command({kExe, "simulate", root.file("program.json"), "--imu",
                                               kNavigationImu, "--out", root.file("program"), "--seed", "7", "--quiet"});
    if (program.exit_status != 0) throw std::runtime_error("catalogue workspace: simulate (program) failed\n" + program.describe());
    program_imu = read_text_file(root.file("program/imu.csv"));
    program_manifest = replaced(replaced(read_text_file(root.file("program/run.json")), "\"reference\": \"reference.csv\"",
                                         "\"program\": \"program.json\""),
                                "\"quaternion\"", "\"program\"");
    write_text_file(root.file("program/run.json"), program_manifest);
    write_text_file(root.file("program/program.json"), kProgramSequence);
  }
};

/// A fresh folder for one case: in/ for its inputs, out/ for the outputs it must not leave.
class CaseFolder {
 public:
  CaseFolder(const Workspace& workspace, const fs::path& path) : workspace_(workspace), path_(path) {
    fs::create_directories(path_ / "in");
    fs::create_directories(path_ / "out");
  }
  const Workspace& workspace() const { return workspace_; }
  const fs::path& path() const { return path_; }
  std::string in(const std::string& name) const { return (path_ / "in" / name).string(); }
  std::string out(const std::string& name) const { return (path_ / "out" / name).string(); }

  /// Writes an input file; returns its path.
  std::string input(const std::string& name, const std::string& content) const {
    write_text_file(in(name), content);
    return in(name);
  }
  /// A directory where an input file is expected; returns its path.
  std::string directory(const std::string& name) const {
    fs::create_directories(in(name));
    return in(name);
  }
  /// The valid run (run.json, imu.csv, reference.csv) in in/, with the given data texts; returns
  /// the path of run.json.
  std::string run(const std::string& imu, const std::string& reference) const {
    input("imu.csv", imu);
    input("reference.csv", reference);
    return input("run.json", workspace_.manifest);
  }
  std::string run_with_imu(const std::string& imu) const { return run(imu, workspace_.reference); }
  std::string run_with_reference(const std::string& reference) const { return run(workspace_.imu, reference); }
  std::string valid_run() const { return run(workspace_.imu, workspace_.reference); }
  std::string sequence(const std::string& text = kSequence) const { return input("sequence.json", text); }
  std::string params(const std::string& text) const { return input("params.json", text); }
  std::string valid_params() const { return params(workspace_.truth); }

  /// A folder in which no file can be created (a read-only folder; as root, where permissions do
  /// not apply, a path under /proc, where nobody can create files).
  std::string unwritable_folder() const {
    if (::geteuid() == 0) return "/proc/sinscal_catalogue_unwritable";
    const std::string folder = in("read_only");
    fs::create_directories(folder);
    fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec);
    return folder;
  }

 private:
  const Workspace& workspace_;
  fs::path path_;
};

/// One malformed input. `prepare` writes the inputs into the case folder and returns the
/// arguments after the executable; `message` lists the pieces the message must contain in order
/// (for bad input: "FILE: WHERE" and then what was expected).
struct Case {
  std::string command;  // the subcommand the case is about
  std::string defect;   // what is wrong (the catalogue's first column)
  std::function<std::vector<std::string>(const CaseFolder&)> prepare;
  int status;
  std::function<std::vector<std::string>(const CaseFolder&)> message;
};

using Args = std::vector<std::string>;

std::vector<Case> catalogue() {
  std::vector<Case> cases;
  const auto add = [&](std::string command, std::string defect,
                       std::function<Args(const CaseFolder&)> prepare, int status,
                       std::function<Args(const CaseFolder&)> message) {
    cases.push_back({std::move(command), std::move(defect), std::move(prepare), status, std::move(message)});
  };
  // Commands on the valid workspace with one input replaced.
  const auto simulate = [](const std::string& sequence, const std::string& imu_spec, const std::string& out) {
    return Args{"simulate", sequence, "--imu", imu_spec, "--out", out, "--quiet"};
  };
  const auto calibrate = [](const CaseFolder& f, const std::string& run) {
    return Args{"calibrate", run, "--out", f.out("result.json"), "--history", f.out("history.csv"), "--quiet"};
  };
  const auto imu_line = [](std::size_t line) {
    return [line](const CaseFolder& f) { return Args{f.in("imu.csv") + ": line " + std::to_string(line) + ": "}; };
  };

  // ======================= simulate =======================
  add("simulate", "sequence: truncated JSON",
      [=](const CaseFolder& f) {
        const std::string text = kSequence;
        return simulate(f.sequence(text.substr(0, text.find("\"steps\"") + 12)), kNavigationImu, f.out("run"));
      },
      1, [](const CaseFolder& f) { return Args{f.in("sequence.json") + ": line 5 column 15: ", "malformed JSON"}; });
  add("simulate", "sequence: empty file",
      [=](const CaseFolder& f) { return simulate(f.sequence(""), kNavigationImu, f.out("run")); }, 1,
      [](const CaseFolder& f) { return Args{f.in("sequence.json") + ": ", "expected a JSON document, got an empty file"}; });
  add("simulate", "sequence: binary file",
      [=](const CaseFolder& f) { return simulate(f.sequence(binary_bytes()), kNavigationImu, f.out("run")); }, 1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": line 1 column 4: ", "binary data (a NUL byte): expected a JSON text file"};
      });
  add("simulate", "sequence: a directory instead of a file",
      [=](const CaseFolder& f) { return simulate(f.directory("sequence.json"), kNavigationImu, f.out("run")); }, 1,
      [](const CaseFolder& f) { return Args{f.in("sequence.json") + ": ", "expected a JSON file, got a directory"}; });
  add("simulate", "sequence: missing file",
      [=](const CaseFolder& f) { return simulate(f.in("missing.json"), kNavigationImu, f.out("run")); }, 1,
      [](const CaseFolder& f) { return Args{f.in("missing.json") + ": ", "cannot open file for reading"}; });
  add("simulate", "sequence: latitude out of range (95 deg)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "45.75", "95")), kNavigationImu, f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": site.latitude_deg: ", "expected a number in [-90, 90], got 95"};
      });
  add("simulate", "sequence: unknown axis \"w\"",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"axis\": \"x\"", "\"axis\": \"w\"")), kNavigationImu,
                        f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps[1].rotate.axis: ",
                    "unknown axis \"w\": expected \"x\", \"y\" or \"z\""};
      });
  add("simulate", "sequence: zero rotation rate",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"rate_dps\": 10", "\"rate_dps\": 0")), kNavigationImu,
                        f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps[1].rotate.rate_dps: ", "expected a positive number, got 0"};
      });
  add("simulate", "sequence: zero sample rate",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"rate_hz\": 100", "\"rate_hz\": 0")), kNavigationImu,
                        f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": rate_hz: ", "expected a positive number, got 0"};
      });
  add("simulate", "sequence: a dwell without a duration (a program's partial knowledge)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "{\"dwell_s\": 1},", "{\"dwell\": {}},")), kNavigationImu,
                        f.out("run"));
      },
      1, [](const CaseFolder& f) { return Args{f.in("sequence.json") + ": steps[0].dwell: ", "expected \"dwell_s\" with a duration"}; });
  add("simulate", "sequence: a rotation without a rate",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"angle_deg\": 90, \"rate_dps\": 10}", "\"angle_deg\": 90}")),
                        kNavigationImu, f.out("run"));
      },
      1, [](const CaseFolder& f) { return Args{f.in("sequence.json") + ": steps[1].rotate.rate_dps: ", "missing"}; });
  add("simulate", "sequence: a dwell that is not a whole number of samples (0.015 s at 100 Hz)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"dwell_s\": 1}", "\"dwell_s\": 0.015}")), kNavigationImu,
                        f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps[0].dwell_s: ",
                    "0.015 s = 1.5 samples at 100 Hz: expected a whole number of samples"};
      });
  add("simulate", "sequence: a rotation that is not a whole number of samples",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"angle_deg\": 90, \"rate_dps\": 10",
                                            "\"angle_deg\": 90.001, \"rate_dps\": 10")),
                        kNavigationImu, f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps[1].rotate: ", "expected a whole number of samples"};
      });
  add("simulate", "sequence: wrong type (steps is an object)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(R"({"site": {"latitude_deg": 45, "longitude_deg": 126, "height_m": 0},
                                       "rate_hz": 100, "steps": {"dwell_s": 1}})"),
                        kNavigationImu, f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps: ", "expected a non-empty array of steps, got an object"};
      });
  add("simulate", "sequence: wrong shape (q_n_b of 3 numbers)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "[1, 0, 0, 0]", "[1, 0, 0]")), kNavigationImu, f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": initial_attitude.q_n_b: ",
                    "expected an array of 4 numbers [qw, qx, qy, qz], got an array of 3"};
      });
  add("simulate", "sequence: a number that overflows (1e400)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"height_m\": 150.0", "\"height_m\": 1e400")),
                        kNavigationImu, f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": line 2 column ", "expected finite numbers", "1e400"};
      });
  add("simulate", "sequence: unknown member (a typo)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"dwell_s\": 1}", "\"dwel_s\": 1}")), kNavigationImu,
                        f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps[0]: ", "expected exactly one of \"dwell_s\" and \"rotate\""};
      });
  add("simulate", "sequence: a member given twice (the parser would keep the last)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(replaced(kSequence, "\"dwell_s\": 1}", "\"dwell_s\": 1, \"dwell_s\": 2}")),
                        kNavigationImu, f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps[0].dwell_s: ",
                    "expected each member name once in an object, got \"dwell_s\" twice"};
      });
  add("simulate", "IMU spec: unknown unit",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(), f.input("imu.json", R"({"gyro": {"bias": "0.01 deg/hr"}})"), f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("imu.json") + ": gyro.bias: ", "unknown unit \"deg/hr\" (expected an angular rate"};
      });
  add("simulate", "IMU spec: unit of the wrong dimension",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(), f.input("imu.json", R"({"accelerometer": {"bias": "5 deg"}})"), f.out("run"));
      },
      1, [](const CaseFolder& f) { return Args{f.in("imu.json") + ": accelerometer.bias: ", "expected an acceleration"}; });
  add("simulate", "IMU spec: wrong type (bias is a boolean)",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(), f.input("imu.json", R"({"gyro": {"bias": true}})"), f.out("run"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("imu.json") + ": gyro.bias: ", "expected an array of 3 values, one value, or {\"sigma\": ...}, got a boolean"};
      });
  add("simulate", "IMU spec: unknown member",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(), f.input("imu.json", R"({"gyro": {"bais": "0.01 deg/h"}})"), f.out("run"));
      },
      1, [](const CaseFolder& f) { return Args{f.in("imu.json") + ": gyro.bais: ", "unknown member"}; });
  add("simulate", "IMU spec: negative noise density",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(), f.input("imu.json", R"({"gyro": {"angle_random_walk": -1e-6}})"), f.out("run"));
      },
      1, [](const CaseFolder& f) { return Args{f.in("imu.json") + ": gyro.angle_random_walk: ", "expected"}; });
  add("simulate", "--out is an existing file",
      [=](const CaseFolder& f) { return simulate(f.sequence(), kNavigationImu, f.input("a_file", "x")); }, 1,
      [](const CaseFolder& f) { return Args{f.in("a_file") + ": ", "cannot write the output folder"}; });
  add("simulate", "--out in an unwritable folder",
      [=](const CaseFolder& f) { return simulate(f.sequence(), kNavigationImu, f.unwritable_folder() + "/run"); }, 1,
      [](const CaseFolder& f) { return Args{f.unwritable_folder() + "/run: ", "cannot create the output folder"}; });
  add("simulate", "usage: unknown option",
      [=](const CaseFolder& f) {
        Args args = simulate(f.sequence(), kNavigationImu, f.out("run"));
        args.push_back("--fast");
        return args;
      },
      2, [](const CaseFolder&) { return Args{"--fast"}; });
  add("simulate", "usage: --seed not a number",
      [=](const CaseFolder& f) {
        Args args = simulate(f.sequence(), kNavigationImu, f.out("run"));
        args.insert(args.end(), {"--seed", "minus"});
        return args;
      },
      2, [](const CaseFolder&) { return Args{"--seed"}; });
  add("simulate", "usage: negative --seed",
      [=](const CaseFolder& f) {
        Args args = simulate(f.sequence(), kNavigationImu, f.out("run"));
        args.insert(args.end(), {"--seed", "-1"});
        return args;
      },
      2, [](const CaseFolder&) { return Args{"--seed"}; });
  add("simulate", "usage: --imu missing",
      [=](const CaseFolder& f) { return Args{"simulate", f.sequence(), "--out", f.out("run")}; }, 2,
      [](const CaseFolder&) { return Args{"--imu"}; });

  // ======================= calibrate =======================
  add("calibrate", "IMU: NaN sample",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(with_field(f.workspace().imu, 5, 2, "nan"))); }, 1,
      [=](const CaseFolder& f) {
        return Args{imu_line(5)(f)[0], "column 2 (dtheta_x): expected a finite number, got \"nan\""};
      });
  add("calibrate", "IMU: infinite sample",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(with_field(f.workspace().imu, 7, 6, "-inf"))); },
      1,
      [=](const CaseFolder& f) {
        return Args{imu_line(7)(f)[0], "column 6 (dv_y): expected a finite number, got \"-inf\""};
      });
  add("calibrate", "IMU: a value that overflows (1e400)",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(with_field(f.workspace().imu, 9, 4, "1e400"))); },
      1,
      [=](const CaseFolder& f) {
        return Args{imu_line(9)(f)[0], "column 4 (dtheta_z): ", "expected a finite number", "\"1e400\""};
      });
  add("calibrate", "IMU: a field that is not a number",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(with_field(f.workspace().imu, 4, 5, "0.1x"))); },
      1,
      [=](const CaseFolder& f) { return Args{imu_line(4)(f)[0], "column 5 (dv_x): expected a number, got \"0.1x\""}; });
  add("calibrate", "IMU: non-increasing time (a repeated row)",
      [=](const CaseFolder& f) {
        const std::string& imu = f.workspace().imu;
        return calibrate(f, f.run_with_imu(with_line(imu, 12, split_lines(imu)[10])));
      },
      1, [=](const CaseFolder& f) { return Args{imu_line(12)(f)[0], "is not after the previous row's", "(times must increase)"}; });
  add("calibrate", "IMU: a time jump (one stamp 0.6 of a step early)",
      [=](const CaseFolder& f) {
        const std::string& imu = f.workspace().imu;
        const double t = std::stod(field(imu, 20, 1)) - 0.006;
        return calibrate(f, f.run_with_imu(with_field(imu, 20, 1, std::to_string(t))));
      },
      1,
      [=](const CaseFolder& f) {
        return Args{imu_line(20)(f)[0], "is less than 0.5 times the nominal step 0.01 s: a time jump"};
      });
  add("calibrate", "IMU: a gap (one row missing)",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(without_line(f.workspace().imu, 300))); }, 1,
      [=](const CaseFolder& f) {
        return Args{imu_line(300)(f)[0], "time step 0.02 s", "(missing samples or a time jump?)"};
      });
  add("calibrate", "IMU: a missing sample bridged with --allow-gaps (its increments are lost)",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.run_with_imu(without_line(f.workspace().imu, 300)));
        args.push_back("--allow-gaps");
        return args;
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("run.json") + ": calibration failed, nothing written: ", "the innovations are inconsistent",
                    "1 bridged gap(s), the first ending at t = 3 s: the increments of missing samples are lost"};
      });
  add("calibrate", "IMU: a short row (6 fields)",
      [=](const CaseFolder& f) {
        const std::string& imu = f.workspace().imu;
        std::vector<std::string> fields = split_fields(split_lines(imu)[30]);
        fields.pop_back();
        return calibrate(f, f.run_with_imu(with_line(imu, 31, join_fields(fields))));
      },
      1, [=](const CaseFolder& f) { return Args{imu_line(31)(f)[0], "expected 7 comma-separated numbers, got 6 fields"}; });
  add("calibrate", "IMU: a long row (8 fields)",
      [=](const CaseFolder& f) {
        const std::string& imu = f.workspace().imu;
        return calibrate(f, f.run_with_imu(with_line(imu, 32, split_lines(imu)[31] + ",0")));
      },
      1, [=](const CaseFolder& f) { return Args{imu_line(32)(f)[0], "expected 7 comma-separated numbers, got 8 fields"}; });
  add("calibrate", "IMU: an empty row",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(with_line(f.workspace().imu, 40, ""))); }, 1,
      [=](const CaseFolder& f) { return Args{imu_line(40)(f)[0], "empty row: expected 7 comma-separated numbers"}; });
  add("calibrate", "IMU: wrong header",
      [=](const CaseFolder& f) {
        return calibrate(f, f.run_with_imu(with_line(f.workspace().imu, 1, "time,gx,gy,gz,ax,ay,az")));
      },
      1,
      [=](const CaseFolder& f) {
        return Args{imu_line(1)(f)[0],
                    "expected the header line \"t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\" or "
                    "\"t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z,temp_c\", got \"time,gx,gy,gz,ax,ay,az\""};
      });
  // IMU files with the optional temp_c column: the valid run plus a column of 21.5 degC.
  const auto with_temperature = [](const std::string& imu) {
    std::vector<std::string> lines = split_lines(imu);
    lines[0] += ",temp_c";
    for (std::size_t k = 1; k < lines.size(); ++k) lines[k] += ",21.5";
    return join_lines(lines);
  };
  add("calibrate", "IMU: temp_c column, a row without the temperature",
      [=](const CaseFolder& f) {
        const std::string imu = with_temperature(f.workspace().imu);
        std::vector<std::string> fields = split_fields(split_lines(imu)[20]);
        fields.pop_back();
        return calibrate(f, f.run_with_imu(with_line(imu, 21, join_fields(fields))));
      },
      1, [=](const CaseFolder& f) { return Args{imu_line(21)(f)[0], "expected 8 comma-separated numbers, got 7 fields"}; });
  add("calibrate", "IMU: temp_c column, a temperature that is not a number",
      [=](const CaseFolder& f) {
        return calibrate(f, f.run_with_imu(with_field(with_temperature(f.workspace().imu), 22, 8, "warm")));
      },
      1, [=](const CaseFolder& f) { return Args{imu_line(22)(f)[0], "column 8 (temp_c): expected a number, got \"warm\""}; });
  add("calibrate", "IMU: temp_c column, a temperature in kelvin",
      [=](const CaseFolder& f) {
        return calibrate(f, f.run_with_imu(with_field(with_temperature(f.workspace().imu), 23, 8, "294.65")));
      },
      1, [=](const CaseFolder& f) {
        return Args{imu_line(23)(f)[0], "column 8 (temp_c): expected a temperature in degC within [-273.15, 200], got 294.65"};
      });
  add("calibrate", "IMU: an extra column that is not temp_c",
      [=](const CaseFolder& f) {
        const std::string imu = with_temperature(f.workspace().imu);
        return calibrate(f, f.run_with_imu(with_line(imu, 1, "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z,temperature")));
      },
      1, [=](const CaseFolder& f) {
        return Args{imu_line(1)(f)[0], "expected the header line", ",temp_c\", got \"t,dtheta_x,"};
      });
  add("calibrate", "IMU: empty file",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu("")); }, 1,
      [=](const CaseFolder& f) {
        return Args{f.in("imu.csv") + ": ", "empty file: expected the header line \"t,dtheta_x,"};
      });
  add("calibrate", "IMU: binary file",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(binary_bytes())); }, 1,
      [=](const CaseFolder& f) { return Args{imu_line(1)(f)[0], "binary data"}; });
  add("calibrate", "IMU: binary bytes inside a row",
      [=](const CaseFolder& f) {
        const std::string& imu = f.workspace().imu;
        return calibrate(f, f.run_with_imu(with_line(imu, 50, split_lines(imu)[49] + std::string("\0\x01", 2))));
      },
      1, [=](const CaseFolder& f) { return Args{imu_line(50)(f)[0], "binary data (NUL or control bytes)"}; });
  add("calibrate", "IMU: a 3 MB line",
      [=](const CaseFolder& f) {
        return calibrate(f, f.run_with_imu(with_line(f.workspace().imu, 3, std::string(kLongLineBytes, '1'))));
      },
      1, [=](const CaseFolder& f) { return Args{imu_line(3)(f)[0], "line longer than 1048576 bytes"}; });
  add("calibrate", "IMU: a huge jump in the middle of the run (1000 m/s in one sample)",
      [=](const CaseFolder& f) {
        const std::string& imu = f.workspace().imu;
        const double dv = std::stod(field(imu, 600, 5)) + 1000.0;
        return calibrate(f, f.run_with_imu(with_field(imu, 600, 5, std::to_string(dv))));
      },
      1,
      [](const CaseFolder& f) {
        // 1000 m/s in 0.01 s is 1e4 g: beyond the accelerometer's range, named where it is.
        return Args{f.in("imu.csv") + ": line 600: column 5 (dv_x): expected a specific force within +-50 g",
                    "got an increment of"};
      });
  add("calibrate", "IMU: header only, no samples",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(first_lines(f.workspace().imu, 1))); }, 1,
      [](const CaseFolder& f) { return Args{f.in("imu.csv") + ": ", "no samples"}; });
  add("calibrate", "IMU: a single sample",
      [=](const CaseFolder& f) { return calibrate(f, f.run_with_imu(first_lines(f.workspace().imu, 2))); }, 1,
      [](const CaseFolder& f) { return Args{f.in("imu.csv") + ": ", "too few samples"}; });
  add("calibrate", "IMU: a directory instead of the data file",
      [=](const CaseFolder& f) {
        f.input("reference.csv", f.workspace().reference);
        f.directory("imu.csv");
        return calibrate(f, f.input("run.json", f.workspace().manifest));
      },
      1, [](const CaseFolder& f) { return Args{f.in("run.json") + ": imu: ", "is not a regular file"}; });
  add("calibrate", "reference: ends before the IMU data",
      [=](const CaseFolder& f) {
        return calibrate(f, f.run_with_reference(first_lines(f.workspace().reference, 600)));
      },
      1, [](const CaseFolder& f) { return Args{f.in("reference.csv") + ": ", "ends at t = 5.98 s, before the IMU data"}; });
  add("calibrate", "reference: starts after the IMU data",
      [=](const CaseFolder& f) {
        return calibrate(f, f.run_with_reference(without_line(without_line(f.workspace().reference, 2), 2)));
      },
      1, [](const CaseFolder& f) { return Args{f.in("reference.csv") + ": ", "does not cover the first IMU sample"}; });
  add("calibrate", "reference: not a unit quaternion",
      [=](const CaseFolder& f) {
        return calibrate(f, f.run_with_reference(with_field(f.workspace().reference, 8, 2, "0.9")));
      },
      1, [](const CaseFolder& f) { return Args{f.in("reference.csv") + ": line 8: ", "expected a unit quaternion"}; });
  add("calibrate", "reference: wrong header",
      [=](const CaseFolder& f) {
        return calibrate(f, f.run_with_reference(with_line(f.workspace().reference, 1, "t,qx,qy,qz,qw")));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("reference.csv") + ": line 1: ", "expected the header line \"t,qw,qx,qy,qz\""};
      });
  add("calibrate", "reference: non-increasing time",
      [=](const CaseFolder& f) {
        const std::string& reference = f.workspace().reference;
        return calibrate(f, f.run_with_reference(with_field(reference, 9, 1, field(reference, 8, 1))));
      },
      1, [](const CaseFolder& f) { return Args{f.in("reference.csv") + ": line 9: ", "is not after the previous row's"}; });
  add("calibrate", "manifest: missing file",
      [=](const CaseFolder& f) { return calibrate(f, f.in("run.json")); }, 1,
      [](const CaseFolder& f) { return Args{f.in("run.json") + ": ", "cannot open file for reading"}; });
  add("calibrate", "manifest: a directory",
      [=](const CaseFolder& f) { return calibrate(f, f.directory("run.json")); }, 1,
      [](const CaseFolder& f) { return Args{f.in("run.json") + ": ", "expected a JSON file, got a directory"}; });
  add("calibrate", "manifest: truncated JSON",
      [=](const CaseFolder& f) {
        f.valid_run();
        const std::string& manifest = f.workspace().manifest;
        return calibrate(f, f.input("run.json", manifest.substr(0, manifest.size() / 2)));
      },
      1, [](const CaseFolder& f) { return Args{f.in("run.json") + ": line ", "malformed JSON"}; });
  add("calibrate", "manifest: names a data file that does not exist",
      [=](const CaseFolder& f) {
        f.valid_run();
        return calibrate(f, f.input("run.json", replaced(f.workspace().manifest, "\"imu.csv\"", "\"imu2.csv\"")));
      },
      1, [](const CaseFolder& f) { return Args{f.in("run.json") + ": imu: ", "file \"imu2.csv\" does not exist"}; });
  add("calibrate", "manifest: wrong type (reference is a number)",
      [=](const CaseFolder& f) {
        f.valid_run();
        return calibrate(f, f.input("run.json", replaced(f.workspace().manifest, "\"reference.csv\"", "5")));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("run.json") + ": reference: ", "expected a non-empty file path", "got a number"};
      });
  add("calibrate", "manifest: latitude out of range",
      [=](const CaseFolder& f) {
        f.valid_run();
        return calibrate(f, f.input("run.json", replaced(f.workspace().manifest, "45.75", "-91")));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("run.json") + ": site.latitude_deg: ", "expected a number in [-90, 90], got -91"};
      });
  add("calibrate", "config: wrong type",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.valid_run());
        args.insert(args.end(), {"--config", f.input("cal.json", R"({"filter_rate_hz": "ten"})")});
        return args;
      },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": filter_rate_hz: ", "expected a number, got a string"}; });
  add("calibrate", "manifest: a member given twice",
      [=](const CaseFolder& f) {
        f.valid_run();
        return calibrate(f, f.input("run.json", replaced(f.workspace().manifest, "\"rate_hz\"",
                                                         "\"rate_hz\": 50, \"rate_hz\"")));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("run.json") + ": rate_hz: ", "expected each member name once in an object, got \"rate_hz\" twice"};
      });
  add("calibrate", "config: unknown member",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.valid_run());
        args.insert(args.end(), {"--config", f.input("cal.json", R"({"passes": {"maximum": 3}})")});
        return args;
      },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": passes.maximum: ", "unknown member"}; });
  add("calibrate", "config: zero passes",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.valid_run());
        args.insert(args.end(), {"--config", f.input("cal.json", R"({"passes": {"max": 0}})")});
        return args;
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("cal.json") + ": passes.max: ", "expected a whole number of passes in [1, 100], got 0"};
      });
  add("calibrate", "config: a fractional number of passes",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.valid_run());
        args.insert(args.end(), {"--config", f.input("cal.json", R"({"passes": {"max": 2.5}})")});
        return args;
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("cal.json") + ": passes.max: ", "expected a non-negative whole number, got 2.5"};
      });
  add("calibrate", "config: a tiny negative prior inflation (-1e-9, not to be printed as -0.000000)",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.valid_run());
        args.insert(args.end(), {"--config", f.input("cal.json", R"({"passes": {"prior_inflation": -1e-9}})")});
        return args;
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("cal.json") + ": passes.prior_inflation: ", "expected a positive number, got -1e-09"};
      });
  add("calibrate", "config: a gate probability of 1",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.valid_run());
        args.insert(args.end(), {"--config", f.input("cal.json", R"({"gate_probability": 1})")});
        return args;
      },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": gate_probability: ", "expected a probability below 1"}; });
  // ---- reference kinds, the turntable geometry, static detection ----
  const auto gimbal_run = [](const CaseFolder& f, const std::string& reference, const std::string& manifest) {
    f.input("imu.csv", f.workspace().imu);
    f.input("reference.csv", reference);
    return f.input("run.json", manifest);
  };
  const auto with_config = [=](const CaseFolder& f, const std::string& run, const std::string& config) {
    Args args = calibrate(f, run);
    args.insert(args.end(), {"--config", f.input("cal.json", config)});
    return args;
  };
  add("calibrate", "manifest: unknown reference_kind",
      [=](const CaseFolder& f) {
        f.valid_run();
        return calibrate(f, f.input("run.json", replaced(f.workspace().manifest, "\"quaternion\"", "\"euler\"")));
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("run.json") + ": reference_kind: ", "expected one of \"quaternion\", \"gimbal_angles\", \"none\""};
      });
  add("calibrate", "manifest: reference_kind none with a reference file",
      [=](const CaseFolder& f) {
        f.valid_run();
        return calibrate(f, f.input("run.json", replaced(f.workspace().manifest, "\"quaternion\"", "\"none\"")));
      },
      1, [](const CaseFolder& f) { return Args{f.in("run.json") + ": reference: ", "has no reference file"}; });
  add("calibrate", "manifest: no reference and no reference_kind",
      [=](const CaseFolder& f) {
        f.valid_run();
        return calibrate(f, f.input("run.json", replaced(f.workspace().manifest, "\"reference\": \"reference.csv\",", "")));
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("run.json") + ": reference: ", "missing member", "\"reference_kind\": \"none\""};
      });
  add("calibrate", "no reference: the run has no dwell of 2 s",
      [=](const CaseFolder& f) {
        f.input("imu.csv", f.workspace().imu);
        const std::string manifest = replaced(replaced(f.workspace().manifest, "\"quaternion\"", "\"none\""),
                                              "\"reference\": \"reference.csv\",", "");
        return calibrate(f, f.input("run.json", manifest));
      },
      1, [](const CaseFolder& f) { return Args{f.in("imu.csv") + ": ", "no rest interval of at least 2 s found"}; });
  // ---- the program reference ----
  const auto program_run = [](const CaseFolder& f, const std::string& program, const std::string& manifest) {
    f.input("imu.csv", f.workspace().program_imu);
    f.input("program.json", program);
    return f.input("run.json", manifest);
  };
  add("calibrate", "program reference: no program member",
      [=](const CaseFolder& f) {
        return calibrate(f, program_run(f, kProgramSequence,
                                        replaced(f.workspace().program_manifest, "\"program\": \"program.json\",", "")));
      },
      1, [](const CaseFolder& f) { return Args{f.in("run.json") + ": program: ", "missing member"}; });
  add("calibrate", "program reference: a negative program_sigma_deg",
      [=](const CaseFolder& f) {
        return calibrate(f, program_run(f, kProgramSequence,
                                        replaced(f.workspace().program_manifest, "\"program\": \"program.json\",",
                                                 "\"program\": \"program.json\", \"program_sigma_deg\": -1,")));
      },
      1, [](const CaseFolder& f) { return Args{f.in("run.json") + ": program_sigma_deg: ", "expected a positive number"}; });
  add("calibrate", "program reference: a program beside a recorded reference",
      [=](const CaseFolder& f) {
        f.valid_run();
        return calibrate(f, f.input("run.json", replaced(f.workspace().manifest, "\"reference\": \"reference.csv\",",
                                                           "\"reference\": \"reference.csv\", \"program\": \"run.json\",")));
      },
      1, [](const CaseFolder& f) { return Args{f.in("run.json") + ": program: ", "expected no \"program\" member"}; });
  add("calibrate", "program reference: a step of unknown kind",
      [=](const CaseFolder& f) {
        return calibrate(f, program_run(f, replaced(kProgramSequence, "{\"dwell_s\": 5},", "{\"pause\": {}},"),
                                        f.workspace().program_manifest));
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("program.json") + ": steps[0]: ", "expected exactly one of \"dwell_s\", \"dwell\", \"rotate\" and \"reposition\""};
      });
  add("calibrate", "program reference: a rotation without an axis",
      [=](const CaseFolder& f) {
        return calibrate(f, program_run(f, replaced(kProgramSequence, "\"axis\": \"x\", ", ""),
                                        f.workspace().program_manifest));
      },
      1, [](const CaseFolder& f) { return Args{f.in("program.json") + ": steps[1].rotate.axis: ", "missing"}; });
  add("calibrate", "program reference: a turn of the wrong size",
      [=](const CaseFolder& f) {
        return calibrate(f, program_run(f, replaced(kProgramSequence, "\"angle_deg\": 90, \"rate_dps\": 30}},\n             {\"dwell_s\": 5},\n             {\"rotate\": {\"axis\": \"z\"",
                                                    "\"angle_deg\": 180, \"rate_dps\": 30}},\n             {\"dwell_s\": 5},\n             {\"rotate\": {\"axis\": \"z\""),
                                        f.workspace().program_manifest));
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("program.json") + ": steps[1]: ", "at t = ", "the program turns by 180 deg about the body x axis",
                    "a turn of the wrong size"};
      });
  add("calibrate", "program reference: a dwell the data do not have",
      [=](const CaseFolder& f) {
        return calibrate(f, program_run(f, replaced(kProgramSequence, "{\"dwell_s\": 5} ] }",
                                                    "{\"dwell_s\": 5}, {\"reposition\": {}}, {\"dwell\": {}} ] }"),
                                        f.workspace().program_manifest));
      },
      1, [](const CaseFolder& f) { return Args{f.in("program.json") + ": steps[6]: ", "at t = ", "no rest in the data"}; });
  add("calibrate", "gimbal reference: no turntable geometry in the config",
      [=](const CaseFolder& f) {
        return calibrate(f, gimbal_run(f, f.workspace().gimbal_reference, f.workspace().gimbal_manifest));
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("run.json") + ": reference_kind: ", "expected a calibration config (--config) with a \"turntable\""};
      });
  add("calibrate", "gimbal reference: wrong header",
      [=](const CaseFolder& f) {
        const std::string reference = with_line(f.workspace().gimbal_reference, 1, "t,azimuth,pitch,roll");
        return with_config(f, gimbal_run(f, reference, f.workspace().gimbal_manifest), kGimbalConfig);
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("reference.csv") + ": line 1: ",
                    "expected the header line \"t,outer,middle,inner\" or \"t,outer_deg,middle_deg,inner_deg\", got \"t,azimuth,pitch,roll\""};
      });
  add("calibrate", "gimbal reference: an angle that is not a number",
      [=](const CaseFolder& f) {
        const std::string reference = with_field(f.workspace().gimbal_reference, 3, 3, "12deg");
        return with_config(f, gimbal_run(f, reference, f.workspace().gimbal_manifest), kGimbalConfig);
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("reference.csv") + ": line 3: ", "column 3 (middle): expected a number, got \"12deg\""};
      });
  add("calibrate", "gimbal reference: an infinite angle",
      [=](const CaseFolder& f) {
        const std::string reference = with_field(f.workspace().gimbal_reference, 2, 4, "inf");
        return with_config(f, gimbal_run(f, reference, f.workspace().gimbal_manifest), kGimbalConfig);
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("reference.csv") + ": line 2: ", "column 4 (inner): expected a finite number, got \"inf\""};
      });
  add("calibrate", "config: turntable axis that is not an axis",
      [=](const CaseFolder& f) {
        return with_config(f, gimbal_run(f, f.workspace().gimbal_reference, f.workspace().gimbal_manifest),
                           R"({"turntable": {"axes": {"outer": "up"}}})");
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("cal.json") + ": turntable.axes.outer: ", "expected an axis of the parent frame"};
      });
  add("calibrate", "config: turntable middle axis parallel to the outer axis",
      [=](const CaseFolder& f) {
        return with_config(f, gimbal_run(f, f.workspace().gimbal_reference, f.workspace().gimbal_manifest),
                           R"({"turntable": {"axes": {"outer": "z", "middle": "-z"}}})");
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("cal.json") + ": turntable.axes: ", "expected the middle axis orthogonal to the outer and to the inner axis"};
      });
  add("calibrate", "config: turntable azimuth with a wrong unit",
      [=](const CaseFolder& f) {
        return with_config(f, gimbal_run(f, f.workspace().gimbal_reference, f.workspace().gimbal_manifest),
                           R"({"turntable": {"azimuth": "10 deg/h"}})");
      },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": turntable.azimuth: ", "unknown unit"}; });
  add("calibrate", "config: rest detection threshold of zero",
      [=](const CaseFolder& f) {
        return with_config(f, f.valid_run(), R"({"rest_detection": {"gyro_threshold": "0 deg/s"}})");
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("cal.json") + ": rest_detection.gyro_threshold: ", "expected a positive angular rate"};
      });
  // ---- the table lever arm ----
  add("calibrate", "config: table lever arm with 2 components",
      [=](const CaseFolder& f) { return with_config(f, f.valid_run(), R"({"table_lever_arm": {"value_m": [0.05, 0.1]}})"); },
      1, [](const CaseFolder& f) {
        return Args{f.in("cal.json") + ": table_lever_arm.value_m: ", "expected an array of 3 numbers [x, y, z] in m"};
      });
  add("calibrate", "config: table lever arm component \"NaN\"",
      [=](const CaseFolder& f) {
        return with_config(f, f.valid_run(), R"({"table_lever_arm": {"value_m": [0.05, "NaN", 0.1]}})");
      },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": table_lever_arm.value_m[1]: ", "expected a number, got a string"}; });
  add("calibrate", "config: table lever arm in mm where m are expected",
      [=](const CaseFolder& f) {
        return with_config(f, f.valid_run(), R"({"table_lever_arm": {"value_m": [50, -80, 120]}})");
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("cal.json") + ": table_lever_arm.value_m[0]: ", "expected a length in m within +-10 m", "got 50"};
      });
  add("calibrate", "config: table lever arm without units in the key",
      [=](const CaseFolder& f) { return with_config(f, f.valid_run(), R"({"table_lever_arm": {"value": [0.05, 0, 0]}})"); },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": table_lever_arm.value: ", "unknown member (expected one of: value_m)"}; });
  add("calibrate", "config: table lever arm prior of the wrong dimension",
      [=](const CaseFolder& f) { return with_config(f, f.valid_run(), R"({"prior": {"table_lever_arm": "10 deg"}})"); },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": prior.table_lever_arm: ", "expected a length"}; });
  add("simulate", "IMU spec: table lever arm as one number",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(), f.input("imu.json", R"({"table_lever_arm": 0.05})"), f.out("run"));
      },
      1, [](const CaseFolder& f) {
        return Args{f.in("imu.json") + ": table_lever_arm: ", "expected an array of 3 lengths [x, y, z]"};
      });
  add("simulate", "IMU spec: table lever arm with a unit of the wrong dimension",
      [=](const CaseFolder& f) {
        return simulate(f.sequence(), f.input("imu.json", R"({"table_lever_arm": ["5 cm", "-8 cm", "12 deg"]})"), f.out("run"));
      },
      1, [](const CaseFolder& f) { return Args{f.in("imu.json") + ": table_lever_arm[2]: ", "expected a length"}; });
  add("simulate", "--gimbal-angles config without a turntable",
      [=](const CaseFolder& f) {
        Args args = simulate(f.sequence(), kNavigationImu, f.out("run"));
        args.insert(args.end(), {"--gimbal-angles", f.input("cal.json", R"({"passes": {"max": 2}})")});
        return args;
      },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": turntable: ", "missing member"}; });
  add("calibrate", "--out is a directory",
      [=](const CaseFolder& f) {
        return Args{"calibrate", f.valid_run(), "--out", f.directory("result.json"), "--quiet"};
      },
      1, [](const CaseFolder& f) { return Args{f.in("result.json") + ": ", "cannot write output: it is a directory"}; });
  add("calibrate", "--out in an unwritable folder",
      [=](const CaseFolder& f) {
        return Args{"calibrate", f.valid_run(), "--out", f.unwritable_folder() + "/result.json", "--history",
                    f.out("history.csv"), "--quiet"};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.unwritable_folder() + "/result.json: ", "cannot open output for writing"};
      });
  add("calibrate", "--out in an unwritable folder and a NaN sample (the output is checked before the data are read)",
      [=](const CaseFolder& f) {
        return Args{"calibrate", f.run_with_imu(with_field(f.workspace().imu, 5, 2, "nan")), "--out",
                    f.unwritable_folder() + "/result.json", "--quiet"};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.unwritable_folder() + "/result.json: ", "cannot open output for writing"};
      });
  add("calibrate", "--history in an unwritable folder",
      [=](const CaseFolder& f) {
        return Args{"calibrate", f.valid_run(), "--out", f.out("result.json"), "--history",
                    f.unwritable_folder() + "/history.csv", "--quiet"};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.unwritable_folder() + "/history.csv: ", "cannot open output for writing"};
      });
  add("calibrate", "usage: unknown model",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.valid_run());
        args.insert(args.end(), {"--model", "upper-triangular"});
        return args;
      },
      2, [](const CaseFolder&) { return Args{"--model", "upper-triangular"}; });
  add("calibrate", "usage: unknown observation",
      [=](const CaseFolder& f) {
        Args args = calibrate(f, f.valid_run());
        args.insert(args.end(), {"--observe", "attitude"});
        return args;
      },
      2, [](const CaseFolder&) { return Args{"--observe", "attitude"}; });
  add("calibrate", "usage: --out missing",
      [=](const CaseFolder& f) { return Args{"calibrate", f.valid_run()}; }, 2,
      [](const CaseFolder&) { return Args{"--out"}; });

  // ======================= decompose =======================
  const auto decompose = [](const CaseFolder& f, const std::string& params) {
    return Args{"decompose", params, "--json", f.out("decomposition.json")};
  };
  add("decompose", "parameters: truncated JSON",
      [=](const CaseFolder& f) { return decompose(f, f.params(f.workspace().truth.substr(0, 100))); }, 1,
      [](const CaseFolder& f) { return Args{f.in("params.json") + ": line ", "malformed JSON"}; });
  add("decompose", "parameters: empty file",
      [=](const CaseFolder& f) { return decompose(f, f.params("")); }, 1,
      [](const CaseFolder& f) { return Args{f.in("params.json") + ": ", "expected a JSON document, got an empty file"}; });
  add("decompose", "parameters: binary file",
      [=](const CaseFolder& f) { return decompose(f, f.params(binary_bytes())); }, 1,
      [](const CaseFolder& f) {
        return Args{f.in("params.json") + ": line 1 column 4: ", "binary data (a NUL byte): expected a JSON text file"};
      });
  add("decompose", "parameters: the document is an array",
      [=](const CaseFolder& f) { return decompose(f, f.params("[1, 2, 3]")); }, 1,
      [](const CaseFolder& f) {
        return Args{f.in("params.json") + ": (document root): ",
                    "expected an object with members \"gyro\" and \"accelerometer\", got an array of 3"};
      });
  add("decompose", "parameters: installation of the wrong shape",
      [=](const CaseFolder& f) {
        return decompose(f, f.params(R"({"gyro": {"bias": [0, 0, 0], "scale_factor_error": [0, 0, 0],
            "installation": [[0, 1e-4, 0], [0, 0, 0]]}, "accelerometer": {}})"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("params.json") + ": gyro.installation: ", "expected 3x3 array, got 2x3 array"};
      });
  add("decompose", "parameters: wrong type (a bias given as a string)",
      [=](const CaseFolder& f) {
        return decompose(f, f.params(R"({"gyro": {"bias": ["1e-7", 0, 0]}})"));
      },
      1, [](const CaseFolder& f) { return Args{f.in("params.json") + ": gyro.bias[0]: ", "expected a number, got a string"}; });
  add("decompose", "parameters: a number that overflows (1e400)",
      [=](const CaseFolder& f) {
        return decompose(f, f.params("{\"gyro\": {\n  \"bias\": [1e400, 0, 0]}}"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("params.json") + ": line 2 column ", "expected finite numbers", "1e400"};
      });
  add("decompose", "parameters: a non-zero installation diagonal",
      [=](const CaseFolder& f) {
        return decompose(f, f.params(R"({"gyro": {"bias": [0, 0, 0], "scale_factor_error": [0, 0, 0],
            "installation": [[0, 0, 0], [0, 1e-3, 0], [0, 0, 0]]}})"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("params.json") + ": gyro.installation[1][1]: ", "expected 0 on the diagonal"};
      });
  add("decompose", "parameters: a scale-factor error of -1",
      [=](const CaseFolder& f) {
        return decompose(f, f.params(R"({"gyro": {"bias": [0, 0, 0], "scale_factor_error": [0, -1, 0]}})"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("params.json") + ": gyro.scale_factor_error[1]: ", "expected a scale-factor error greater than -1"};
      });
  add("decompose", "parameters: a singular installation matrix (det(I + dC) <= 0)",
      [=](const CaseFolder& f) {
        return decompose(f, f.params(R"({"gyro": {"bias": [0, 0, 0], "scale_factor_error": [0, 0, 0],
            "installation": [[0, 2, 0], [2, 0, 0], [0, 0, 0]]}})"));
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("params.json") + ": gyro.installation: ", "expected I + dC to be invertible"};
      });
  add("decompose", "parameters: a directory",
      [=](const CaseFolder& f) { return decompose(f, f.directory("params.json")); }, 1,
      [](const CaseFolder& f) { return Args{f.in("params.json") + ": ", "expected a JSON file, got a directory"}; });
  add("decompose", "--json in an unwritable folder",
      [=](const CaseFolder& f) {
        return Args{"decompose", f.valid_params(), "--json", f.unwritable_folder() + "/decomposition.json"};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.unwritable_folder() + "/decomposition.json: ", "cannot open output for writing"};
      });
  add("decompose", "usage: unknown option",
      [=](const CaseFolder& f) { return Args{"decompose", f.valid_params(), "--yaml", f.out("d.yaml")}; }, 2,
      [](const CaseFolder&) { return Args{"--yaml"}; });

  // ======================= navigate =======================
  add("navigate", "parameters: wrong shape",
      [=](const CaseFolder& f) {
        return Args{"navigate", f.params(R"({"gyro": {"bias": [0, 0], "scale_factor_error": [0, 0, 0]}})"),
                    "--hours", "0.01", "--json", f.out("navigate.json")};
      },
      1,
      [](const CaseFolder& f) { return Args{f.in("params.json") + ": gyro.bias: ", "expected an array of 3 numbers"}; });
  add("navigate", "parameters: missing file",
      [=](const CaseFolder& f) {
        return Args{"navigate", f.in("params.json"), "--hours", "0.01", "--json", f.out("navigate.json")};
      },
      1, [](const CaseFolder& f) { return Args{f.in("params.json") + ": ", "cannot open file for reading"}; });
  add("navigate", "--series is an existing file",
      [=](const CaseFolder& f) {
        return Args{"navigate", f.valid_params(), "--hours", "0.01", "--json", f.out("navigate.json"), "--series",
                    f.input("series", "x")};
      },
      1, [](const CaseFolder& f) { return Args{f.in("series") + ": ", "cannot create the series folder"}; });
  add("navigate", "--series holds a folder where a series file goes (no partial output)",
      [=](const CaseFolder& f) {
        fs::create_directories(f.out("series/navigate_misalignment.csv"));
        return Args{"navigate", f.valid_params(), "--hours", "0.01", "--json", f.out("navigate.json"), "--series",
                    f.out("series")};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.out("series/navigate_misalignment.csv") + ": ", "cannot write output: it is a directory"};
      });
  add("navigate", "--json in an unwritable folder",
      [=](const CaseFolder& f) {
        return Args{"navigate", f.valid_params(), "--hours", "0.01", "--json",
                    f.unwritable_folder() + "/navigate.json"};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.unwritable_folder() + "/navigate.json: ", "cannot open output for writing"};
      });
  add("navigate", "usage: latitude out of range",
      [=](const CaseFolder& f) { return Args{"navigate", f.valid_params(), "--latitude", "95"}; }, 2,
      [](const CaseFolder&) { return Args{"--latitude", "latitude must be inside (-90, 90) deg"}; });
  add("navigate", "usage: latitude not a number",
      [=](const CaseFolder& f) { return Args{"navigate", f.valid_params(), "--latitude", "north"}; }, 2,
      [](const CaseFolder&) { return Args{"--latitude", "expected a number of degrees, got 'north'"}; });
  add("navigate", "usage: zero hours",
      [=](const CaseFolder& f) { return Args{"navigate", f.valid_params(), "--hours", "0"}; }, 2,
      [](const CaseFolder&) { return Args{"--hours", "hours must be at least 0.01 s"}; });
  add("navigate", "usage: infinite hours",
      [=](const CaseFolder& f) { return Args{"navigate", f.valid_params(), "--hours", "inf"}; }, 2,
      [](const CaseFolder&) { return Args{"--hours", "expected a number of hours"}; });

  // ======================= observability =======================
  add("observability", "sequence: unknown frame",
      [=](const CaseFolder& f) {
        return Args{"observability", f.sequence(replaced(kSequence, "\"frame\": \"body\"", "\"frame\": \"inertial\"")),
                    "--json", f.out("observability.json")};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps[1].rotate.frame: ",
                    "unknown frame \"inertial\": expected \"body\" or \"navigation\""};
      });
  add("observability", "sequence: non-finite rate (1e400)",
      [=](const CaseFolder& f) {
        return Args{"observability", f.sequence(replaced(kSequence, "\"rate_dps\": 90", "\"rate_dps\": -1e400")),
                    "--json", f.out("observability.json")};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": line 7 column ", "expected finite numbers", "-1e400"};
      });
  add("observability", "sequence: no steps",
      [=](const CaseFolder& f) {
        return Args{"observability", f.sequence(R"({"site": {"latitude_deg": 45, "longitude_deg": 126, "height_m": 0},
                                                    "rate_hz": 100, "steps": []})"),
                    "--json", f.out("observability.json")};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("sequence.json") + ": steps: ", "expected a non-empty array of steps, got an empty array"};
      });
  add("observability", "config: a filter rate above the IMU rate",
      [=](const CaseFolder& f) {
        return Args{"observability", f.sequence(), "--config", f.input("cal.json", R"({"filter_rate_hz": 1000})"),
                    "--json", f.out("observability.json")};
      },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": ", "filter rate"}; });
  add("observability", "config: truncated JSON",
      [=](const CaseFolder& f) {
        return Args{"observability", f.sequence(), "--config", f.input("cal.json", std::string(kConfig).substr(0, 30)),
                    "--json", f.out("observability.json")};
      },
      1, [](const CaseFolder& f) { return Args{f.in("cal.json") + ": line ", "malformed JSON"}; });
  add("observability", "config: an initial estimate file that does not exist",
      [=](const CaseFolder& f) {
        return Args{"observability", f.sequence(), "--config",
                    f.input("cal.json", R"({"initial_estimate": "estimate.json"})"), "--json",
                    f.out("observability.json")};
      },
      1, [](const CaseFolder& f) { return Args{f.in("estimate.json") + ": ", "cannot open file for reading"}; });
  add("observability", "--json in an unwritable folder",
      [=](const CaseFolder& f) {
        return Args{"observability", f.sequence(), "--json", f.unwritable_folder() + "/observability.json"};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.unwritable_folder() + "/observability.json: ", "cannot open output for writing"};
      });
  add("observability", "usage: negative rank safety",
      [=](const CaseFolder& f) { return Args{"observability", f.sequence(), "--rank-safety", "-1"}; }, 2,
      [](const CaseFolder&) { return Args{"--rank-safety", "expected a finite number > 0, got '-1'"}; });
  add("observability", "usage: unknown model",
      [=](const CaseFolder& f) { return Args{"observability", f.sequence(), "--model", "diagonal"}; }, 2,
      [](const CaseFolder&) { return Args{"--model", "diagonal"}; });

  // ======================= compensate, export, import =======================
  add("compensate", "IMU: NaN sample",
      [=](const CaseFolder& f) {
        return Args{"compensate", f.run_with_imu(with_field(f.workspace().imu, 6, 3, "NaN")), "--params",
                    f.valid_params(), "--out", f.out("compensated")};
      },
      1, [=](const CaseFolder& f) { return Args{imu_line(6)(f)[0], "column 3 (dtheta_y): expected a finite number"}; });
  add("compensate", "parameters: wrong shape",
      [=](const CaseFolder& f) {
        return Args{"compensate", f.valid_run(), "--params",
                    f.params(R"({"gyro": {"bias": [0, 0, 0], "scale_factor_error": 0}})"), "--out",
                    f.out("compensated")};
      },
      1,
      [](const CaseFolder& f) {
        return Args{f.in("params.json") + ": gyro.scale_factor_error: ", "expected an array of 3 numbers"};
      });
  add("export", "parameters: truncated JSON",
      [=](const CaseFolder& f) {
        return Args{"export", f.params(f.workspace().truth.substr(0, 60)), "--format", "kalibr", "--out",
                    f.out("imu.yaml")};
      },
      1, [](const CaseFolder& f) { return Args{f.in("params.json") + ": line ", "malformed JSON"}; });
  add("export", "usage: unknown format",
      [=](const CaseFolder& f) { return Args{"export", f.valid_params(), "--format", "matlab"}; }, 2,
      [](const CaseFolder&) { return Args{"matlab"}; });
  add("import", "PSINS text: a field that is not a number",
      [=](const CaseFolder& f) {
        return Args{"import", "psins",
                    f.input("imu.txt", "0 0 0 0 0 0.098 0.01\n0 0 0 0 0 0.098 0.02\n0 0 0 0 0 x 0.03\n"), "--out",
                    f.out("imu.csv")};
      },
      1, [](const CaseFolder& f) { return Args{f.in("imu.txt") + ": line 3: ", "field 6: expected a number, got \"x\""}; });
  add("import", "PSINS text: an infinite value",
      [=](const CaseFolder& f) {
        return Args{"import", "psins",
                    f.input("imu.txt", "0 0 0 0 0 0.098 0.01\n0 0 inf 0 0 0.098 0.02\n"), "--out", f.out("imu.csv")};
      },
      1, [](const CaseFolder& f) { return Args{f.in("imu.txt") + ": line 2: ", "column wm_z: expected a finite number, got inf"}; });

  // ======================= the executable =======================
  add("sinscal", "usage: no subcommand", [](const CaseFolder&) { return Args{}; }, 2,
      [](const CaseFolder&) { return Args{"subcommand"}; });
  add("sinscal", "usage: unknown subcommand (a typo)", [](const CaseFolder&) { return Args{"calibrat", "run.json"}; },
      2, [](const CaseFolder&) { return Args{"unknown command \"calibrat\"", "expected one of", "calibrate"}; });
  return cases;
}

/// Every file and folder under `root` with its content ("<dir>" for folders), to compare the
/// state before and after a case.
std::map<std::string, std::string> snapshot(const fs::path& root) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, fs::directory_options::skip_permission_denied, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string name = fs::relative(it->path(), root).string();
    files[name] = it->is_directory() ? std::string("<dir>") : read_text_file(it->path());
  }
  return files;
}

std::size_t count_lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

struct Outcome {
  CommandResult result;
  std::vector<std::string> message;
  std::vector<std::string> argv;
};

/// Runs one case in a fresh folder and checks the contract; returns what happened.
Outcome run_case(const Workspace& workspace, const Case& c, std::size_t index) {
  const CaseFolder folder(workspace, workspace.root.path() / ("case" + std::to_string(index)));
  std::vector<std::string> argv = {kExe};
  const Args args = c.prepare(folder);
  argv.insert(argv.end(), args.begin(), args.end());
  const std::map<std::string, std::string> before = snapshot(folder.path());
  Outcome outcome{run_command(argv), c.message(folder), argv};
  const CommandResult& r = outcome.result;

  INFO("case: " << c.command << ": " << c.defect);
  INFO(r.describe());
  CHECK(r.signal == 0);
  CHECK(r.exit_status == c.status);
  CHECK(r.out.empty());  // nothing on stdout: no half-printed result table
  if (c.status == 1) {
    // One message, one line: "sinscal: error: FILE: WHERE: WHAT".
    CHECK_THAT(r.err, Catch::StartsWith("sinscal: error: "));
    CHECK(count_lines(r.err) == 1);
    CHECK_THAT(r.err, Catch::EndsWith("\n"));
  } else {
    CHECK_FALSE(r.err.empty());
    CHECK(count_lines(r.err) <= kMaxUsageLines);
  }
  // The pieces of the message, in order.
  std::size_t position = 0;
  for (const std::string& piece : outcome.message) {
    INFO("expected in the message (in order): " << piece);
    const std::size_t found = r.err.find(piece, position);
    CHECK(found != std::string::npos);
    if (found != std::string::npos) position = found + piece.size();
  }
  // Nothing created, nothing changed: no result, no partial output, no temporary, not even an
  // empty output folder.
  const std::map<std::string, std::string> after = snapshot(folder.path());
  for (const auto& [name, content] : before) {
    INFO("file before the case: " << name);
    CHECK((after.count(name) == 1 && after.at(name) == content));
  }
  for (const auto& [name, content] : after) {
    INFO("new after the case: " << name);
    CHECK(before.count(name) == 1);
  }
  // A read-only folder made by unwritable_folder() would stop the cleanup of the case folder.
  std::error_code ec;
  if (fs::exists(folder.in("read_only"), ec)) fs::permissions(folder.in("read_only"), fs::perms::owner_all, ec);
  return outcome;
}

/// The valid workspace is accepted by the commands the cases break (so each case fails for its
/// own defect only).
void check_workspace_is_valid(const Workspace& w, const std::string& command) {
  const TemporaryDirectory out;
  std::vector<std::vector<std::string>> runs;
  if (command == "calibrate") {
    runs.push_back({kExe, "calibrate", w.root.file("run/run.json"), "--out", out.file("r.json"), "--history",
                    out.file("h.csv"), "--quiet"});
    write_text_file(out.file("cal.json"), kConfig);
    runs.push_back({kExe, "calibrate", w.root.file("run/run.json"), "--out", out.file("r2.json"), "--config",
                    out.file("cal.json"), "--quiet"});
    runs.push_back({kExe, "calibrate", w.root.file("program/run.json"), "--out", out.file("r3.json"), "--quiet"});
  } else if (command == "simulate") {
    runs.push_back({kExe, "simulate", w.root.file("sequence.json"), "--imu", kNavigationImu, "--out", out.file("run"),
                    "--quiet"});
  } else if (command == "decompose") {
    runs.push_back({kExe, "decompose", w.root.file("run/truth.json"), "--json", out.file("d.json")});
  } else if (command == "navigate") {
    runs.push_back({kExe, "navigate", w.root.file("run/truth.json"), "--hours", "0.01", "--json", out.file("n.json"),
                    "--series", out.file("series")});
  } else if (command == "observability") {
    runs.push_back({kExe, "observability", w.root.file("sequence.json"), "--json", out.file("o.json")});
  }
  for (const auto& argv : runs) {
    const CommandResult r = run_command(argv);
    INFO(r.describe());
    REQUIRE(r.exit_status == 0);
  }
}

void run_catalogue_of(const std::string& command) {
  const Workspace workspace;
  check_workspace_is_valid(workspace, command);
  const std::vector<Case> cases = catalogue();
  std::size_t ran = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    if (cases[i].command != command) continue;
    run_case(workspace, cases[i], i);
    ++ran;
  }
  CHECK(ran > 0);
}

}  // namespace

TEST_CASE("catalogue: the whole catalogue has at least 20 cases and every command", "[cli][trust][catalogue]") {
  const std::vector<Case> cases = catalogue();
  constexpr std::size_t kMinimumCases = 20;  // required
  CHECK(cases.size() >= kMinimumCases);
  for (const char* command :
       {"simulate", "calibrate", "decompose", "navigate", "observability", "compensate", "export", "import"}) {
    INFO(command);
    CHECK(std::count_if(cases.begin(), cases.end(), [&](const Case& c) { return c.command == command; }) > 0);
  }
}

TEST_CASE("catalogue: simulate", "[cli][trust][catalogue]") { run_catalogue_of("simulate"); }
TEST_CASE("catalogue: calibrate", "[cli][trust][catalogue]") { run_catalogue_of("calibrate"); }
TEST_CASE("catalogue: decompose", "[cli][trust][catalogue]") { run_catalogue_of("decompose"); }
TEST_CASE("catalogue: navigate", "[cli][trust][catalogue]") { run_catalogue_of("navigate"); }
TEST_CASE("catalogue: observability", "[cli][trust][catalogue]") { run_catalogue_of("observability"); }
TEST_CASE("catalogue: compensate, export, import", "[cli][trust][catalogue]") {
  run_catalogue_of("compensate");
  run_catalogue_of("export");
  run_catalogue_of("import");
}
TEST_CASE("catalogue: the executable", "[cli][trust][catalogue]") { run_catalogue_of("sinscal"); }

// Prints the catalogue as the Markdown table of docs/trust.md (not run by default).
TEST_CASE("catalogue: print the table for docs/trust.md", "[.print_catalogue]") {
  const Workspace workspace;
  const std::vector<Case> cases = catalogue();
  const std::string root = workspace.root.path().string();
  const auto shorten = [&](const std::string& text) {
    // Paths as the user wrote them, without the temporary folder: ".../case12/in/imu.csv" -> "imu.csv".
    std::string shown;
    for (std::size_t i = 0; i < text.size();) {
      if (text.compare(i, root.size(), root) == 0) {
        std::size_t j = i + root.size();
        while (j < text.size() && text[j] != ' ' && text[j] != ':' && text[j] != '\n') {
          if (text.compare(j, 4, "/in/") == 0 || text.compare(j, 5, "/out/") == 0) {
            j = text.find('/', j + 1) + 1;
            break;
          }
          ++j;
        }
        i = j;
        continue;
      }
      const char c = text[i++];
      if (c == '|') {
        shown += "\\|";
      } else if (c == '`') {
        shown += '\'';
      } else if (c == '\n') {
        if (i < text.size()) shown += ' ';
      } else {
        shown += c;
      }
    }
    return shown;
  };
  std::cout << "| # | command | defect | exit | message on stderr |\n|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Outcome outcome = run_case(workspace, cases[i], i);
    std::cout << "| " << i + 1 << " | " << cases[i].command << " | " << cases[i].defect << " | "
              << outcome.result.exit_status << " | `" << shorten(outcome.result.err) << "` |\n";
  }
}
