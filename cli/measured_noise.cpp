#include "measured_noise.hpp"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <vector>

#include "engineering_units.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/json_view.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/noise/imu_noise.hpp"
#include "sinscal/runs/noise_run.hpp"

namespace sinscal::cli {

namespace {

std::string triad_text(const Vector3& v, double si_per_unit, const char* unit) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, "[%.4g, %.4g, %.4g] %s", v.x() / si_per_unit, v.y() / si_per_unit,
                v.z() / si_per_unit, unit);
  return buffer;
}

}  // namespace

MeasuredWhiteNoise measured_white_noise(const std::string& source, const std::string& run) {
  MeasuredWhiteNoise w;
  std::string bounds;
  std::string origin;
  if (source == "run") {
    const runs::ImuRecording recording = runs::read_imu_recording(run);
    const std::string& imu_path = recording.imu_path;
    noise::ImuNoise result;
    try {
      result = noise::analyse_imu_noise(recording.samples, recording.dt);
    } catch (const std::invalid_argument& e) {
      io::throw_input_error(imu_path, "", std::string("cannot estimate the white noise from the dwells: ") + e.what());
    }
    for (int axis = 0; axis < 3; ++axis) {
      const noise::TermEstimate& g = result.terms[static_cast<std::size_t>(axis)].white_noise;
      const noise::TermEstimate& a = result.terms[static_cast<std::size_t>(3 + axis)].white_noise;
      w.gyro_arw(axis) = g.value;
      w.accel_vrw(axis) = a.value;
      if (!g.identified) bounds += " gyro[" + std::to_string(axis) + "]";
      if (!a.identified) bounds += " accelerometer[" + std::to_string(axis) + "]";
    }
    origin = "estimated from the " + std::to_string(result.dwells.size()) + " dwells of " + imu_path;
  } else {
    const nlohmann::json document = io::load_json_file(source);
    const io::JsonView root(document, source);
    w.gyro_arw = root.at("gyro").at("angle_random_walk").vector3();
    w.accel_vrw = root.at("accelerometer").at("velocity_random_walk").vector3();
    if (const auto list = root.find("not_identified")) {
      for (std::size_t i = 0; i < list->size(); ++i) {
        const std::string name = list->at(i).string();
        if (name.rfind("gyro.angle_random_walk", 0) == 0 || name.rfind("accelerometer.velocity_random_walk", 0) == 0) {
          bounds += " " + name;
        }
      }
    }
    origin = "from " + source + " (sinscal noise)";
  }
  if (!(w.gyro_arw.minCoeff() > 0.0) || !(w.accel_vrw.minCoeff() > 0.0)) {
    io::throw_input_error(source == "run" ? run : source, "",
                          "expected positive white-noise densities for the filter (noise-free data?)");
  }
  w.description = "filter white noise " + origin + ": ARW " + triad_text(w.gyro_arw, kDegPerSqrtHour, "deg/sqrt(h)") +
                   ", VRW " + triad_text(w.accel_vrw, kMicroG, "ug/sqrt(Hz)") +
                   (bounds.empty() ? std::string() : "; upper bounds (not identified):" + bounds);
  return w;
}

}  // namespace sinscal::cli
