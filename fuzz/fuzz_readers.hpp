// The file readers as fuzz targets (docs/trust.md): each target writes the input bytes to a file in
// a private scratch folder and reads it through the same io entry point the command line uses
// (the readers take paths, and the path itself matters: a manifest's data files and a config's
// "initial_estimate" are looked up beside it). The expected outcomes are "accepted" and
// "rejected with io::InputError"; anything else escapes and is a finding: another exception type
// (the CLI would print a message that names no file), a broken invariant of an accepted input
// (std::logic_error from require()), or a crash / sanitizer report.
//
// Shared by the libFuzzer driver (fuzz/fuzz_target.cpp, one executable per reader) and the Catch2
// test that replays the committed corpus and every regression input
// (tests/cli/test_trust_fuzz_regressions.cpp), so a crash found by fuzzing stays fixed.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/reference_csv.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"
#include "sinscal/simulator/imu_spec.hpp"

namespace sinscal::fuzz {

enum class Outcome { accepted, rejected };

/// A broken invariant of an accepted input: a reader bug, reported like a crash.
inline void require(bool condition, const char* what) {
  if (!condition) throw std::logic_error(std::string("fuzz invariant broken: ") + what);
}

// Files placed beside every input, so that inputs naming them (a manifest's "imu" and "reference",
// a config's "initial_estimate") can reach the success paths.
inline constexpr const char* kSiblingImu =
    "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n"
    "0.01,1e-07,2e-07,3e-07,1e-05,2e-05,0.0980665\n"
    "0.02,1e-07,2e-07,3e-07,1e-05,2e-05,0.0980665\n";
inline constexpr const char* kSiblingReference = "t,qw,qx,qy,qz\n0.01,1,0,0,0\n0.02,1,0,0,0\n";
inline constexpr const char* kSiblingParams =
    "{\"gyro\": {\"bias\": [0, 0, 0], \"scale_factor_error\": [0, 0, 0],"
    " \"installation\": [[0, 0, 0], [0, 0, 0], [0, 0, 0]]},"
    " \"accelerometer\": {\"bias\": [0, 0, 0], \"scale_factor_error\": [0, 0, 0],"
    " \"installation\": [[0, 0, 0], [0, 0, 0], [0, 0, 0]]}}";

inline void write_bytes(const std::string& path, const void* data, std::size_t size) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) throw std::runtime_error("fuzz scratch: cannot write " + path + ": " + std::strerror(errno));
  const char* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      throw std::runtime_error("fuzz scratch: write error on " + path);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  ::close(fd);
}

