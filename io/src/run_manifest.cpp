#include "sinscal/io/run_manifest.hpp"

#include <cmath>
#include <filesystem>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::io {

namespace {

std::string resolve_data_file(const JsonView& value, const std::filesystem::path& folder) {
  if (!value.is_string() || value.string().empty()) {
    value.fail_expected("a non-empty file path (relative to the manifest's folder)");
  }
  const std::filesystem::path written(value.string());
  const std::filesystem::path resolved = written.is_absolute() ? written : folder / written;
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(resolved, ec);
  if (!std::filesystem::exists(status)) {
    value.fail("file \"" + value.string() + "\" does not exist (looked for " + resolved.string() + ")");
  }
  if (!std::filesystem::is_regular_file(status)) {
    value.fail("\"" + value.string() + "\" is not a regular file (looked at " + resolved.string() + ")");
  }
  return resolved.string();
}

}  // namespace

const char* to_string(ReferenceKind kind) {
  switch (kind) {
    case ReferenceKind::quaternion: return "quaternion";
    case ReferenceKind::gimbal_angles: return "gimbal_angles";
    case ReferenceKind::none: return "none";
    case ReferenceKind::program: return "program";
  }
  return "quaternion";
}

namespace {

// "reference_kind" (default quaternion).
ReferenceKind read_reference_kind(const JsonView& root) {
  const std::optional<JsonView> kind = root.find("reference_kind");
  if (!kind) return ReferenceKind::quaternion;
  const std::string text = kind->is_string() ? kind->string() : "";
  if (text == "quaternion") return ReferenceKind::quaternion;
  if (text == "gimbal_angles") return ReferenceKind::gimbal_angles;
  if (text == "none") return ReferenceKind::none;
  if (text == "program") return ReferenceKind::program;
  kind->fail_expected("one of \"quaternion\", \"gimbal_angles\", \"none\", \"program\"");
}

// "program" and "program_sigma_deg" of a run with a program reference.
void read_program(const JsonView& root, const std::string& path, const std::filesystem::path& folder,
                  RunManifest& manifest) {
  if (!root.find("program")) {
    throw_input_error(path, "program", "missing member: expected the program (a sequence file) the run executed");
  }
  const JsonView program_file = root.at("program");
  manifest.program = program_file.is_string() ? program_file.string() : "";
  manifest.program_path = resolve_data_file(program_file, folder);
  if (const std::optional<JsonView> sigma = root.find("program_sigma_deg")) {
    const double degrees = sigma->number();
    if (!(degrees > 0.0) || !std::isfinite(degrees)) {
      sigma->fail("expected a positive number of degrees, got " + sigma->raw().dump());
    }
    manifest.program_sigma = degrees * units::kDeg;
  }
}

// The attitude's files by the reference kind: the reference file, the program, or none.
void read_attitude_files(const JsonView& root, const std::string& path, const std::filesystem::path& folder,
                         RunManifest& manifest) {
  const std::optional<JsonView> reference = root.find("reference");
  const bool program = manifest.reference_kind == ReferenceKind::program;
  if (!program) {
    for (const char* member : {"program", "program_sigma_deg"}) {
      if (const std::optional<JsonView> stray = root.find(member)) {
        stray->fail("only a run with \"reference_kind\": \"program\" names a program: expected no \"" +
                    std::string(member) + "\" member");
      }
    }
  }
  if (program) {
    if (reference) reference->fail("a run with \"reference_kind\": \"program\" has no reference file: expected no \"reference\" member");
    read_program(root, path, folder, manifest);
  } else if (manifest.reference_kind == ReferenceKind::none) {
    if (reference) reference->fail("a run with \"reference_kind\": \"none\" has no reference file: expected no \"reference\" member");
  } else {
    if (!reference) {
      throw_input_error(path, "reference",
                        "missing member: expected the reference attitude file, or \"reference_kind\": \"none\" for "
                        "a run without one");
    }
    manifest.reference = reference->is_string() ? reference->string() : "";
    manifest.reference_path = resolve_data_file(*reference, folder);
  }
}

// "rate_hz", the IMU's axes and units, "sequence", "description", "temperature_c".
void read_optional_members(const JsonView& root, RunManifest& manifest) {
  if (const std::optional<JsonView> rate = root.find("rate_hz")) {
    manifest.rate_hz = rate->number();
    if (!(*manifest.rate_hz > 0.0)) {
      rate->fail("expected a positive rate, got " + rate->raw().dump());
    }
  }
  manifest.imu_layout = read_imu_layout(root);
  if (const std::optional<JsonView> sequence = root.find("sequence")) {
    manifest.sequence = sequence->string();
  }
  if (const std::optional<JsonView> description = root.find("description")) {
    (void)description->string();
  }
  if (const std::optional<JsonView> temperature = root.find("temperature_c")) {
    manifest.temperature_c = temperature->number();
    if (!(*manifest.temperature_c >= kMinTemperatureC && *manifest.temperature_c <= kMaxTemperatureC)) {
      temperature->fail("expected a temperature in degC within [-273.15, 200], got " + temperature->raw().dump());
    }
  }
}

}  // namespace

RunManifest load_run_manifest(const std::string& path) {
  const nlohmann::json document = load_json_file(path);
  const JsonView root(document, path);
  if (!root.is_object()) {
    root.fail_expected("a run manifest {\"site\", \"imu\", \"reference\"}");
  }
  reject_unknown_members(root, {"site", "imu", "reference", "reference_kind", "rate_hz", "sequence", "description",
                                "imu_axes", "imu_units", "temperature_c", "program", "program_sigma_deg"});
  RunManifest manifest;
  manifest.site = read_site(root.at("site"));
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  manifest.imu = root.at("imu").is_string() ? root.at("imu").string() : "";
  manifest.imu_path = resolve_data_file(root.at("imu"), folder);
  manifest.reference_kind = read_reference_kind(root);
  read_attitude_files(root, path, folder, manifest);
  read_optional_members(root, manifest);
  return manifest;
}

nlohmann::json run_manifest_to_json(const RunManifest& manifest) {
  nlohmann::json j;
  j["site"] = site_to_json(manifest.site);
  j["imu"] = manifest.imu;
  if (manifest.reference_kind != ReferenceKind::none && manifest.reference_kind != ReferenceKind::program) {
    j["reference"] = manifest.reference;
  }
  if (manifest.reference_kind == ReferenceKind::program) {
    j["program"] = manifest.program;
    if (manifest.program_sigma) j["program_sigma_deg"] = *manifest.program_sigma / units::kDeg;
  }
  j["reference_kind"] = to_string(manifest.reference_kind);
  if (manifest.rate_hz) j["rate_hz"] = *manifest.rate_hz;
  if (manifest.sequence) j["sequence"] = *manifest.sequence;
  if (manifest.temperature_c) j["temperature_c"] = *manifest.temperature_c;
  write_imu_layout(manifest.imu_layout, j);
  return j;
}

}  // namespace sinscal::io
