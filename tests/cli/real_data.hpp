// The public real recordings of ../shared/data/real (never copied into the repository): a test
// decompresses one into its temporary folder, or skips with a message when ../shared is absent
// (a user's clone has none); the message ends "is absent: skipped", which CTest reports as skipped
// (tests/CMakeLists.txt).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "run_command.hpp"

namespace sinscal::test {

/// The folder of the real recordings, ../shared/data/real beside the source tree unless the CMake cache
/// variable SINSCAL_REAL_DATA_DIR says otherwise (empty when absent).
inline std::filesystem::path real_data_folder() {
  const std::filesystem::path folder = SINSCAL_REAL_DATA_DIR;
  std::error_code ec;
  return std::filesystem::is_directory(folder, ec) ? folder : std::filesystem::path();
}

/// `recording`/`file`.xz decompressed into `dir` as `file`; empty when the recording is absent (the
/// caller WARNs and returns) or xz fails.
inline std::optional<std::string> real_recording(const TemporaryDirectory& dir, const std::string& recording,
                                                 const std::string& file) {
  const std::filesystem::path folder = real_data_folder();
  if (folder.empty()) return std::nullopt;
  const std::filesystem::path source = folder / recording / (file + ".xz");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(source, ec)) return std::nullopt;
  const std::string target = dir.file(file);
  const std::string command = "xz -dc '" + source.string() + "' > '" + target + "'";
  if (std::system(command.c_str()) != 0) return std::nullopt;
  return target;
}

/// imucal's Ferraris session imported into `dir` as imu.csv and run.json (102.4 Hz, the recording's
/// site and gravity, its README); empty when the recording is absent (the caller WARNs and returns).
inline std::optional<CommandResult> import_ferraris_session(const TemporaryDirectory& dir) {
  const std::optional<std::string> csv = real_recording(dir, "imucal_ferraris", "example_ferraris_session.csv");
  if (!csv) return std::nullopt;
  return run_command({SINSCAL_EXE, "import", "imucal", *csv, "--rate-hz", "102.4", "--out", dir.file("imu.csv"),
                      "--manifest", dir.file("run.json"), "--site", "49.6,11.0,280", "--gravity", "9.81", "--quiet"});
}

}  // namespace sinscal::test
