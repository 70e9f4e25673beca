#include "sinscal/io/imu_layout.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/unit_strings.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::io {

namespace {

using sinscal::units::kDeg;
using sinscal::units::kPi;

struct NamedUnit {
  const char* name;
  ImuOutputKind kind;
  double si_per_unit;
};

// The units of docs/formats.md section 4 (rates times the interval are increments).
const std::vector<NamedUnit> kGyroUnits = {{"rad", ImuOutputKind::increment, 1.0},
                                           {"deg", ImuOutputKind::increment, kDeg},
                                           {"arcsec", ImuOutputKind::increment, kDeg / 3600.0},
                                           {"rad/s", ImuOutputKind::rate, 1.0},
                                           {"deg/s", ImuOutputKind::rate, kDeg},
                                           {"deg/h", ImuOutputKind::rate, kDeg / 3600.0}};
const std::vector<NamedUnit> kAccelerometerUnits = {{"m/s", ImuOutputKind::increment, 1.0},
                                                    {"m/s^2", ImuOutputKind::rate, 1.0},
                                                    {"g", ImuOutputKind::rate, kStandardGravity},
                                                    {"mg", ImuOutputKind::rate, kStandardGravity / 1e3}};

const std::vector<NamedUnit>& units_of(ImuTriad triad) {
  return triad == ImuTriad::gyro ? kGyroUnits : kAccelerometerUnits;
}

const char* triad_name(ImuTriad triad) { return triad == ImuTriad::gyro ? "gyro" : "accelerometer"; }

std::string unit_names(ImuTriad triad) {
  std::string list;
  for (const NamedUnit& u : units_of(triad)) list += (list.empty() ? "\"" : ", \"") + std::string(u.name) + "\"";
  return list;
}

// "x", "+x", "-y" -> (axis index, sign); nullopt for anything else.
std::optional<std::pair<int, double>> axis_of(const std::string& text) {
  std::string body = text;
  double sign = 1.0;
  if (!body.empty() && (body[0] == '-' || body[0] == '+')) {
    sign = body[0] == '-' ? -1.0 : 1.0;
    body = body.substr(1);
  }
  if (body.size() != 1 || body[0] < 'x' || body[0] > 'z') return std::nullopt;
  return std::make_pair(body[0] - 'x', sign);
}

std::string normalised_axis(const std::string& text) {
  const std::optional<std::pair<int, double>> axis = axis_of(text);
  return std::string(axis->second < 0.0 ? "-" : "") + static_cast<char>('x' + axis->first);
}

}  // namespace

bool ImuLayout::default_units() const {
  return gyro.kind == ImuOutputKind::increment && gyro.si_per_unit == 1.0 &&
         accelerometer.kind == ImuOutputKind::increment && accelerometer.si_per_unit == 1.0;
}

Matrix3 imu_axes_matrix(const std::array<std::string, 3>& axes, std::size_t* bad_entry) {
  Matrix3 C_b_imu = Matrix3::Zero();
  std::array<int, 3> used{-1, -1, -1};  // which IMU axis names each b axis
  for (std::size_t i = 0; i < 3; ++i) {
    if (bad_entry) *bad_entry = i;
    const std::optional<std::pair<int, double>> axis = axis_of(axes[i]);
    if (!axis) {
      throw std::invalid_argument("expected an axis of b: \"x\", \"y\", \"z\", \"-x\", \"-y\" or \"-z\", got \"" +
                                  axes[i] + "\"");
    }
    const auto b = static_cast<std::size_t>(axis->first);
    if (used[b] >= 0) {
      throw std::invalid_argument("b axis " + std::string(1, static_cast<char>('x' + axis->first)) +
                                  " is named by entries " + std::to_string(used[b]) + " and " + std::to_string(i) +
                                  ": expected each of x, y, z once (a signed permutation)");
    }
    used[b] = static_cast<int>(i);
    C_b_imu(axis->first, static_cast<Eigen::Index>(i)) = axis->second;
  }
  if (bad_entry) *bad_entry = 3;
  if (!is_proper_signed_permutation(C_b_imu)) {
    throw std::invalid_argument(
        "[\"" + axes[0] + "\", \"" + axes[1] + "\", \"" + axes[2] +
        "\"] has determinant -1 (a left-handed set of axes, a mirror image): expected a rotation of right-forward-up "
        "(determinant +1; flip one sign, e.g. forward-right-down is [\"y\", \"x\", \"-z\"])");
  }
  return C_b_imu;
}

