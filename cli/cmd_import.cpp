// sinscal import psins FILE --out imu.csv [--rate-hz R] [--binary [--precision 32|64]] [--rebuild-time]
//                       [--allow-gaps] [--manifest run.json --site LAT,LON,H [--gravity G]] [--quiet]
// sinscal import imu_tk ACC GYRO --out imu.csv (--count-weight gyro=Q,accelerometer=Q [--count-zero N] | --keep-counts)
// sinscal import imucal CSV --rate-hz R --out imu.csv
// sinscal import psins-imu FILE.imu --out imu.csv
// sinscal import rosbag BAG --topic T --out imu.csv
//   each with [--manifest run.json [--site LAT,LON,H] [--gravity G]] [--rate-hz R] [--allow-gaps] [--quiet]
// Converts IMU data of another tool into the SPEC imu.csv so existing recordings can be replayed.
// psins: PSINS imu arrays [wm(3) vm(3) t] (rad, m/s, s) as text or binfile (io/psins_import.hpp);
// the real loggers' formats: interop/logger_import.hpp. --manifest writes a run manifest without a
// reference (docs/reference_formats.md "Real loggers").
// The output is written atomically: nothing is left behind when a row is rejected.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sinscal/interop/logger_import.hpp"
#include "sinscal/interop/psins_import.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/unit_strings.hpp"

namespace sinscal::cli {

namespace {

struct ImportOptions {
  std::string format;    // "psins", "imu_tk", "imucal", "psins-imu", "rosbag"
  std::vector<std::string> inputs;  // FILE (imu_tk: ACC GYRO)
  std::string out;       // imu.csv
  double rate_hz = 0.0;  // 0: none given
  bool binary = false;
  int precision = 0;     // 0: detected, 32 or 64
  bool float32 = false;  // --float32: --precision 32
  bool float64 = false;  // --float64: --precision 64
  bool rebuild_time = false;
  bool allow_gaps = false;
  bool quiet = false;
  std::string count_weight;  // "gyro=Q,accelerometer=Q"
  std::string count_zero;    // "N" or "gyro=N,accelerometer=N", N a number or a:b:c
  bool keep_counts = false;
  std::string manifest;      // run.json to write (empty: none)
  std::string site;          // "LAT,LON,H" [deg, deg, m]
  double gravity = 0.0;      // [m/s^2] 0: normal gravity
  std::string topic;         // rosbag: the sensor_msgs/Imu topic
};

// "gyro=A,accelerometer=B" into the two texts (either may be given alone with `single` true: both).
std::pair<std::string, std::string> triad_pair(const std::string& text, const std::string& option, bool single) {
  std::string gyro;
  std::string accel;
  if (single && text.find('=') == std::string::npos) return {text, text};
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t comma = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, comma - begin);
    const std::size_t eq = item.find('=');
    const std::string key = eq == std::string::npos ? "" : item.substr(0, eq);
    if (key == "gyro") {
      gyro = item.substr(eq + 1);
    } else if (key == "accelerometer") {
      accel = item.substr(eq + 1);
    } else {
      throw io::UsageError(option + ": expected gyro=VALUE,accelerometer=VALUE, got \"" + item + "\"");
    }
    begin = comma + 1;
  }
  return {gyro, accel};
}

// "32768" or "32768:32700:32800".
Vector3 count_zero_of(const std::string& text) {
  Vector3 z;
  std::size_t begin = 0;
  int n = 0;
  while (begin <= text.size() && n < 4) {
    const std::size_t colon = std::min(text.find(':', begin), text.size());
    const std::string item = text.substr(begin, colon - begin);
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v)) {
      throw io::UsageError("--count-zero: expected a count or three counts a:b:c, got \"" + text + "\"");
    }
    if (n < 3) z(n) = v;
    ++n;
    begin = colon + 1;
  }
  if (n == 1) z.setConstant(z(0));
  if (n != 1 && n != 3) throw io::UsageError("--count-zero: expected a count or three counts a:b:c, got \"" + text + "\"");
  return z;
}

