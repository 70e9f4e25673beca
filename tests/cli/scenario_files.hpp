// Input files the command-line tests build from the shipped data (header-only, tests/cli).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "run_command.hpp"

namespace sinscal::test {

/// data/sequences/short.json (18 rotations of the 19-position program) with every rotation ramped
/// at `accel_dps2` [deg/s^2] instead of starting and stopping at once, written to `path`; returns `path`.
/// (Instant rate jumps weaken the lever-arm and time-offset estimates: docs/calibration.md.)
inline std::string write_ramped_short_sequence(const std::string& source_dir, const std::string& path,
                                               double accel_dps2) {
  nlohmann::json seq = nlohmann::json::parse(read_text_file(source_dir + "/data/sequences/short.json"));
  for (nlohmann::json& step : seq["steps"]) {
    if (step.contains("rotate")) step["rotate"]["accel_dps2"] = accel_dps2;
  }
  write_text_file(path, seq.dump());
  return path;
}

}  // namespace sinscal::test