ImuChannelUnit imu_unit(const std::string& name, ImuTriad triad) {
  for (const NamedUnit& u : units_of(triad)) {
    if (name == u.name) return {u.kind, u.si_per_unit, u.name, std::nullopt};
  }
  throw std::invalid_argument("unknown " + std::string(triad_name(triad)) + " unit \"" + name + "\": expected one of " +
                              unit_names(triad) + " or {\"pulse_weight\": " +
                              (triad == ImuTriad::gyro ? "\"0.5 arcsec\"" : "\"1e-4 m/s\"") + "}");
}

ImuChannelUnit imu_pulse_unit(double pulse_weight) {
  if (!(pulse_weight > 0.0) || !std::isfinite(pulse_weight)) {
    throw std::invalid_argument("expected a positive pulse weight, got " + format_double(pulse_weight));
  }
  return {ImuOutputKind::count, pulse_weight, "", std::nullopt};
}

ImuChannelUnit imu_adc_count_unit(double count_weight, const Vector3& count_zero) {
  if (!(count_weight > 0.0) || !std::isfinite(count_weight)) {
    throw std::invalid_argument("expected a positive count weight, got " + format_double(count_weight));
  }
  if (!count_zero.allFinite()) throw std::invalid_argument("expected a finite count_zero");
  ImuChannelUnit unit{ImuOutputKind::rate, count_weight, "", std::nullopt};
  unit.count_zero = count_zero;
  return unit;
}

namespace {

// {"count_weight": QUANTITY, "count_zero": N or [N, N, N]} of a triad (errors by JSON path).
ImuChannelUnit read_adc_count_unit(const JsonView& unit, ImuTriad triad) {
  const bool gyro = triad == ImuTriad::gyro;
  const JsonView weight = unit.at("count_weight");
  const double w = read_quantity(weight, gyro ? Dimension::angular_rate : Dimension::acceleration);
  if (!(w > 0.0)) {
    weight.fail("expected a positive count weight (" + std::string(gyro ? "an angular rate" : "a specific force") +
                " per count), got " + weight.raw().dump());
  }
  const JsonView zero = unit.at("count_zero");
  Vector3 count_zero;
  if (zero.is_number()) {
    count_zero.setConstant(zero.number());
  } else if (zero.is_array() && zero.size() == 3) {
    for (std::size_t i = 0; i < 3; ++i) {
      const JsonView entry = zero.at(i);
      if (!entry.is_number()) entry.fail_expected("a count (a number)");
      count_zero(static_cast<Eigen::Index>(i)) = entry.number();
    }
  } else {
    zero.fail_expected("the count of zero " + std::string(gyro ? "rate" : "specific force") +
                       ": a number or an array of 3 numbers (one per axis)");
  }
  return imu_adc_count_unit(w, count_zero);
}

}  // namespace

ImuLayout read_imu_layout(const JsonView& manifest) {
  ImuLayout layout;
  if (const std::optional<JsonView> axes = manifest.find("imu_axes")) {
    if (!axes->is_array() || axes->size() != 3) {
      axes->fail_expected("three axis names, e.g. [\"y\", \"x\", \"-z\"] (entry i: the b axis along which IMU axis i points)");
    }
    for (std::size_t i = 0; i < 3; ++i) {
      const JsonView entry = axes->at(i);
      if (!entry.is_string()) entry.fail_expected("an axis name \"x\", \"y\", \"z\", \"-x\", \"-y\" or \"-z\"");
      layout.axes[i] = entry.string();
    }
    std::size_t bad = 3;
    try {
      layout.C_b_imu = imu_axes_matrix(layout.axes, &bad);
    } catch (const std::invalid_argument& e) {
      if (bad < 3) axes->at(bad).fail(e.what());
      axes->fail(e.what());
    }
    for (std::string& a : layout.axes) a = normalised_axis(a);
  }
  if (const std::optional<JsonView> units = manifest.find("imu_units")) {
    if (!units->is_object()) units->fail_expected("{\"gyro\": UNIT, \"accelerometer\": UNIT}");
    reject_unknown_members(*units, {"gyro", "accelerometer"});
    for (const ImuTriad triad : {ImuTriad::gyro, ImuTriad::accelerometer}) {
      const std::optional<JsonView> unit = units->find(triad_name(triad));
      if (!unit) continue;
      ImuChannelUnit& target = triad == ImuTriad::gyro ? layout.gyro : layout.accelerometer;
      if (unit->is_string()) {
        try {
          target = imu_unit(unit->string(), triad);
        } catch (const std::invalid_argument& e) {
          unit->fail(e.what());
        }
      } else if (unit->is_object() && (unit->find("count_weight") || unit->find("count_zero"))) {
        reject_unknown_members(*unit, {"count_weight", "count_zero"});
        target = read_adc_count_unit(*unit, triad);
      } else if (unit->is_object()) {
        reject_unknown_members(*unit, {"pulse_weight"});
        const JsonView weight = unit->at("pulse_weight");
        const double w = read_quantity(weight, triad == ImuTriad::gyro ? Dimension::angle : Dimension::velocity);
        if (!(w > 0.0)) {
          weight.fail("expected a positive pulse weight (" + std::string(triad == ImuTriad::gyro ? "an angle" : "a velocity") +
                      " per count), got " + weight.raw().dump());
        }
        target = imu_pulse_unit(w);
      } else {
        unit->fail_expected("a unit name (" + unit_names(triad) +
                            "), {\"pulse_weight\": QUANTITY} or {\"count_weight\": QUANTITY, \"count_zero\": N}");
      }
    }
  }
  return layout;
}

