// `sinscal import psins`: PSINS IMU data into the SPEC imu.csv.
//
// PSINS keeps IMU data as an array with one sample a row, imu = [wm(3), vm(3), t] (psins imuclbt.m,
// imuadderr.m: "imu - raw SIMU data = [wm, vm, t]", ts = diff(imu(1:2,end))): angle increments wm
// [rad] and velocity increments vm [m/s] over the interval ending at t [s], in the IMU's axes, the
// same meaning as the SPEC file. Accepted files:
//   text:   one row per line, 7 numbers (wm vm t) or 6 numbers (wm vm, then --rate-hz gives
//           t = k / rate, k = 1, 2, ...), separated by spaces, tabs, commas or semicolons (MATLAB
//           save -ascii, dlmwrite, writematrix); blank lines and lines starting with % or # skipped.
//   binary: 7 numbers a record, no header, the machine's byte order (little-endian here), either
//           float64 (PSINS binfile: fwrite(fid, imu', 'double'), 56-byte records) or float32 (PSINS
//           binfile32: fwrite(fid, imu', 'float'), 28-byte records). The precision is given or
//           detected: each layout the file size allows is read over its first records and kept
//           only if the reading is plausible (finite numbers, strictly increasing times, a median
//           step between 1 us and 10 s, every step within [1/2, kMaxGapSteps] of the median,
//           increments below pi rad and 1000 m/s); exactly one layout must be.
// Every row is checked like the CSV readers do (imu_csv.hpp): the number of fields, finite numbers,
// increasing times with a step within gap_tolerance of the nominal step (the --rate-hz interval, or
// the median of the file's first steps), plus the quantisation of the stored time (two spacings of
// float32 at t: 6.1e-5 s at t = 1000 s). With allow_gaps a longer step is a gap (counted), but a
// step shorter than the nominal one or longer than kMaxGapSteps nominal steps is still an error.
// rebuild_time replaces each time stamp by the nearest point of a grid of the given rate (float32
// time stamps carry up to one float32 spacing of error): the grid k / rate when the first stamp
// lies on it within its own rounding (PSINS writes t = k ts), else t_1 + k / rate; a stamp farther
// than a quarter step from the grid is an error. Errors name the file and the line (text) or the record (binary).
// Streaming: memory does not grow with the file.
#pragma once

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>

namespace sinscal::interop {

enum class PsinsPrecision { automatic, float32, float64 };

/// A step longer than this many nominal steps is never a gap but a broken time column.
inline constexpr double kMaxGapSteps = 1e4;

struct PsinsImportOptions {
  std::optional<double> rate_hz;   // nominal rate [Hz]; required for 6-column text files and rebuild_time
  bool binary = false;             // PSINS binfile / binfile32 layout instead of text
  PsinsPrecision precision = PsinsPrecision::automatic;  // binary only
  double gap_tolerance = 0.01;     // allowed |dt - nominal| / nominal [-]
  bool allow_gaps = false;         // longer steps (up to kMaxGapSteps nominal steps) are gaps, not errors
  bool rebuild_time = false;       // t <- t_1 + k / rate_hz, k the nearest grid index
};

struct PsinsImportSummary {
  std::size_t rows = 0;
  std::size_t columns = 0;        // 6 or 7
  PsinsPrecision precision = PsinsPrecision::float64;  // of the binary records (float64 for text)
  std::string detection;          // binary: how the precision was chosen (which readings were tried)
  double t_first = 0.0;           // [s] (as written)
  double t_last = 0.0;            // [s] (as written)
  double nominal_interval = 0.0;  // [s] (0 for a one-row file without a rate)
  std::size_t gaps = 0;           // steps longer than nominal (allow_gaps)
  double largest_step = 0.0;      // [s] in the file's own time stamps
  double largest_time_correction = 0.0;  // rebuild_time: largest |t_written - t_file| [s]
};

/// Converts `path` and writes imu.csv rows (header first) to `out`. Throws InputError on bad data
/// and std::invalid_argument on contradictory options.
PsinsImportSummary import_psins(const std::string& path, const PsinsImportOptions& options, std::ostream& out);

}  // namespace sinscal::interop
