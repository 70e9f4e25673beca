#include <catch2/catch.hpp>

#include "../cli/run_command.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/run_manifest.hpp"

using namespace sinscal;
using namespace sinscal::io;
using sinscal::test::TemporaryDirectory;
using sinscal::test::write_text_file;

namespace {
const std::string kSite = R"("site": {"latitude_deg": 45.75, "longitude_deg": 126.63, "height_m": 150.0, "gravity_mps2": null})";

std::string manifest_error(const TemporaryDirectory& dir, const std::string& text) {
  write_text_file(dir.file("run.json"), text);
  try {
    load_run_manifest(dir.file("run.json"));
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("run manifest: relative paths resolve against its folder, round trip", "[manifest]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("imu.csv"), "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n");
  write_text_file(dir.file("reference.csv"), "t,qw,qx,qy,qz\n");
  write_text_file(dir.file("run.json"), "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv", "rate_hz": 100})");
  const RunManifest m = load_run_manifest(dir.file("run.json"));
  CHECK(m.imu == "imu.csv");
  CHECK(m.imu_path == dir.file("imu.csv"));
  CHECK(m.reference_path == dir.file("reference.csv"));
  CHECK(*m.rate_hz == 100.0);
  CHECK_FALSE(m.site.gravity.surveyed_gravity);
  // Written back and read again: the same manifest.
  write_file_atomically(dir.file("run2.json"), dump_json(run_manifest_to_json(m)));
  const RunManifest back = load_run_manifest(dir.file("run2.json"));
  CHECK(back.imu_path == m.imu_path);
  CHECK(back.site.position.latitude == m.site.position.latitude);
  CHECK(back.site.position.longitude == m.site.position.longitude);
  // Absolute paths stay as they are.
  write_text_file(dir.file("run3.json"), "{" + kSite + R"(, "imu": ")" + dir.file("imu.csv") + R"(", "reference": "reference.csv"})");
  CHECK(load_run_manifest(dir.file("run3.json")).imu_path == dir.file("imu.csv"));
}

TEST_CASE("run manifest validation", "[manifest]") {
  const TemporaryDirectory dir;
  write_text_file(dir.file("imu.csv"), "x");
  write_text_file(dir.file("reference.csv"), "x");
  CHECK_THAT(manifest_error(dir, "{" + kSite + R"(, "imu": "nope.csv", "reference": "reference.csv"})"),
             Catch::Contains("run.json: imu: file \"nope.csv\" does not exist"));
  CHECK_THAT(manifest_error(dir, "{" + kSite + R"(, "imu": ".", "reference": "reference.csv"})"),
             Catch::Contains("run.json: imu: \".\" is not a regular file"));
  CHECK_THAT(manifest_error(dir, "{" + kSite + R"(, "imu": 5, "reference": "reference.csv"})"),
             Catch::Contains("run.json: imu: expected a non-empty file path"));
  CHECK_THAT(manifest_error(dir, "{" + kSite + R"(, "imu": "imu.csv"})"), Catch::Contains("run.json: reference: missing member: expected the reference attitude file, or \"reference_kind\": \"none\""));
  CHECK_THAT(manifest_error(dir, R"({"imu": "imu.csv", "reference": "reference.csv"})"), Catch::Contains("run.json: site: missing required member"));
  CHECK_THAT(manifest_error(dir, "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv", "rate_hz": -1})"),
             Catch::Contains("run.json: rate_hz: expected a positive rate"));
  CHECK_THAT(manifest_error(dir, "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv", "imu2": 1})"),
             Catch::Contains("run.json: imu2: unknown member"));
  CHECK_THAT(manifest_error(dir, "{"), Catch::Contains("run.json: line 1 column 2: malformed JSON"));
  // reference_kind.
  CHECK_THAT(manifest_error(dir, "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv", "reference_kind": "euler"})"),
             Catch::Contains("run.json: reference_kind: expected one of \"quaternion\", \"gimbal_angles\", \"none\""));
  CHECK_THAT(manifest_error(dir, "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv", "reference_kind": "none"})"),
             Catch::Contains("run.json: reference: a run with \"reference_kind\": \"none\" has no reference file"));
  write_text_file(dir.file("run.json"), "{" + kSite + R"(, "imu": "imu.csv", "reference_kind": "none"})");
  const RunManifest none = load_run_manifest(dir.file("run.json"));
  CHECK(none.reference_kind == ReferenceKind::none);
  CHECK(none.reference_path.empty());
  CHECK(run_manifest_to_json(none)["reference_kind"] == "none");
  CHECK_FALSE(run_manifest_to_json(none).contains("reference"));
  write_text_file(dir.file("run.json"), "{" + kSite + R"(, "imu": "imu.csv", "reference": "reference.csv", "reference_kind": "gimbal_angles"})");
  CHECK(load_run_manifest(dir.file("run.json")).reference_kind == ReferenceKind::gimbal_angles);
}

TEST_CASE("write_files_atomically: all files or none", "[atomic]") {
  const TemporaryDirectory dir;
  write_files_atomically({{dir.file("a.json"), "{}"}, {dir.file("b.csv"), "t\n"}});
  CHECK(sinscal::test::read_text_file(dir.file("a.json")) == "{}");
  CHECK(sinscal::test::read_text_file(dir.file("b.csv")) == "t\n");
  // The second path cannot be opened: the first file is not written either, nothing is left in dir.
  const std::string unwritable = dir.file("no_such_folder/b.csv");
  CHECK_THROWS_WITH(write_files_atomically({{dir.file("c.json"), "{}"}, {unwritable, "t\n"}}),
                    Catch::Contains(unwritable) && Catch::Contains("cannot open output for writing"));
  CHECK_FALSE(std::filesystem::exists(dir.file("c.json")));
  std::size_t entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++entries;
  }
  CHECK(entries == 2);  // a.json and b.csv: no temporary
}