void write_imu_layout(const ImuLayout& layout, nlohmann::json& manifest) {
  if (!layout.default_axes()) manifest["imu_axes"] = {layout.axes[0], layout.axes[1], layout.axes[2]};
  if (layout.default_units()) return;
  nlohmann::json units = nlohmann::json::object();
  const auto unit_json = [](const ImuChannelUnit& unit) {
    if (unit.count_zero) {
      const Vector3& z = *unit.count_zero;
      const nlohmann::json zero = z.x() == z.y() && z.y() == z.z() ? nlohmann::json(z.x())
                                                                   : nlohmann::json{z.x(), z.y(), z.z()};
      return nlohmann::json{{"count_weight", unit.si_per_unit}, {"count_zero", zero}};
    }
    return unit.kind == ImuOutputKind::count ? nlohmann::json{{"pulse_weight", unit.si_per_unit}}
                                             : nlohmann::json(unit.name);
  };
  units["gyro"] = unit_json(layout.gyro);
  units["accelerometer"] = unit_json(layout.accelerometer);
  manifest["imu_units"] = units;
}

std::array<std::string, 3> parse_imu_axes_list(const std::string& text) {
  std::array<std::string, 3> axes;
  std::size_t begin = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::size_t comma = text.find(',', begin);
    if ((i < 2) == (comma == std::string::npos)) {
      throw std::invalid_argument("expected three comma-separated axes of b, e.g. y,x,-z; got \"" + text + "\"");
    }
    axes[i] = text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    begin = comma + 1;
  }
  (void)imu_axes_matrix(axes);  // throws with the reason
  return axes;
}

void parse_imu_units_list(const std::string& text, ImuLayout& layout) {
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t comma = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, comma - begin);
    const std::size_t equals = item.find('=');
    const std::string triad = equals == std::string::npos ? "" : item.substr(0, equals);
    if (triad != "gyro" && triad != "accelerometer") {
      throw std::invalid_argument("expected gyro=UNIT and/or accelerometer=UNIT separated by a comma (e.g. "
                                  "gyro=deg/s,accelerometer=g), got \"" + item + "\"");
    }
    const ImuTriad which = triad == "gyro" ? ImuTriad::gyro : ImuTriad::accelerometer;
    (which == ImuTriad::gyro ? layout.gyro : layout.accelerometer) = imu_unit(item.substr(equals + 1), which);
    begin = comma + 1;
  }
}

Vector3 increment_from_raw(const ImuChannelUnit& unit, const Vector3& raw, double dt) {
  if (unit.count_zero) return Vector3((raw - *unit.count_zero) * unit.si_per_unit * dt);
  return unit.kind == ImuOutputKind::rate ? Vector3(raw * unit.si_per_unit * dt) : Vector3(raw * unit.si_per_unit);
}