interop::CountConversion count_conversion(const ImportOptions& options) {
  interop::CountConversion c;
  if (!options.count_weight.empty()) {
    const auto [gyro, accel] = triad_pair(options.count_weight, "--count-weight", false);
    if (gyro.empty() || accel.empty()) {
      throw io::UsageError("--count-weight: expected both gyro=QUANTITY and accelerometer=QUANTITY");
    }
    try {
      c.gyro_weight = io::parse_quantity(gyro, io::Dimension::angular_rate);
      c.accel_weight = io::parse_quantity(accel, io::Dimension::acceleration);
    } catch (const std::invalid_argument& e) {
      throw io::UsageError("--count-weight: " + std::string(e.what()));
    }
    if (!(c.gyro_weight > 0.0) || !(c.accel_weight > 0.0)) throw io::UsageError("--count-weight: expected positive weights");
  }
  if (!options.count_zero.empty()) {
    const auto [gyro, accel] = triad_pair(options.count_zero, "--count-zero", true);
    if (!gyro.empty()) c.gyro_zero = count_zero_of(gyro);
    if (!accel.empty()) c.accel_zero = count_zero_of(accel);
  }
  return c;
}

// The site of --site/--gravity, read as a manifest's site (the same checks and messages).
io::Site site_of(const ImportOptions& options) {
  std::vector<double> v;
  std::size_t begin = 0;
  while (begin <= options.site.size()) {
    const std::size_t comma = std::min(options.site.find(',', begin), options.site.size());
    try {
      v.push_back(std::stod(options.site.substr(begin, comma - begin)));
    } catch (const std::exception&) {
      v.clear();
      break;
    }
    begin = comma + 1;
  }
  if (v.size() != 3) throw io::UsageError("--site: expected LATITUDE_DEG,LONGITUDE_DEG,HEIGHT_M, got \"" + options.site + "\"");
  nlohmann::json j = {{"latitude_deg", v[0]}, {"longitude_deg", v[1]}, {"height_m", v[2]}};
  j["gravity_mps2"] = options.gravity > 0.0 ? nlohmann::json(options.gravity) : nlohmann::json(nullptr);
  try {
    return io::read_site(io::JsonView(j, "--site"));
  } catch (const io::InputError& e) {  // a latitude outside [-90, 90] and the like
    throw io::UsageError(e.what());
  }
}

// The manifest of an imported run: imu.csv by its path from the manifest's folder, no reference.
void write_import_manifest(const ImportOptions& options, const io::Site& site, std::optional<double> rate_hz,
                           const io::ImuLayout& layout) {
  namespace fs = std::filesystem;
  io::RunManifest m;
  m.site = site;
  const fs::path folder = fs::absolute(fs::path(options.manifest)).parent_path();
  m.imu = fs::absolute(fs::path(options.out)).lexically_relative(folder).generic_string();
  m.reference_kind = io::ReferenceKind::none;
  m.rate_hz = rate_hz;
  m.imu_layout = layout;
  io::write_file_atomically(options.manifest, io::run_manifest_to_json(m).dump(2) + "\n");
}

