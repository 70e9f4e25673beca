#include "sinscal/io/table_json.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "sinscal/io/errors.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::io {

namespace {

using sinscal::units::kDeg;
// Limits of a plausible turntable: rate up to 1000 deg/s, acceleration up to 10000 deg/s^2, dwell
// up to a day.
constexpr double kMaxRateDps = 1000.0;
constexpr double kMaxAccelDps2 = 1.0e4;
constexpr double kMaxDwellS = 86400.0;
// |q| of a mounting: as the initial attitude of a sequence.
constexpr double kUnitQuaternionTolerance = 1e-6;

// The shortest decimal (in degrees) that reads back, times kDeg, to exactly `rad`.
double degrees_for_file(double rad) {
  const double degrees = rad / kDeg;
  for (int digits = 6; digits <= 17; ++digits) {
    char text[40];
    std::snprintf(text, sizeof text, "%.*g", digits, degrees);
    const double candidate = std::strtod(text, nullptr);
    if (candidate * kDeg == rad) return candidate;
  }
  return degrees;
}

const char* axis_name(RotationAxis axis) {
  switch (axis) {
    case RotationAxis::x: return "x";
    case RotationAxis::y: return "y";
    case RotationAxis::z: return "z";
  }
  return "x";
}

design::TableRotation read_rotation(const JsonView& value) {
  if (!value.is_object()) value.fail_expected("an object {\"axis\": \"x\", \"frame\": \"body\"}");
  reject_unknown_members(value, {"axis", "frame"});
  design::TableRotation r;
  const JsonView axis = value.at("axis");
  const std::string a = axis.is_string() ? axis.string() : "";
  if (a == "x") {
    r.axis = RotationAxis::x;
  } else if (a == "y") {
    r.axis = RotationAxis::y;
  } else if (a == "z") {
    r.axis = RotationAxis::z;
  } else {
    axis.fail_expected("\"x\", \"y\" or \"z\"");
  }
  const JsonView frame = value.at("frame");
  const std::string f = frame.is_string() ? frame.string() : "";
  if (f == "body") {
    r.frame = RotationFrame::body;
  } else if (f == "navigation") {
    r.frame = RotationFrame::navigation;
  } else {
    frame.fail_expected("\"body\" or \"navigation\"");
  }
  return r;
}

Quaternion read_mounting(const JsonView& value) {
  if (!value.is_object()) value.fail_expected("an object {\"q_n_b\": [qw, qx, qy, qz]}");
  reject_unknown_members(value, {"q_n_b"});
  const JsonView q = value.at("q_n_b");
  if (!q.is_array() || q.size() != 4) q.fail_expected("an array of 4 numbers [qw, qx, qy, qz]");
  Quaternion quaternion(q.at(std::size_t{0}).number(), q.at(std::size_t{1}).number(), q.at(std::size_t{2}).number(),
                        q.at(std::size_t{3}).number());
  if (std::abs(quaternion.norm() - 1.0) > kUnitQuaternionTolerance) q.fail("expected a unit quaternion (|q| = 1)");
  quaternion.normalize();
  return quaternion;
}

}  // namespace

const char* to_string(TableKind kind) {
  switch (kind) {
    case TableKind::three_axis: return "three-axis";
    case TableKind::two_axis: return "two-axis";
    case TableKind::single_axis: return "single-axis";
  }
  return "three-axis";
}

