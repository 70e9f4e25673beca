// The noise analysis of a recording, from the file to the JSON and the Allan CSV: what `sinscal noise`
// and the Python module's sinscal.noise() both call, so that both write the same bytes.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sinscal/mechanization/imu_sample.hpp"
#include "sinscal/noise/imu_noise.hpp"

namespace sinscal::runs {

/// A recording for the noise analysis: every sample as increments in rad and m/s along the IMU's own
/// axes (a run manifest's imu_units applied, its imu_axes not: noise is reported per IMU axis).
struct ImuRecording {
  std::string imu_path;             // the imu.csv read
  std::vector<ImuSample> samples;
  double dt = 0.0;                  // nominal sample interval [s]
  std::size_t rescaled_rows = 0;    // jittered rows scaled to the nominal interval
};

/// Reads IMU.csv (increments in rad and m/s) or RUN.json (its imu.csv in the manifest's layout). Throws
/// InputError naming the file on bad input or with fewer than two samples.
ImuRecording read_imu_recording(const std::string& input);

/// The options of `sinscal noise` (docs/formats.md section 6, docs/noise.md).
struct NoiseRequest {
  std::string input;      // IMU.csv or RUN.json
  std::string json_path;  // the noise terms, written atomically; empty: not written
  std::string csv_path;   // the Allan curves, written atomically; empty: not written
  noise::NoiseConfig config;  // the still levels and the shortest dwell (docs/noise.md)
};

/// The still levels and the shortest dwell as `sinscal noise` and sinscal.noise() take them: a
/// quantity with its unit ("0.5 deg/s", "0.01 m/s^2", "2 s"; a bare number is SI), empty for the
/// default (docs/noise.md).
struct NoiseLevels {
  std::string still_level;        // --still-level: the gyro's still level, an angular rate (empty: the data's)
  std::string accel_still_level;  // --accel-still-level: on | |f| - g |, an acceleration (empty: the data's)
  std::string min_dwell;          // --min-dwell: the shortest still segment, a time (empty: 10 s, else 2 s)
};

/// The analysis config of those levels. A given --min-dwell is also the shortest dwell of the
/// fallback (no shorter one). Throws io::UsageError naming the option on a value that is not a
/// positive quantity of its dimension.
noise::NoiseConfig noise_config_of(const NoiseLevels& levels);

struct NoiseOutcome {
  ImuRecording recording;
  noise::ImuNoise result;
  nlohmann::json json;    // the --json file's content (always made)
  std::string allan_csv;  // the --csv file's content (made when csv_path is set)
};

/// The noise terms as --json writes them: source, dwells, per triad the terms, their sigma and slope
/// regions, not_identified, method (SI units).
nlohmann::json noise_to_json(const ImuRecording& recording, const noise::ImuNoise& result);

/// The Allan curves as --csv writes them: tau_s, independent_clusters, relative_sigma, six channels.
std::string allan_to_csv(const noise::ImuNoise& result);

/// Reads the recording, analyses it, and writes the requested files once everything is computed.
/// Throws InputError naming the file on bad input and when no still segment is long enough.
NoiseOutcome noise_run(const NoiseRequest& request);

}  // namespace sinscal::runs