int run_logger_import(const ImportOptions& options) {
  const std::optional<double> rate = options.rate_hz > 0.0 ? std::optional<double>(options.rate_hz) : std::nullopt;
  const std::size_t expected_files = options.format == "imu_tk" ? 2 : 1;
  if (options.inputs.size() != expected_files) {
    throw io::UsageError(options.format + ": expected " +
                                (expected_files == 2 ? std::string("two files, ACC GYRO") : std::string("one file")) +
                                ", got " + std::to_string(options.inputs.size()));
  }
  if (!options.manifest.empty() && options.site.empty() && options.format != "psins-imu") {
    throw io::UsageError("--manifest: expected --site LAT,LON,H (the manifest's site; the logger does not record it)");
  }
  io::ImuLayout layout;
  std::optional<io::Site> site;
  if (!options.site.empty()) site = site_of(options);
  interop::LoggerImportSummary summary;
  io::AtomicFileWriter out(options.out);
  if (options.format == "imu_tk") {
    interop::ImuTkImportOptions tk;
    tk.rate_hz = rate;
    tk.counts = count_conversion(options);
    tk.keep_counts = options.keep_counts;
    tk.allow_gaps = options.allow_gaps;
    if (tk.keep_counts) {
      if (options.manifest.empty()) throw io::UsageError("--keep-counts: expected --manifest (it says the columns are counts)");
      if (!(tk.counts.gyro_weight > 0.0)) {
        throw io::UsageError("--keep-counts: expected --count-weight (the manifest's count_weight)");
      }
      layout.gyro = io::imu_adc_count_unit(tk.counts.gyro_weight, tk.counts.gyro_zero);
      layout.accelerometer = io::imu_adc_count_unit(tk.counts.accel_weight, tk.counts.accel_zero);
    }
    summary = interop::import_imu_tk(options.inputs[0], options.inputs[1], tk, out.stream());
  } else if (options.format == "rosbag") {
    interop::RosbagImportOptions bag;
    bag.topic = options.topic;
    bag.rate_hz = rate;
    bag.allow_gaps = options.allow_gaps;
    summary = interop::import_rosbag(options.inputs[0], bag, out.stream());
  } else if (options.format == "imucal") {
    interop::ImucalImportOptions cal;
    cal.rate_hz = options.rate_hz;
    cal.allow_gaps = options.allow_gaps;
    summary = interop::import_imucal(options.inputs[0], cal, out.stream());
  } else {
    interop::PsinsImuHeader header;
    summary = interop::import_psins_imu_file(options.inputs[0], out.stream(), header);
    if (!site) {
      nlohmann::json j = {{"latitude_deg", header.latitude_deg}, {"longitude_deg", header.longitude_deg},
                          {"height_m", header.height_m}, {"gravity_mps2", header.gravity}};
      site = io::read_site(io::JsonView(j, options.inputs[0] + " header"));
    }
  }
  // The import's nominal step (--rate-hz's, the header's or the median step) as the manifest's rate, so
  // that later commands check and integrate against it rather than against the file's first step.
  const std::optional<double> manifest_rate =
      rate ? rate : summary.nominal_interval > 0.0 ? std::optional<double>(1.0 / summary.nominal_interval) : std::nullopt;
  out.commit();
  if (!options.manifest.empty()) write_import_manifest(options, *site, manifest_rate, layout);
  if (!options.quiet) {
    std::cout << "sinscal import: " << summary.rows << " rows of " << options.inputs[0]
              << (expected_files == 2 ? " and " + options.inputs[1] : std::string()) << " ("
              << io::format_fixed(summary.t_first, 3) << " s to " << io::format_fixed(summary.t_last, 3) << " s, nominal step "
              << io::format_double(summary.nominal_interval) << " s) written to " << options.out
              << (options.keep_counts ? " as counts" : "") << "\n";
    if (summary.rows >= 2) {
      std::cout << "  steps " << io::format_double(summary.shortest_step) << " s to " << io::format_double(summary.longest_step)
                << " s; " << summary.jitter_steps << " off the nominal by more than 0.1 % (clock jitter: each row integrated over its own interval)\n";
    }
    if (summary.gaps > 0) std::cout << "  " << summary.gaps << " gaps kept (--allow-gaps)\n";
    if (!options.manifest.empty()) std::cout << "  manifest " << options.manifest << " (no reference)\n";
  }
  return 0;
}

