// The IMU's own axes and units in a run (docs/formats.md section 4, run.json "imu_axes" and "imu_units"), and
// the layer that turns imu.csv rows written that way into what the calibrator replays: increments
// in rad and m/s along the body axes b (right-forward-up).
//
//   "imu_axes": ["y", "x", "-z"]   entry i names the b axis (with its sign) along which the IMU's own
//                                  axis i points: C_b_imu has column i = that signed unit vector
//                                  (mechanization/imu_axes.hpp); a signed permutation with det +1.
//   "imu_units": {"gyro": U, "accelerometer": U}
//        increments: "rad", "deg", "arcsec" | "m/s"
//        rates:      "rad/s", "deg/s", "deg/h" | "m/s^2", "g", "mg" (g = 9.80665 m/s^2)
//        counts:     {"pulse_weight": "0.5 arcsec"} | {"pulse_weight": "1e-4 m/s"} (a quantity, > 0)
//        ADC counts: {"count_weight": "1.598e-4 rad/s", "count_zero": 32768} (a rate or a specific force
//                    per count, > 0; count_zero a number or an array of 3): a rate of
//                    (count - count_zero) * count_weight
// Defaults: ["x", "y", "z"], "rad" and "m/s" increments (the SPEC file as it always was).
//
// One row of imu.csv (columns dtheta_* and dv_*, whatever they hold) becomes, with T = C_b_imu,
//   increment_imu = value * unit               (increments)
//                 = value * unit * dt_k        (rates: dt_k = t_k - t_{k-1}, the row's own interval)
//                 = (value - count_zero) * count_weight * dt_k   (ADC counts: a rate)
//                 = value * pulse_weight       (counts)
//   increment_b   = T increment_imu
// The first row has no previous time stamp: its interval is the nominal one, 1 / "rate_hz" of the
// manifest, or else the interval to the second row (t_2 - t_1); a file of one row of rates without
// "rate_hz" is an input error. Only rates need the interval; increments and counts do not.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/mechanization/imu_axes.hpp"

namespace sinscal::io {

enum class ImuTriad { gyro, accelerometer };

/// What a column holds.
enum class ImuOutputKind { increment, rate, count };

/// The unit of the three columns of one triad.
struct ImuChannelUnit {
  ImuOutputKind kind = ImuOutputKind::increment;
  /// SI per unit: [rad] or [m/s] per unit (increment), [rad/s] or [m/s^2] per unit (rate),
  /// the pulse weight [rad] or [m/s] per count (count).
  double si_per_unit = 1.0;
  std::string name;  // as written in run.json ("deg/s"; empty for counts)
  /// ADC counts (kind rate, si_per_unit the count weight [rad/s] or [m/s^2] per count): the count of
  /// zero rate per axis. Empty for every other unit.
  std::optional<Vector3> count_zero;
};

struct ImuLayout {
  std::array<std::string, 3> axes{"x", "y", "z"};  // as written, normalised ("-z", never "+z")
  Matrix3 C_b_imu = Matrix3::Identity();           // v_b = C_b_imu v_imu
  ImuChannelUnit gyro{ImuOutputKind::increment, 1.0, "rad", std::nullopt};
  ImuChannelUnit accelerometer{ImuOutputKind::increment, 1.0, "m/s", std::nullopt};