Vector3 raw_from_increment(const ImuChannelUnit& unit, const Vector3& increment_imu, double dt) {
  if (unit.count_zero) return Vector3(increment_imu / (unit.si_per_unit * dt) + *unit.count_zero);
  return unit.kind == ImuOutputKind::rate ? Vector3(increment_imu / (unit.si_per_unit * dt))
                                          : Vector3(increment_imu / unit.si_per_unit);
}

ImuSample body_axes_sample(const ImuLayout& layout, const ImuSample& raw, double dt) {
  ImuSample s;
  s.t = raw.t;
  s.dtheta = in_body_axes(layout.C_b_imu, increment_from_raw(layout.gyro, raw.dtheta, dt));
  s.dv = in_body_axes(layout.C_b_imu, increment_from_raw(layout.accelerometer, raw.dv, dt));
  s.temperature_c = raw.temperature_c;
  return s;
}

ImuSample layout_sample(const ImuLayout& layout, const ImuSample& sample_b, double dt) {
  ImuSample s;
  s.t = sample_b.t;
  s.dtheta = raw_from_increment(layout.gyro, layout.C_b_imu.transpose() * sample_b.dtheta, dt);
  s.dv = raw_from_increment(layout.accelerometer, layout.C_b_imu.transpose() * sample_b.dv, dt);
  s.temperature_c = sample_b.temperature_c;
  return s;
}

BodyAxesImuSource::BodyAxesImuSource(ImuSource& raw, ImuLayout layout, std::optional<double> first_interval,
                                     std::string path)
    : raw_(&raw), layout_(std::move(layout)), first_interval_(first_interval), path_(std::move(path)) {}

bool BodyAxesImuSource::next(ImuSample& sample) {
  ImuSample raw;
  if (pending_) {
    raw = *pending_;
    pending_.reset();
  } else if (!raw_->next(raw)) {
    return false;
  }
  double dt = 0.0;
  if (previous_t_) {
    dt = raw.t - *previous_t_;
  } else if (first_interval_) {
    dt = *first_interval_;
  } else if (layout_.has_rates()) {
    ImuSample second;
    if (!raw_->next(second)) {
      throw_input_error(path_, "line 2",
                        "a single data row of rates and no sample rate (run.json \"rate_hz\"): the interval of the "
                        "first row is unknown");
    }
    dt = second.t - raw.t;
    pending_ = second;
  }
  previous_t_ = raw.t;
  sample = body_axes_sample(layout_, raw, dt);
  return true;
}

void BodyAxesImuSource::rewind() {
  raw_->rewind();
  pending_.reset();
  previous_t_.reset();
}

namespace {

// How the indices of a state name transform: each index is an axis, its sign taken or not.
struct IndexRule {
  std::vector<bool> signed_index;  // one entry per [index]; empty: the state does not change
};

std::optional<IndexRule> index_rule(const std::string& base) {
  static const std::map<std::string, IndexRule> rules = {
      {"attitude_error", {}},
      {"velocity_error", {}},
      {"table_lever_arm", {}},
      {"time_offset", {}},
      {"gyro.bias", {{true}}},
      {"accelerometer.bias", {{true}}},
      {"gyro.scale_factor_error", {{false}}},
      {"accelerometer.scale_factor_error", {{false}}},
      {"gyro.installation", {{true, true}}},
      {"accelerometer.installation", {{true, true}}},
      {"gyro.misalignment", {{true}}},
      {"accelerometer.misalignment", {{true}}},
      {"accelerometer.quadratic_scale_factor", {{true}}},
      {"gyro.g_sensitivity", {{true, true}}},
      // [i][j]: component j of accelerometer i's position; the accelerometer index carries no sign.
      {"accelerometer.lever_arm", {{false, true}}},
  };
  const auto found = rules.find(base);
  if (found == rules.end()) return std::nullopt;
  return found->second;
}

// The image in the IMU's axes of the b-axis state `name`: its name and the sign of the map.
std::pair<std::string, double> state_in_imu_axes(const std::string& name, const Matrix3& C_b_imu) {
  const std::size_t bracket = name.find('[');
  const std::string base = name.substr(0, bracket);
  const std::optional<IndexRule> rule = index_rule(base);
  if (!rule) {
    throw std::invalid_argument("the state \"" + name +
                                "\" has no known form in the IMU's own axes: expected \"imu_axes\" [\"x\", \"y\", \"z\"] "
                                "for a run with it");
  }
  if (rule->signed_index.empty()) return {name, 1.0};
  // Component c of a b vector is component j = p^-1(c) of the IMU vector, sign T(c, j).
  std::string image = base;
  double sign = 1.0;
  std::size_t at = bracket;
  for (const bool with_sign : rule->signed_index) {
    const int c = name.at(at + 1) - '0';
    int j = 0;
    while (C_b_imu(c, j) == 0.0) ++j;
    if (with_sign) sign *= C_b_imu(c, j);
    image += "[" + std::to_string(j) + "]";
    at += 3;
  }
  return {image, sign};
}

}  // namespace