// The options that apply to some formats only (docs/reference_formats.md "Real loggers"); the rest
// (--out, --manifest, --site, --gravity, --quiet) apply to all.
const std::vector<std::pair<std::string, std::vector<std::string>>>& format_options() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> table = {
      {"--binary", {"psins"}},
      {"--precision", {"psins"}},
      {"--float32", {"psins"}},
      {"--float64", {"psins"}},
      {"--rebuild-time", {"psins"}},
      {"--count-weight", {"imu_tk"}},
      {"--count-zero", {"imu_tk"}},
      {"--keep-counts", {"imu_tk"}},
      {"--topic", {"rosbag"}},
      // psins-imu: the header gives the interval and t = t0 + k ts has no gaps.
      {"--rate-hz", {"psins", "imu_tk", "imucal", "rosbag"}},
      {"--allow-gaps", {"psins", "imu_tk", "imucal", "rosbag"}},
  };
  return table;
}

// An option given for a format it does not apply to: the message naming both (empty: none).
std::string inapplicable_option(const ImportOptions& options, const CLI::App& sub) {
  for (const auto& [name, formats] : format_options()) {
    if (sub.get_option(name)->count() == 0) continue;
    if (std::find(formats.begin(), formats.end(), options.format) != formats.end()) continue;
    std::string list;
    for (const std::string& f : formats) list += (list.empty() ? "" : ", ") + f;
    return name + " does not apply to the " + options.format + " format (only to " + list + ")";
  }
  for (const char* name : {"--site", "--gravity"}) {
    if (sub.get_option(name)->count() > 0 && options.manifest.empty()) {
      return std::string(name) + " is the manifest's: it applies with --manifest only";
    }
  }
  return {};
}

int run_import(const ImportOptions& options, const CLI::App& sub) {
  const std::string inapplicable = inapplicable_option(options, sub);
  if (!inapplicable.empty()) {
    std::cerr << "sinscal import: " << inapplicable << "\n";
    return 2;
  }
  if (options.format != "psins") return run_logger_import(options);
  if (options.inputs.size() != 1) {
    throw io::UsageError("psins: expected one file, got " + std::to_string(options.inputs.size()));
  }
  if (!options.manifest.empty() && options.site.empty()) {
    throw io::UsageError("--manifest: expected --site LAT,LON,H (the manifest's site; a PSINS array does not record it)");
  }
  std::optional<io::Site> site;
  if (!options.site.empty()) site = site_of(options);
  interop::PsinsImportOptions psins;
  if (options.rate_hz > 0.0) psins.rate_hz = options.rate_hz;
  psins.binary = options.binary || options.precision != 0 || options.float32 || options.float64;
  if (options.precision == 32 || options.float32) psins.precision = interop::PsinsPrecision::float32;
  if (options.precision == 64 || options.float64) psins.precision = interop::PsinsPrecision::float64;
  psins.allow_gaps = options.allow_gaps;
  psins.rebuild_time = options.rebuild_time;

  io::AtomicFileWriter out(options.out);
  const interop::PsinsImportSummary summary = interop::import_psins(options.inputs[0], psins, out.stream());
  out.commit();
  if (!options.manifest.empty()) {
    const std::optional<double> rate = psins.rate_hz ? psins.rate_hz
                                       : summary.nominal_interval > 0.0 ? std::optional<double>(1.0 / summary.nominal_interval)
                                                                        : std::nullopt;
    write_import_manifest(options, *site, rate, io::ImuLayout{});
  }
  if (!options.quiet) {
    std::cout << "sinscal import: " << summary.rows << " rows of " << options.inputs[0] << " ("
              << (psins.binary ? "binary" : std::to_string(summary.columns) + " columns") << ", "
              << io::format_fixed(summary.t_first, 3) << " s to " << io::format_fixed(summary.t_last, 3) << " s";
    if (summary.nominal_interval > 0.0) {
      std::cout << ", " << io::format_double(1.0 / summary.nominal_interval) << " Hz";
    }
    std::cout << ") written to " << options.out << "\n";
    if (!summary.detection.empty()) std::cout << "  " << summary.detection << "\n";
    if (summary.gaps > 0) {
      std::cout << "  " << summary.gaps << " gaps (longest step " << io::format_double(summary.largest_step)
                << " s), kept as they are\n";
    }
    if (psins.rebuild_time) {
      std::cout << "  time stamps rebuilt as t_1 + k / " << io::format_double(options.rate_hz)
                << " Hz (largest change " << io::format_double(summary.largest_time_correction) << " s)\n";
    }
    if (!options.manifest.empty()) std::cout << "  manifest " << options.manifest << " (no reference)\n";
  }
  return 0;
}

}  // namespace

