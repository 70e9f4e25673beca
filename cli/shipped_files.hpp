// Short names of the shipped data files: `sinscal simulate imupos19 --imu navigation_grade` reads
// share/sinscal/sequences/imupos19.json and share/sinscal/imus/navigation_grade.json of the
// installation (docs/formats.md "Shipped files").
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace sinscal::cli {

/// The folders searched for shipped files, in order: share/sinscal of the installation that holds
/// the running binary (found from the binary's own location, up to four folders up, so the same
/// code serves bin/sinscal and the Python module under lib/), then, for the binary in the folder the
/// build wrote it to, the source tree's data/.
std::vector<std::string> shipped_data_folders();

/// `name` itself when it names an existing file (not a folder); otherwise the first <folder>/<kind>/<name>.json
/// (or <folder>/<kind>/<name>) of shipped_data_folders(); otherwise `name` unchanged, so that the
/// reader reports the missing file by the name the user gave. kind: sequences, imus, configs, params.
std::string resolve_shipped_file(const std::string& name, const std::string& kind);

/// A CLI11 transform that applies resolve_shipped_file to an option's value.
inline CLI::Validator shipped_file(const std::string& kind) {
  return CLI::Validator(
      [kind](std::string& value) {
        value = resolve_shipped_file(value, kind);
        return std::string();
      },
      "", "shipped " + kind);
}

}  // namespace sinscal::cli