  bool default_axes() const { return C_b_imu == Matrix3::Identity(); }
  /// rad and m/s increments.
  bool default_units() const;
  bool is_default() const { return default_axes() && default_units(); }
  bool has_rates() const {
    return gyro.kind == ImuOutputKind::rate || accelerometer.kind == ImuOutputKind::rate;
  }
};

/// C_b_imu of three axis names ("x", "-y", "+z", ...). Throws std::invalid_argument naming the entry
/// (its index) and what was expected: not an axis name, a b axis named twice (not a permutation),
/// or determinant -1 (a left-handed set: one sign to flip).
Matrix3 imu_axes_matrix(const std::array<std::string, 3>& axes, std::size_t* bad_entry = nullptr);

/// A unit of increments or rates ("deg/s", "g", ...) for the triad; std::invalid_argument listing
/// the accepted names otherwise.
ImuChannelUnit imu_unit(const std::string& name, ImuTriad triad);
/// Counts of the given pulse weight [rad] or [m/s] (std::invalid_argument unless positive, finite).
ImuChannelUnit imu_pulse_unit(double pulse_weight);
/// Raw ADC counts of a rate: count_weight [rad/s] or [m/s^2] per count (positive, finite), the
/// count of zero rate per axis (finite); std::invalid_argument otherwise.
ImuChannelUnit imu_adc_count_unit(double count_weight, const Vector3& count_zero);

/// The optional "imu_axes" and "imu_units" members of a manifest (errors by JSON path).
ImuLayout read_imu_layout(const JsonView& manifest);
/// Writes the members that differ from the default into a manifest document.
void write_imu_layout(const ImuLayout& layout, nlohmann::json& manifest);

/// The command-line forms: "y,x,-z" and "gyro=deg/s,accelerometer=g" (either triad may be left out).
/// Throw std::invalid_argument with the message for the user.
std::array<std::string, 3> parse_imu_axes_list(const std::string& text);
void parse_imu_units_list(const std::string& text, ImuLayout& layout);

/// The SI increment of a triad's three raw values (in the IMU's axes) over an interval dt [s].
Vector3 increment_from_raw(const ImuChannelUnit& unit, const Vector3& raw, double dt);
/// The raw values that increment_from_raw turns back into `increment_imu` (counts: not rounded).
Vector3 raw_from_increment(const ImuChannelUnit& unit, const Vector3& increment_imu, double dt);

/// A raw row (IMU axes and units) as b-axis increments in rad and m/s over dt.
ImuSample body_axes_sample(const ImuLayout& layout, const ImuSample& raw, double dt);
/// A b-axis sample (rad, m/s over dt) as the row written in the layout (counts not rounded).
ImuSample layout_sample(const ImuLayout& layout, const ImuSample& sample_b, double dt);

/// The calibrator's view of a run written in a layout: rows of `raw` converted by body_axes_sample
/// with each row's own interval (see the header comment for the first row).
class BodyAxesImuSource : public ImuSource {
 public:
  /// `raw` must outlive this; `path` names the file in errors; `first_interval` [s] is 1 / rate_hz
  /// of the manifest when it has one.
  BodyAxesImuSource(ImuSource& raw, ImuLayout layout, std::optional<double> first_interval, std::string path);
  bool next(ImuSample& sample) override;
  void rewind() override;

 private:
  ImuSource* raw_;
  ImuLayout layout_;
  std::optional<double> first_interval_;
  std::string path_;
  std::optional<ImuSample> pending_;   // the second row, read ahead for the first row's interval
  std::optional<double> previous_t_;   // [s]
};

/// Where each state of a layout (estimated in b) goes in the IMU's axes: b state i becomes row
/// row[i] with sign sign[i]; names[r] is the name of row r. The rows are the layout's names
/// reordered into place when the images are the same set (full and misalignment models, or axes
/// kept in order), otherwise (the lower-triangular model with reordered axes) the b order with
/// each state renamed to its image. Identity axes give the identity map.
struct StateMapInImuAxes {
  std::vector<Eigen::Index> row;
  std::vector<double> sign;
  std::vector<std::string> names;
};
StateMapInImuAxes state_map_in_imu_axes(const StateLayout& layout, const Matrix3& C_b_imu);
/// A history record (states in b) with its states in the IMU's axes by `map`: values signed and
/// moved to their rows, sigmas moved.
HistoryRecord history_record_in_imu_axes(const HistoryRecord& record_b, const StateMapInImuAxes& map);

/// A calibration result (estimated in b) with its parameters in the IMU's own axes: the SPEC
/// parameters and the real-data terms by mechanization/imu_axes.hpp, their sigmas by the same maps
/// with |T|, and the state estimate and covariance by the same signed permutation of the states
/// (P_imu = M P_b M^T). The navigation states (in n) and the table lever arm (a position of the
/// mounting, in b) are unchanged. `state_names` receives the name of each state in the IMU's axes,
/// in the order of the result's covariance: the layout's names reordered into place when they are
/// state_map_in_imu_axes.
CalibrationResult calibration_result_in_imu_axes(const CalibrationResult& result_b, const Matrix3& C_b_imu,
                                                 std::vector<std::string>& state_names);

}  // namespace sinscal::io