void add_import_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<ImportOptions>();
  CLI::App* sub = app.add_subcommand(
      "import",
      "Convert IMU data of another tool into imu.csv (docs/formats.md section 4): psins (rows of wm(3) vm(3) t, rad, "
      "m/s, s), imu_tk ACC GYRO (t x y z counts), imucal CSV, psins-imu (PSINS's .imu text file), rosbag BAG --topic T "
      "(ROS 1, sensor_msgs/Imu)");
  sub->add_option("format", options->format, "input layout")
      ->required()
      ->check(CLI::IsMember({"psins", "imu_tk", "imucal", "psins-imu", "rosbag"}))
      ->type_name("psins|imu_tk|imucal|psins-imu|rosbag");
  sub->add_option("file", options->inputs, "input data file(s) (imu_tk: ACC GYRO)")->required()->type_name("FILE...");
  sub->add_option("--out", options->out, "output imu.csv (docs/formats.md section 4)")->required()->type_name("imu.csv");
  sub->add_option("--rate-hz,--rate", options->rate_hz,
                  "nominal sample rate: checks the time steps; required for 6-column files (then t = k / rate)")
      ->check(positive_number())
      ->type_name("R");
  sub->add_flag("--binary", options->binary,
                "PSINS binfile (7 float64 a record) or binfile32 (7 float32) layout, no header; the precision is "
                "detected unless given");
  CLI::Option* precision = sub->add_option("--precision", options->precision, "binary records of float32 or float64")
                               ->check(CLI::IsMember({32, 64}))
                               ->type_name("32|64");
  CLI::Option* f32 = sub->add_flag("--float32", options->float32, "binary records of float32 (--precision 32)");
  CLI::Option* f64 = sub->add_flag("--float64", options->float64, "binary records of float64 (--precision 64)");
  precision->excludes(f32)->excludes(f64);
  f32->excludes(f64);
  CLI::Option* rate = sub->get_option("--rate-hz");
  sub->add_flag("--rebuild-time", options->rebuild_time,
                "replace the time stamps by t_1 + k / R (float32 time stamps carry up to 6e-5 s of rounding)")
      ->needs(rate);
  sub->add_flag("--allow-gaps", options->allow_gaps,
                "accept steps longer than nominal (missing samples, up to 1e4 steps); shorter steps stay errors");
  sub->add_option("--count-weight", options->count_weight,
                  "imu_tk: the counts' weights, rate = (count - zero) * weight (e.g. \"gyro=1.598e-4 rad/s,"
                  "accelerometer=0.0006 m/s^2\")")
      ->type_name("gyro=Q,accelerometer=Q");
  sub->add_option("--count-zero", options->count_zero,
                  "imu_tk: the count of zero rate, for both triads or each (gyro=N,accelerometer=N; N or a:b:c per axis)")
      ->type_name("N");
  sub->add_flag("--keep-counts", options->keep_counts,
                "imu_tk: write the counts; the manifest (--manifest) carries count_weight and count_zero");
  sub->add_option("--topic", options->topic, "rosbag: the sensor_msgs/Imu topic")->type_name("T");
  sub->add_option("--manifest", options->manifest, "also write a run manifest without a reference")->type_name("run.json");
  sub->add_option("--site", options->site, "the manifest's site (psins-imu: the file's header)")->type_name("LAT,LON,H");
  sub->add_option("--gravity", options->gravity, "the manifest's local gravity (default: normal gravity)")
      ->check(positive_number())
      ->type_name("M/S^2");
  sub->add_flag("--quiet", options->quiet, "print nothing on success");
  commands.push_back({sub, [options, sub] { return run_import(*options, *sub); }});
}

}  // namespace sinscal::cli
