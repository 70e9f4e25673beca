#include "sinscal/io/sequence_json.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/hand_session.hpp"

namespace sinscal::io {

namespace {

using sinscal::units::kDeg;
// Plausible surveyed gravity on the Earth's surface [m/s^2] (normal gravity spans 9.78-9.83).
constexpr double kGravityMin = 9.7;
constexpr double kGravityMax = 9.9;
// |q| of the initial attitude: 7-8 significant digits typed by hand pass.
constexpr double kUnitQuaternionTolerance = 1e-6;

std::string number_text(double x) { return format_significant(x, 10); }

// The shortest decimal degrees that read back (times kDeg) to exactly `rad`: a site typed as
// 126.63 deg is written back as 126.63, not 126.62999999999998.
double degrees_for_file(double rad) {
  const double degrees = rad / kDeg;
  for (int digits = 6; digits <= 17; ++digits) {
    char text[40];
    std::snprintf(text, sizeof text, "%.*g", digits, degrees);
    const double candidate = std::strtod(text, nullptr);
    if (candidate * kDeg == rad) {
      return candidate;
    }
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

double positive(const JsonView& value) {
  const double x = value.number();
  if (!(x > 0.0)) {
    value.fail("expected a positive number, got " + number_text(x));
  }
  return x;
}

RotationAxis read_axis(const JsonView& value) {
  if (!value.is_string()) value.fail_expected("\"x\", \"y\" or \"z\"");
  const std::string axis = value.string();
  if (axis == "x") return RotationAxis::x;
  if (axis == "y") return RotationAxis::y;
  if (axis == "z") return RotationAxis::z;
  value.fail("unknown axis \"" + axis + "\": expected \"x\", \"y\" or \"z\"");
}

RotationFrame read_frame(const JsonView& value) {
  if (!value.is_string()) value.fail_expected("\"body\" or \"navigation\"");
  const std::string frame = value.string();
  if (frame == "body") return RotationFrame::body;
  if (frame == "navigation") return RotationFrame::navigation;
  value.fail("unknown frame \"" + frame + "\": expected \"body\" or \"navigation\"");
}

void check_whole_samples(const JsonView& where, double duration, double rate_hz, const std::string& what) {
  if (!whole_samples(duration, rate_hz)) {
    where.fail(what + number_text(duration) + " s = " + number_text(duration * rate_hz) + " samples at " +
               number_text(rate_hz) + " Hz: expected a whole number of samples");
  }
}

TurntableStep read_step(const JsonView& step, double rate_hz) {
  if (!step.is_object()) {
    step.fail_expected("an object {\"dwell_s\": ...} or {\"rotate\": {...}}");
  }
  for (const char* partial : {"dwell", "reposition"}) {
    if (step.raw().contains(partial)) {
      step.at(partial).fail(std::string("a step a run's program may hold (\"") + partial +
                            "\", timing unknown) is not one a sequence can run: expected \"dwell_s\" with a duration "
                            "or \"rotate\" with a rate_dps");
    }
  }
  const bool has_dwell = step.raw().contains("dwell_s");
  const bool has_rotate = step.raw().contains("rotate");
  if (has_dwell == has_rotate) {
    step.fail("expected exactly one of \"dwell_s\" and \"rotate\"");
  }
  if (has_dwell) {
    reject_unknown_members(step, {"dwell_s", "description"});
    const JsonView dwell = step.at("dwell_s");
    const double duration = positive(dwell);
    check_whole_samples(dwell, duration, rate_hz, "");
    return TurntableStep::dwell(duration);
  }
  reject_unknown_members(step, {"rotate", "description"});
  const JsonView rotate = step.at("rotate");
  if (!rotate.is_object()) {
    rotate.fail_expected("an object {\"axis\", \"frame\", \"angle_deg\", \"rate_dps\"[, \"accel_dps2\"]}");
  }
  reject_unknown_members(rotate, {"axis", "frame", "angle_deg", "rate_dps", "accel_dps2"});
  const RotationAxis axis = read_axis(rotate.at("axis"));
  const RotationFrame frame = read_frame(rotate.at("frame"));
  const JsonView angle_view = rotate.at("angle_deg");
  const double angle = angle_view.number();
  if (angle == 0.0) {
    angle_view.fail("expected a non-zero angle, got 0");
  }
  const double rate = positive(rotate.at("rate_dps"));
  std::optional<double> accel;
  if (const std::optional<JsonView> accel_view = rotate.find("accel_dps2")) {
    accel = positive(*accel_view) * kDeg;
  }
  const TurntableStep result = TurntableStep::rotate(axis, frame, angle * kDeg, rate * kDeg, accel);
  const double duration = rotation_duration(result);
  const std::string profile = accel ? "the rotation (trapezoidal profile) lasts " : "the rotation lasts ";
  check_whole_samples(rotate, duration, rate_hz, profile);
  return result;
}

// "hand_session": {"first_rest_s", "positions", "rest_s": [lo, hi], "turn_rate_dps": [lo, hi],
// "ramp_s": [lo, hi], "seed"}, every member optional (simulator/hand_session.hpp's defaults).
std::vector<TurntableStep> read_hand_session(const JsonView& hand, double rate_hz) {
  if (!hand.is_object()) hand.fail_expected("an object {\"positions\", \"rest_s\", \"turn_rate_dps\", ...}");
  reject_unknown_members(hand, {"first_rest_s", "positions", "rest_s", "turn_rate_dps", "ramp_s", "seed"});
  HandSessionSpec spec;
  const auto range = [&](const char* name, double& lo, double& hi, double scale) {
    const std::optional<JsonView> v = hand.find(name);
    if (!v) return;
    if (!v->is_array() || v->size() != 2) v->fail_expected("[lowest, highest]");
    lo = positive(v->at(0)) * scale;
    hi = positive(v->at(1)) * scale;
    if (hi < lo) v->fail("expected [lowest, highest] with lowest <= highest");
  };
  if (const std::optional<JsonView> v = hand.find("first_rest_s")) spec.first_rest = positive(*v);
  if (const std::optional<JsonView> v = hand.find("positions")) {
    const std::uint64_t n = v->unsigned_integer();
    if (n < 1 || n > 10000) v->fail("expected a whole number of positions in [1, 10000]");
    spec.positions = static_cast<std::size_t>(n);
  }
  range("rest_s", spec.rest_min, spec.rest_max, 1.0);
  range("turn_rate_dps", spec.rate_min, spec.rate_max, kDeg);
  range("ramp_s", spec.ramp_min, spec.ramp_max, 1.0);
  if (const std::optional<JsonView> v = hand.find("seed")) spec.seed = v->unsigned_integer();
  return hand_session_steps(spec, rate_hz);
}

// A program step (read_program): what is known of a dwell, a rotation or a reposition.
CommandedStep read_program_step(const JsonView& step) {
  if (!step.is_object()) {
    step.fail_expected("an object {\"dwell_s\": ...}, {\"dwell\": {}}, {\"rotate\": {...}} or {\"reposition\": {}}");
  }
  int kinds = 0;
  for (const char* kind : {"dwell_s", "dwell", "rotate", "reposition"}) kinds += step.raw().contains(kind) ? 1 : 0;
  if (kinds != 1) step.fail("expected exactly one of \"dwell_s\", \"dwell\", \"rotate\" and \"reposition\"");
  CommandedStep result;
  if (step.raw().contains("dwell_s")) {
    reject_unknown_members(step, {"dwell_s", "description"});
    result.duration = positive(step.at("dwell_s"));
    return result;
  }
  for (const char* kind : {"dwell", "reposition"}) {
    if (!step.raw().contains(kind)) continue;
    reject_unknown_members(step, {kind, "description"});
    const JsonView body = step.at(kind);
    if (!body.is_object() || !body.raw().empty()) body.fail_expected("an empty object {}");
    result.kind = std::string(kind) == "dwell" ? CommandedStep::Kind::dwell : CommandedStep::Kind::reposition;
    return result;
  }
  reject_unknown_members(step, {"rotate", "description"});
  const JsonView rotate = step.at("rotate");
  if (!rotate.is_object()) {
    rotate.fail_expected("an object {\"axis\", \"frame\", \"angle_deg\"[, \"rate_dps\", \"accel_dps2\"]}");
  }
  reject_unknown_members(rotate, {"axis", "frame", "angle_deg", "rate_dps", "accel_dps2"});
  result.kind = CommandedStep::Kind::rotate;
  result.axis = read_axis(rotate.at("axis"));
  result.frame = read_frame(rotate.at("frame"));
  const JsonView angle_view = rotate.at("angle_deg");
  const double angle = angle_view.number();
  if (angle == 0.0) angle_view.fail("expected a non-zero angle, got 0");
  result.angle = angle * kDeg;
  if (const std::optional<JsonView> rate = rotate.find("rate_dps")) result.rate = positive(*rate) * kDeg;
  if (const std::optional<JsonView> accel = rotate.find("accel_dps2")) (void)positive(*accel);
  return result;
}

}  // namespace

TableProgram read_program(const JsonView& root, double angle_sigma) {
  if (!root.is_object()) {
    root.fail_expected("a program (sequence) object {\"site\", \"steps\"}");
  }
  reject_unknown_members(root, {"site", "rate_hz", "initial_attitude", "steps", "description"});
  (void)read_site(root.at("site"));
  if (const std::optional<JsonView> rate = root.find("rate_hz")) (void)positive(*rate);
  if (const std::optional<JsonView> description = root.find("description")) (void)description->string();
  TableProgram program;
  program.angle_sigma = angle_sigma;
  const JsonView steps = root.at("steps");
  if (!steps.is_array() || steps.size() == 0) steps.fail_expected("a non-empty array of steps");
  for (std::size_t i = 0; i < steps.size(); ++i) program.steps.push_back(read_program_step(steps.at(i)));
  return program;
}

TableProgram load_program(const std::string& path, double angle_sigma) {
  const nlohmann::json document = load_json_file(path);
  return read_program(JsonView(document, path), angle_sigma);
}

Site read_site(const JsonView& site) {
  reject_unknown_members(site, {"latitude_deg", "longitude_deg", "height_m", "gravity_mps2"});
  Site result;
  result.position.latitude = site.at("latitude_deg").number_in(-90.0, 90.0) * kDeg;
  result.position.longitude = site.at("longitude_deg").number_in(-180.0, 360.0) * kDeg;
  result.position.height = site.at("height_m").number_in(-1.0e4, 1.0e5);
  if (const std::optional<JsonView> gravity = site.find("gravity_mps2")) {
    result.gravity.surveyed_gravity = gravity->number_in(kGravityMin, kGravityMax);
  }
  return result;
}

nlohmann::json site_to_json(const Site& site) {
  nlohmann::json j;
  j["latitude_deg"] = degrees_for_file(site.position.latitude);
  j["longitude_deg"] = degrees_for_file(site.position.longitude);
  j["height_m"] = site.position.height;
  j["gravity_mps2"] = site.gravity.surveyed_gravity ? nlohmann::json(*site.gravity.surveyed_gravity) : nlohmann::json();
  return j;
}

TurntableSequence read_sequence(const JsonView& root) {
  if (!root.is_object()) {
    root.fail_expected("a sequence object {\"site\", \"rate_hz\", \"initial_attitude\", \"steps\"}");
  }
  reject_unknown_members(root, {"site", "rate_hz", "initial_attitude", "steps", "hand_session", "description"});
  if (const std::optional<JsonView> description = root.find("description")) {
    (void)description->string();
  }
  TurntableSequence sequence;
  const Site site = read_site(root.at("site"));
  sequence.site = site.position;
  sequence.gravity = site.gravity;
  sequence.rate_hz = positive(root.at("rate_hz"));
  if (const std::optional<JsonView> initial = root.find("initial_attitude")) {
    reject_unknown_members(*initial, {"q_n_b"});
    const JsonView q_view = initial->at("q_n_b");
    if (!q_view.is_array() || q_view.size() != 4) {
      q_view.fail_expected("an array of 4 numbers [qw, qx, qy, qz]");
    }
    const Quaternion q(q_view.at(0).number(), q_view.at(1).number(), q_view.at(2).number(), q_view.at(3).number());
    if (std::abs(q.norm() - 1.0) > kUnitQuaternionTolerance) {
      q_view.fail("expected a unit quaternion (|q| = 1 within 1e-6), got |q| = " + number_text(q.norm()));
    }
    sequence.q_n_b0 = q.normalized();
  }
  if (const std::optional<JsonView> hand = root.find("hand_session")) {
    if (root.find("steps")) hand->fail("expected either \"steps\" or \"hand_session\", not both");
    sequence.steps = read_hand_session(*hand, sequence.rate_hz);
    return sequence;
  }
  const JsonView steps = root.at("steps");
  if (!steps.is_array() || steps.size() == 0) {
    steps.fail_expected("a non-empty array of steps");
  }
  for (std::size_t i = 0; i < steps.size(); ++i) {
    sequence.steps.push_back(read_step(steps.at(i), sequence.rate_hz));
  }
  return sequence;
}

TurntableSequence load_sequence(const std::string& path) {
  const nlohmann::json document = load_json_file(path);
  return read_sequence(JsonView(document, path));
}

TurntableTrajectory load_trajectory(const std::string& path) {
  const TurntableSequence sequence = load_sequence(path);
  try {
    return TurntableTrajectory(sequence);
  } catch (const std::invalid_argument& e) {
    throw_input_error(path, "", e.what());
  }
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