TableFile read_table(const JsonView& root) {
  if (!root.is_object()) root.fail_expected("a table object {\"kind\", \"rotations\", \"max_rate_dps\", ...}");
  reject_unknown_members(root, {"description", "kind", "rotations", "max_rate_dps", "max_accel_dps2", "min_dwell_s",
                                "mountings", "site", "rate_hz"});
  TableFile file;
  if (const std::optional<JsonView> description = root.find("description")) file.description = description->string();
  const JsonView kind = root.at("kind");
  const std::string k = kind.is_string() ? kind.string() : "";
  if (k == "three-axis") {
    file.kind = TableKind::three_axis;
  } else if (k == "two-axis") {
    file.kind = TableKind::two_axis;
  } else if (k == "single-axis") {
    file.kind = TableKind::single_axis;
  } else {
    kind.fail_expected("\"three-axis\", \"two-axis\" or \"single-axis\"");
  }
  const JsonView rotations = root.at("rotations");
  if (!rotations.is_array() || rotations.size() == 0) rotations.fail_expected("a non-empty array of rotations");
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const design::TableRotation r = read_rotation(rotations.at(i));
    for (const design::TableRotation& other : file.table.rotations) {
      if (other.axis == r.axis && other.frame == r.frame) rotations.at(i).fail("the same rotation is listed twice");
    }
    file.table.rotations.push_back(r);
  }
  const std::size_t allowed = file.kind == TableKind::single_axis ? 1 : file.kind == TableKind::two_axis ? 2 : 6;
  if (file.table.rotations.size() > allowed) {
    rotations.fail("a " + std::string(to_string(file.kind)) + " table makes at most " + std::to_string(allowed) +
                   " distinct rotation(s), got " + std::to_string(file.table.rotations.size()));
  }
  const JsonView rate = root.at("max_rate_dps");
  const double rate_dps = rate.number();
  if (!(rate_dps > 0.0 && rate_dps <= kMaxRateDps)) rate.fail_expected("a rate in (0, 1000] deg/s");
  file.table.max_rate = rate_dps * kDeg;
  if (const std::optional<JsonView> accel = root.find("max_accel_dps2")) {
    const double a = accel->number();
    if (!(a > 0.0 && a <= kMaxAccelDps2)) accel->fail_expected("an angular acceleration in (0, 10000] deg/s^2 or null");
    file.table.max_accel = a * kDeg;
  }
  const JsonView dwell = root.at("min_dwell_s");
  file.table.min_dwell = dwell.number();
  if (!(file.table.min_dwell >= 1.0 && file.table.min_dwell <= kMaxDwellS)) {
    dwell.fail_expected("a shortest dwell in [1, 86400] s");
  }
  if (const std::optional<JsonView> mountings = root.find("mountings")) {
    if (!mountings->is_array() || mountings->size() == 0) mountings->fail_expected("a non-empty array of mountings");
    file.table.mountings.clear();
    for (std::size_t i = 0; i < mountings->size(); ++i) file.table.mountings.push_back(read_mounting(mountings->at(i)));
  }
  if (const std::optional<JsonView> site = root.find("site")) {
    const Site s = read_site(*site);
    file.table.site = s.position;
    file.table.gravity = s.gravity;
    file.has_site = true;
  }
  if (const std::optional<JsonView> rate_hz = root.find("rate_hz")) {
    file.table.rate_hz = rate_hz->number();
    if (!(file.table.rate_hz > 0.0 && file.table.rate_hz <= 1.0e5)) rate_hz->fail_expected("an IMU rate in (0, 1e5] Hz");
    file.has_rate = true;
  }
  return file;
}

TableFile load_table(const std::string& path) {
  const nlohmann::json document = load_json_file(path);
  return read_table(JsonView(document, path));
}

nlohmann::json sequence_to_json(const TurntableSequence& sequence, const std::string& description) {
  nlohmann::json j;
  if (!description.empty()) j["description"] = description;
  j["site"] = site_to_json(Site{sequence.site, sequence.gravity});
  j["rate_hz"] = sequence.rate_hz;
  const Quaternion& q = sequence.q_n_b0;
  j["initial_attitude"] = {{"q_n_b", {q.w(), q.x(), q.y(), q.z()}}};
  nlohmann::json steps = nlohmann::json::array();
  for (const TurntableStep& step : sequence.steps) {
    if (step.kind == TurntableStep::Kind::dwell) {
      steps.push_back({{"dwell_s", step.duration}});
      continue;
    }
    nlohmann::json rotate = {{"axis", axis_name(step.axis)},
                             {"frame", step.frame == RotationFrame::body ? "body" : "navigation"},
                             {"angle_deg", degrees_for_file(step.angle)},
                             {"rate_dps", degrees_for_file(step.rate)}};
    if (step.accel) rotate["accel_dps2"] = degrees_for_file(*step.accel);
    steps.push_back({{"rotate", rotate}});
  }
  j["steps"] = steps;
  return j;
}

}  // namespace sinscal::io
