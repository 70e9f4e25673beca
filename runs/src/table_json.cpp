#include "sinscal/runs/table_json.hpp"

#include <cmath>

#include "sinscal/io/errors.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::runs {

namespace {

using sinscal::units::kDeg;
// Limits of a plausible turntable: rate up to 1000 deg/s, acceleration up to 10000 deg/s^2, dwell
// up to a day.
constexpr double kMaxRateDps = 1000.0;
constexpr double kMaxAccelDps2 = 1.0e4;
constexpr double kMaxDwellS = 86400.0;
// |q| of a mounting: as the initial attitude of a sequence.
constexpr double kUnitQuaternionTolerance = 1e-6;

design::TableRotation read_rotation(const io::JsonView& value) {
  if (!value.is_object()) value.fail_expected("an object {\"axis\": \"x\", \"frame\": \"body\"}");
  io::reject_unknown_members(value, {"axis", "frame"});
  design::TableRotation r;
  const io::JsonView axis = value.at("axis");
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
  const io::JsonView frame = value.at("frame");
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

Quaternion read_mounting(const io::JsonView& value) {
  if (!value.is_object()) value.fail_expected("an object {\"q_n_b\": [qw, qx, qy, qz]}");
  io::reject_unknown_members(value, {"q_n_b"});
  const io::JsonView q = value.at("q_n_b");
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

TableFile read_table(const io::JsonView& root) {
  if (!root.is_object()) root.fail_expected("a table object {\"kind\", \"rotations\", \"max_rate_dps\", ...}");
  io::reject_unknown_members(root, {"description", "kind", "rotations", "max_rate_dps", "max_accel_dps2", "min_dwell_s",
                                "mountings", "site", "rate_hz"});
  TableFile file;
  if (const std::optional<io::JsonView> description = root.find("description")) file.description = description->string();
  const io::JsonView kind = root.at("kind");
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
  const io::JsonView rotations = root.at("rotations");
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
  const io::JsonView rate = root.at("max_rate_dps");
  const double rate_dps = rate.number();
  if (!(rate_dps > 0.0 && rate_dps <= kMaxRateDps)) rate.fail_expected("a rate in (0, 1000] deg/s");
  file.table.max_rate = rate_dps * kDeg;
  if (const std::optional<io::JsonView> accel = root.find("max_accel_dps2")) {
    const double a = accel->number();
    if (!(a > 0.0 && a <= kMaxAccelDps2)) accel->fail_expected("an angular acceleration in (0, 10000] deg/s^2 or null");
    file.table.max_accel = a * kDeg;
  }
  const io::JsonView dwell = root.at("min_dwell_s");
  file.table.min_dwell = dwell.number();
  if (!(file.table.min_dwell >= 1.0 && file.table.min_dwell <= kMaxDwellS)) {
    dwell.fail_expected("a shortest dwell in [1, 86400] s");
  }
  if (const std::optional<io::JsonView> mountings = root.find("mountings")) {
    if (!mountings->is_array() || mountings->size() == 0) mountings->fail_expected("a non-empty array of mountings");
    file.table.mountings.clear();
    for (std::size_t i = 0; i < mountings->size(); ++i) file.table.mountings.push_back(read_mounting(mountings->at(i)));
  }
  if (const std::optional<io::JsonView> site = root.find("site")) {
    const io::Site s = io::read_site(*site);
    file.table.site = s.position;
    file.table.gravity = s.gravity;
    file.has_site = true;
  }
  if (const std::optional<io::JsonView> rate_hz = root.find("rate_hz")) {
    file.table.rate_hz = rate_hz->number();
    if (!(file.table.rate_hz > 0.0 && file.table.rate_hz <= 1.0e5)) rate_hz->fail_expected("an IMU rate in (0, 1e5] Hz");
    file.has_rate = true;
  }
  return file;
}

TableFile load_table(const std::string& path) {
  const nlohmann::json document = io::load_json_file(path);
  return read_table(io::JsonView(document, path));
}

}  // namespace sinscal::runs
