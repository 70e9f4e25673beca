// The glitch pre-scan of a run (filter/glitch_detection.hpp has the tests): streams the IMU file
// and the reference file before the calibration passes, rejects a sample beyond the sensor's range
// (InputError naming file, line, column, value and range), finds spikes and bad reference rows,
// and gives the sources the passes read with the spikes replaced and the bad rows excluded.
// Memory is independent of the run length (robust scales by histogram, a three-sample window).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/glitch_detection.hpp"
#include "sinscal/io/imu_layout.hpp"

namespace sinscal::runs {

/// What the scan needs besides the data.
struct GlitchScanFiles {
  std::string imu_path;        // for messages
  std::string reference_path;  // for messages (empty: no reference)
  std::string imu_name;        // as the manifest names them (the result's "file")
  std::string reference_name;
  io::ImuLayout layout;            // the file's axes and units (channels are named in the IMU's axes)
  std::optional<double> nominal_interval;  // [s] 1 / rate_hz of the manifest
};

/// The site's terms the reference test needs.
struct GlitchScanSite {
  double gravity = 9.80665;            // [m/s^2]
  Vector3 omega_ie_n = Vector3::Zero();  // [rad/s]
};

/// Scans `imu` (b axes, SI; the calibrator's view) and `reference` (may be null). Returns the
/// glitches sorted by file and index. Throws InputError for a sample beyond the range and when the
/// glitches exceed config.max_glitch_fraction of the samples (the message lists them).
std::vector<Glitch> scan_glitches(ImuSource& imu, ReferenceSource* reference, const GlitchScanFiles& files,
                                  const GlitchScanSite& site, const GlitchConfig& config);

/// The spans between the neighbours of the excluded reference rows, merged, in time order.
std::vector<TimeSpan> attitude_exclusions(const std::vector<Glitch>& glitches);

/// The IMU source with the spikes of `glitches` replaced (the others ignored).
class RepairedImuSource : public ImuSource {
 public:
  RepairedImuSource(ImuSource& raw, const std::vector<Glitch>& glitches);
  bool next(ImuSample& sample) override;
  void rewind() override;

 private:
  ImuSource* raw_;
  std::vector<ImuSpike> spikes_;  // sorted by index
  std::size_t index_ = 0;       // of the next sample
  std::size_t cursor_ = 0;      // first spike not yet applied
};

/// The reference source without the rows of `glitches` that are excluded.
class ExcludingReferenceSource : public ReferenceSource {
 public:
  ExcludingReferenceSource(ReferenceSource& raw, const std::vector<Glitch>& glitches);
  bool next(ReferenceSample& sample) override;
  void rewind() override;

 private:
  ReferenceSource* raw_;
  std::vector<std::size_t> excluded_;  // sorted row indices
  std::size_t row_ = 0;
  std::size_t cursor_ = 0;
};

/// What was done with a glitch (the result's "action").
enum class GlitchAction { replaced, excluded, reinitialised };

/// One glitch as the user reads it: the file, 1-based line (the header is line 1), the channel
/// in the IMU's own axes and the size in SI.
struct GlitchReport {
  std::string file;
  std::size_t line = 0;
  double t = 0.0;          // [s]
  std::string channel;     // "dtheta_x" .. "dv_z"; "attitude" (reference row); "velocity"/"attitude" streak
  double size = 0.0;       // [rad], [m/s]; a reset: NIS per degree of freedom
  GlitchAction action = GlitchAction::replaced;  // the result's "action": "replaced", "excluded", "reinitialised"
};

GlitchReport glitch_report(const ImuSpike& spike, const GlitchScanFiles& files);
GlitchReport glitch_report(const BadReferenceRow& row, const GlitchScanFiles& files);
GlitchReport glitch_report(const NavigationReset& reset, const GlitchScanFiles& files);
GlitchReport glitch_report(const Glitch& glitch, const GlitchScanFiles& files);
/// "imu.csv line 1234 (t = 12.33 s): dtheta_x spike of 0.01 rad, replaced by the mean of its neighbours"
std::string glitch_message(const GlitchReport& report);
/// The result's "glitches" member (docs/formats.md section 4).
nlohmann::json glitches_to_json(const std::vector<GlitchReport>& reports);

}  // namespace sinscal::runs
