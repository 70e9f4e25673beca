// A simulated turntable run written to a folder: what `sinscal simulate` and the Python module's
// sinscal.simulate() both call. Writes DIR/imu.csv, DIR/reference.csv (unless no_reference),
// DIR/truth.json and DIR/run.json, each streamed to a temporary name and renamed into place only
// after everything was written (run.json last, so a run.json always names complete data).
// With imu_axes / imu_units / a spec "quantisation", imu.csv is written in the IMU's own axes and
// units (io/imu_layout.hpp, the manifest says which); the spec's errors and truth.json are in the
// IMU's own axes, the simulation itself runs in b (noise drawn per b axis).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace sinscal::runs {

/// The options of `sinscal simulate` (docs/formats.md "simulate").
struct SimulateRequest {
  std::string sequence_path;  // SEQUENCE.json
  std::string imu_spec_path;  // IMU_SPEC.json
  std::string out_dir;        // DIR (created if missing)
  std::uint64_t seed = 1;
  bool no_noise = false;
  std::string gimbal_config;  // CAL.json with a "turntable" geometry: write the reference as gimbal angles
  bool no_reference = false;  // write no reference at all (reference_kind "none")
  std::string imu_axes;       // "y,x,-z": the IMU's own axes in b (empty: right-forward-up)
  std::string imu_units;      // "gyro=deg/s,accelerometer=g" (empty: rad and m/s increments)
  // A host clock's time-stamp jitter (docs/simulator.md "Hand sessions"): each row but the first and
  // the last, with probability clock_jitter_fraction, is stamped early by a uniform (0, clock_jitter]
  // [s]; the rows hold the true rates over the sensor's own (uniform) interval, so imu_units must be
  // rates for both triads. 0: exact stamps.
  double clock_jitter = 0.0;
  double clock_jitter_fraction = 0.1;
  std::size_t progress_steps = 0;                               // on_progress calls over the run (0: at the end only)
  std::function<void(std::size_t done, std::size_t total)> on_progress;  // samples done, samples in all
};

struct SimulateOutcome {
  std::size_t samples = 0;
  double duration = 0.0;  // [s]
  double rate_hz = 0.0;
  std::size_t steps = 0;  // segments of the sequence
  bool noise = true;
  std::string imu, reference, truth, manifest;  // the files written (reference empty without one)
};

/// Reads and validates every input before touching the output folder. Throws InputError naming the
/// file and JSON path on bad input; an error on the way removes the temporaries and leaves earlier
/// files of DIR untouched.
SimulateOutcome simulate_run(const SimulateRequest& request);

}  // namespace sinscal::runs