/// A private folder under the system temporary directory (TMPDIR; /dev/shm makes fuzzing a little
/// faster) holding the sibling files; removed on destruction.
class Scratch {
 public:
  Scratch() {
    std::string pattern = (std::filesystem::temp_directory_path() / "sinscal_fuzz_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("fuzz scratch: mkdtemp failed: " + std::string(std::strerror(errno)));
    }
    folder_ = pattern;
    write_bytes(file("imu.csv"), kSiblingImu, std::strlen(kSiblingImu));
    write_bytes(file("reference.csv"), kSiblingReference, std::strlen(kSiblingReference));
    write_bytes(file("params.json"), kSiblingParams, std::strlen(kSiblingParams));
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(folder_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  std::string file(const std::string& name) const { return (folder_ / name).string(); }

 private:
  std::filesystem::path folder_;
};

// ---- the readers, as the command line calls them ----

inline Outcome read_imu_csv(const std::string& path) {
  // The options of calibrate (nominal step from the manifest, or bridged gaps) and the default.
  io::TimeSeriesOptions nominal;
  nominal.nominal_interval = 0.01;
  io::TimeSeriesOptions gaps;
  gaps.gap_tolerance = std::numeric_limits<double>::infinity();
  // Accepted if any of the option sets reads the whole file.
  Outcome outcome = Outcome::rejected;
  for (const io::TimeSeriesOptions& options : {io::TimeSeriesOptions{}, nominal, gaps}) {
    try {
      io::ImuCsvReader reader(path, options);
      ImuSample s;
      double previous = -std::numeric_limits<double>::infinity();
      while (reader.next(s)) {
        require(std::isfinite(s.t) && s.dtheta.allFinite() && s.dv.allFinite(), "IMU sample not finite");
        require(s.t > previous, "IMU times not increasing");
        previous = s.t;
      }
      outcome = Outcome::accepted;
    } catch (const io::InputError&) {
    }
  }
  return outcome;
}

// |q| after the reader's normalisation: a few ulp.
inline constexpr double kNormalisedTolerance = 1e-12;

inline Outcome read_reference_csv(const std::string& path) {
  io::TimeSeriesOptions gaps;  // calibrate's options for the reference (decimated / irregular)
  gaps.gap_tolerance = std::numeric_limits<double>::infinity();
  Outcome outcome = Outcome::rejected;  // accepted if either option set reads the whole file
  for (const io::TimeSeriesOptions& options : {io::TimeSeriesOptions{}, gaps}) {
    try {
      io::ReferenceCsvReader reader(path, options);
      ReferenceSample s;
      while (reader.next(s)) {
        require(std::isfinite(s.t) && s.q_n_b.coeffs().allFinite(), "reference sample not finite");
        require(std::abs(s.q_n_b.norm() - 1.0) < kNormalisedTolerance, "reference quaternion not normalised");
      }
      outcome = Outcome::accepted;
    } catch (const io::InputError&) {
    }
    // The gimbal-angle formats (t,outer,middle,inner and the _deg one), default geometry.
    try {
      io::GimbalReferenceCsvReader reader(path, options, TurntableGeometry{});
      ReferenceSample s;
      while (reader.next(s)) {
        require(std::isfinite(s.t) && s.q_n_b.coeffs().allFinite(), "gimbal reference sample not finite");
        require(std::abs(s.q_n_b.norm() - 1.0) < kNormalisedTolerance, "gimbal reference quaternion not normalised");
      }
      outcome = Outcome::accepted;
    } catch (const io::InputError&) {
    }
  }
  return outcome;
}

inline Outcome read_params_json(const std::string& path) {
  ImuParameters parameters;
  try {
    parameters = io::load_imu_parameters(path);
  } catch (const io::InputError&) {
    return Outcome::rejected;
  }
  // What the writers do with an accepted file must not fail, and the file they write reads back
  // to the same numbers.
  const std::string text = io::dump_json(io::imu_parameters_to_json(parameters));
  const ImuParameters again = io::read_imu_parameters(io::JsonView(nlohmann::json::parse(text), "round trip"));
  require(again.gyro.installation == parameters.gyro.installation &&
              again.accelerometer.bias == parameters.accelerometer.bias,
          "parameter file does not read back exactly");
  // sinscal decompose: a decomposition the library refuses is reported by the CLI as an
  // InputError naming the file (cli/cmd_decompose.cpp decompose_or_throw).
  try {
    const PolarDecomposition gyro = decompose_installation(parameters.gyro.installation);
    const PolarDecomposition accelerometer = decompose_installation(parameters.accelerometer.installation);
    (void)io::dump_json(io::decomposition_to_json(gyro, accelerometer));
  } catch (const std::invalid_argument&) {
    return Outcome::rejected;
  }
  return Outcome::accepted;
}

inline Outcome read_sequence_json(const std::string& path) {
  try {
    const TurntableTrajectory trajectory = io::load_trajectory(path);
    require(trajectory.sample_count() > 0 && std::isfinite(trajectory.duration()), "empty trajectory");
  } catch (const io::InputError&) {
    return Outcome::rejected;
  }
  return Outcome::accepted;
}

inline Outcome read_imu_spec_json(const std::string& path) {
  ImuSpec spec;
  try {
    spec = io::load_imu_spec(path);
  } catch (const io::InputError&) {
    return Outcome::rejected;
  }
  // sinscal simulate draws the truth and writes it as truth.json: an accepted spec must give a
  // finite truth (a non-finite one would make the writer fail with a message naming no input).
  validate(spec);
  const ImuParameters truth = draw_parameters(spec, 1);
  (void)io::dump_json(io::imu_parameters_to_json(truth));
  return Outcome::accepted;
}

inline Outcome read_run_manifest(const std::string& path) {
  try {
    const io::RunManifest manifest = io::load_run_manifest(path);
    (void)io::dump_json(io::run_manifest_to_json(manifest));
  } catch (const io::InputError&) {
    return Outcome::rejected;
  }
  return Outcome::accepted;
}

inline Outcome read_calibration_config(const std::string& path) {
  CalibrationConfig config;
  try {
    io::load_calibration_config(path, config);
  } catch (const io::InputError&) {
    return Outcome::rejected;
  }
  // calibrate writes the settings into the result: they must be writable.
  (void)io::dump_json(io::calibration_settings_to_json(config));
  return Outcome::accepted;
}

struct ReaderTarget {
  const char* name;       // fuzz_<name>, fuzz/corpus/<name>/, tests/fuzz_regressions/<name>/
  const char* file_name;  // the name the input gets in the scratch folder
  Outcome (*read)(const std::string& path);
};

inline const std::vector<ReaderTarget>& reader_targets() {
  static const std::vector<ReaderTarget> targets = {
      {"imu_csv", "imu_input.csv", &read_imu_csv},
      {"reference_csv", "reference_input.csv", &read_reference_csv},
      {"params_json", "params_input.json", &read_params_json},
      {"sequence_json", "sequence_input.json", &read_sequence_json},
      {"imu_spec_json", "imu_spec_input.json", &read_imu_spec_json},
      {"run_manifest", "run.json", &read_run_manifest},
      {"calibration_config", "cal.json", &read_calibration_config},
  };
  return targets;
}

inline const ReaderTarget& reader_target(std::string_view name) {
  for (const ReaderTarget& target : reader_targets()) {
    if (name == target.name) return target;
  }
  throw std::invalid_argument("no fuzz target named " + std::string(name));
}

/// The lowest free file descriptor: it rises if a reader leaks descriptors.
inline int lowest_free_descriptor() {
  const int probe = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (probe >= 0) ::close(probe);
  return probe;
}

/// Runs one input through a reader (the scratch folder is made once per process), and checks
/// that the reader closed every file it opened.
inline Outcome run_input(const ReaderTarget& target, const void* data, std::size_t size) {
  static const Scratch scratch;
  const std::string path = scratch.file(target.file_name);
  write_bytes(path, data, size);
  // Compared around the call only: libFuzzer and the sanitizers open descriptors of their own
  // (the symbolizer's pipes) between inputs.
  const int free_descriptor = lowest_free_descriptor();
  const Outcome outcome = target.read(path);
  require(lowest_free_descriptor() <= free_descriptor, "a reader leaked a file descriptor");
  return outcome;
}

}  // namespace sinscal::fuzz
