// The turntable file of `sinscal design --table TABLE.json` (what the table can do); the design's
// sequence file is written by io::sequence_to_json (io/sequence_json.hpp).
//
//   { "description": "two-axis rate table, vertical outer axis",      (optional)
//     "kind": "two-axis",                       "three-axis", "two-axis" or "single-axis"
//     "rotations": [ {"axis": "x", "frame": "body"},                  the rotations it can make:
//                    {"axis": "z", "frame": "navigation"} ],          1 (single-axis), <= 2 (two-axis)
//     "max_rate_dps": 10,                       cruise rate of the designed rotations [deg/s]
//     "max_accel_dps2": 5,                      angular acceleration [deg/s^2]; null or absent: instant
//     "min_dwell_s": 10,                        shortest dwell [s]
//     "mountings": [ {"q_n_b": [1, 0, 0, 0]} ], initial attitudes of the fixture (default: identity);
//                                               a single-axis table tilts the IMU with them
//     "site": {... as in a sequence ...},       optional: the baseline sequence's site otherwise
//     "rate_hz": 100 }                          optional: the baseline sequence's IMU rate otherwise
// Unknown members are errors; every error names the file and the JSON path.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "sinscal/design/search.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/sequence_json.hpp"

namespace sinscal::runs {

enum class TableKind { three_axis, two_axis, single_axis };

const char* to_string(TableKind kind);

/// A table file as read: the table, its kind, and whether it named its own site and rate.
struct TableFile {
  design::Table table;
  TableKind kind = TableKind::three_axis;
  std::string description;
  bool has_site = false;     // false: table.site / gravity are defaults (the caller fills them in)
  bool has_rate = false;     // false: table.rate_hz is the default (the caller fills it in)
};

/// Reads and validates a table document (see above).
TableFile read_table(const io::JsonView& root);
/// Loads a table file and reads it.
TableFile load_table(const std::string& path);

}  // namespace sinscal::runs