StateMapInImuAxes state_map_in_imu_axes(const StateLayout& layout, const Matrix3& C_b_imu) {
  const std::vector<std::string>& names = layout.names();
  const std::size_t n = names.size();
  StateMapInImuAxes map;
  if (C_b_imu == Matrix3::Identity()) {  // the IMU's axes are b's: every state as it is
    map.names = names;
    map.sign.assign(n, 1.0);
    for (std::size_t i = 0; i < n; ++i) map.row.push_back(static_cast<Eigen::Index>(i));
    return map;
  }
  std::vector<std::string> images(n);
  map.sign.resize(n);
  for (std::size_t i = 0; i < n; ++i) std::tie(images[i], map.sign[i]) = state_in_imu_axes(names[i], C_b_imu);
  std::vector<std::string> sorted_names = names;
  std::vector<std::string> sorted_images = images;
  std::sort(sorted_names.begin(), sorted_names.end());
  std::sort(sorted_images.begin(), sorted_images.end());
  const bool same_set = sorted_names == sorted_images;
  map.row.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    map.row[i] = static_cast<Eigen::Index>(
        same_set ? static_cast<std::size_t>(std::find(names.begin(), names.end(), images[i]) - names.begin()) : i);
  }
  map.names.assign(n, "");
  for (std::size_t i = 0; i < n; ++i) map.names[static_cast<std::size_t>(map.row[i])] = images[i];
  return map;
}

HistoryRecord history_record_in_imu_axes(const HistoryRecord& record_b, const StateMapInImuAxes& map) {
  const auto n = static_cast<Eigen::Index>(map.row.size());
  if (record_b.estimate.size() != n || record_b.sigma.size() != n) {
    throw std::logic_error("history_record_in_imu_axes: a record of " + std::to_string(record_b.estimate.size()) +
                           " states for a map of " + std::to_string(n));
  }
  HistoryRecord r = record_b;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index row = map.row[static_cast<std::size_t>(i)];
    r.estimate(row) = map.sign[static_cast<std::size_t>(i)] * record_b.estimate(i);
    r.sigma(row) = record_b.sigma(i);
  }
  return r;
}

CalibrationResult calibration_result_in_imu_axes(const CalibrationResult& result_b, const Matrix3& C_b_imu,
                                                 std::vector<std::string>& state_names) {
  const Matrix3 P = C_b_imu.cwiseAbs();
  CalibrationResult r = result_b;
  r.estimate = imu_parameters_in_imu_axes(result_b.estimate, C_b_imu);
  r.sigma = imu_parameters_in_imu_axes(result_b.sigma, P);
  r.extra_estimate = imu_extra_in_imu_axes(result_b.extra_estimate, C_b_imu);
  r.extra_sigma = imu_extra_in_imu_axes(result_b.extra_sigma, P);

  StateMapInImuAxes map = state_map_in_imu_axes(result_b.layout, C_b_imu);
  const auto N = static_cast<Eigen::Index>(map.row.size());
  if (result_b.covariance.rows() == N && result_b.covariance.cols() == N) {
    for (Eigen::Index i = 0; i < N; ++i) {
      for (Eigen::Index k = 0; k < N; ++k) {
        r.covariance(map.row[static_cast<std::size_t>(i)], map.row[static_cast<std::size_t>(k)]) =
            map.sign[static_cast<std::size_t>(i)] * map.sign[static_cast<std::size_t>(k)] * result_b.covariance(i, k);
      }
    }
  }
  if (result_b.state_estimate.size() == N) {
    for (Eigen::Index i = 0; i < N; ++i) {
      r.state_estimate(map.row[static_cast<std::size_t>(i)]) =
          map.sign[static_cast<std::size_t>(i)] * result_b.state_estimate(i);
    }
  }
  state_names = std::move(map.names);
  return r;
}

}  // namespace sinscal::io
