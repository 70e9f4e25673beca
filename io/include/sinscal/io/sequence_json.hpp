// The sequence JSON of docs/formats.md section 4 (a turntable program; read and written) and the "site" object
// it shares with the run manifest:
//   { "site": {"latitude_deg": 45.75, "longitude_deg": 126.63, "height_m": 150.0, "gravity_mps2": null},
//     "rate_hz": 100,
//     "initial_attitude": {"q_n_b": [1, 0, 0, 0]},
//     "steps": [ {"dwell_s": 300},
//                {"rotate": {"axis": "x", "frame": "body", "angle_deg": 90, "rate_dps": 10}},
//                {"rotate": {"axis": "z", "frame": "navigation", "angle_deg": -90, "rate_dps": 10,
//                            "accel_dps2": 5}} ] }
// "initial_attitude" may be omitted (identity); q_n_b is Hamilton, scalar first, |q| = 1 within
// 1e-6 (normalised on reading). "gravity_mps2" null or absent: normal gravity. "description" (a
// string) is allowed at the top level; any other unknown member is an error (it catches typos).
// Every error names the file and the JSON path, e.g.
//   seq.json: steps[3].rotate.rate_dps: expected a positive number, got 0
//   seq.json: steps[1].dwell_s: 0.015 s = 1.5 samples at 100 Hz: expected a whole number of samples
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sinscal/filter/commanded_program.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/mechanization/turntable.hpp"

namespace sinscal::io {

/// The site of a sequence or a run manifest.
struct Site {
  Geodetic position;      // latitude/longitude [rad], height [m]
  GravityModel gravity;   // surveyed value or normal gravity
};

/// Reads {"latitude_deg", "longitude_deg", "height_m", "gravity_mps2"?}: latitude in [-90, 90],
/// longitude in [-180, 360], height in [-1e4, 1e5] m, gravity in [9.7, 9.9] m/s^2 or null.
Site read_site(const JsonView& site);
/// The same object for writing (gravity_mps2 null for normal gravity).
nlohmann::json site_to_json(const Site& site);

/// Reads and validates a sequence document (see above).
TurntableSequence read_sequence(const JsonView& root);
/// Loads a sequence file and reads it.
TurntableSequence load_sequence(const std::string& path);

/// Reads a sequence document as the program of a run with a program reference (run_manifest.hpp):
/// the same document, with partial knowledge allowed in the steps: a dwell may omit its duration
/// ({"dwell": {}}), a rotation its rate_dps (and accel_dps2), and {"reposition": {}} is a motion
/// nobody measured (a hand placing the IMU on its next face). "rate_hz" is optional and durations
/// need not be whole samples (the timing comes from the data). `angle_sigma` [rad] is stored.
TableProgram read_program(const JsonView& root, double angle_sigma);
/// Loads a program file and reads it.
TableProgram load_program(const std::string& path, double angle_sigma);

/// Loads a sequence file and lays out its trajectory; a library-level rejection (which read_sequence
/// should already have caught) is reported as an InputError naming the file.
TurntableTrajectory load_trajectory(const std::string& path);

/// A sequence as a docs/formats.md section 4 document (angles and rates in the shortest decimal degrees that
/// read back to the same radians; `description` omitted when empty). read_sequence(sequence_to_json(s))
/// gives back s.
nlohmann::json sequence_to_json(const TurntableSequence& sequence, const std::string& description = "");

}  // namespace sinscal::io
