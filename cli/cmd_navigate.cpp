// sinscal navigate PARAMS.json [--latitude DEG] [--hours H] [--json OUT.json] [--series DIR]:
// static navigation with the residual installation error of each simplified model
// (simulator/navigate_experiment.hpp), computed by the nonlinear mechanization and by the linear
// error model. Prints a table (one row per figure, one column per model, the better simplified
// model of each row); --json writes docs/formats.md section 5 (arcmin, m/s, nmi); --series one CSV per model (SI).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"
#include "shipped_files.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/report/budget_json.hpp"
#include "sinscal/simulator/navigate_experiment.hpp"
#include "sinscal/simulator/navigation_budget.hpp"

namespace sinscal::cli {

namespace {
using units::kPi;

constexpr double kArcminPerRad = 180.0 * 60.0 / kPi;
constexpr double kMetersPerNauticalMile = 1852.0;  // international nautical mile
constexpr double kSecondsPerHour = 3600.0;
constexpr double kMaxHours = 8766.0;  // a year: a guard against typos, not a limit of the method

// Figures below this are "numerically zero" when comparing the two methods (1e-9 of the unit:
// far below any reported digit, far above the round-off of a 48 h run).
constexpr double kZeroFloorArcmin = 1e-6;
constexpr double kZeroFloorVelocity = 1e-6;   // [m/s]
constexpr double kZeroFloorNmi = 1e-6;

// Table layout.
constexpr std::size_t kLabelWidth = 24;
constexpr std::size_t kNumberWidth = 18;

struct NavigateOptions {
  std::string params_path;   // PARAMS.json
  double latitude_deg = 45.75;
  double hours = 48.0;
  std::string json_path;     // OUT.json, empty: none
  std::string series_dir;    // DIR, empty: none
  bool budget = false;       // --budget: PARAMS.json is a calibration result, the budget of its covariance
  bool latitude_given = false;
  int monte_carlo = 0;       // --monte-carlo N: also N parameter draws (budget only)
  std::uint64_t seed = 1;    // of the draws
  std::string trajectory;    // --trajectory SEQ.json (budget only): along the sequence; empty: static
};

/// How one figure is shown: label, unit conversion from SI, decimals.
struct FigureFormat {
  NavigationFigure figure;
  const char* json_key;  // docs/formats.md section 5
  const char* label;     // table row
  double scale;          // display unit per SI unit
  int decimals;
  double zero_floor;     // in display units
};

const std::vector<FigureFormat>& figure_formats() {
  static const std::vector<FigureFormat> formats = {
      {NavigationFigure::pitch, "pitch_arcmin", "pitch [arcmin]", kArcminPerRad, 4, kZeroFloorArcmin},
      {NavigationFigure::roll, "roll_arcmin", "roll [arcmin]", kArcminPerRad, 4, kZeroFloorArcmin},
      {NavigationFigure::yaw, "yaw_arcmin", "yaw [arcmin]", kArcminPerRad, 4, kZeroFloorArcmin},
      {NavigationFigure::v_east, "v_east_mps", "east velocity [m/s]", 1.0, 4, kZeroFloorVelocity},
      {NavigationFigure::v_north, "v_north_mps", "north velocity [m/s]", 1.0, 4, kZeroFloorVelocity},
      {NavigationFigure::latitude, "latitude_arcmin", "latitude [arcmin]", kArcminPerRad, 4, kZeroFloorArcmin},
      {NavigationFigure::longitude, "longitude_arcmin", "longitude [arcmin]", kArcminPerRad, 4, kZeroFloorArcmin},
      {NavigationFigure::position, "position_nmi", "position [nmi]", 1.0 / kMetersPerNauticalMile, 4,
       kZeroFloorNmi},
  };
  return formats;
}

double display_value(const NavigationErrors& errors, const FigureFormat& format) {
  return figure_value(errors, format.figure) * format.scale;
}

using io::pad_left;
using io::pad_right;

/// A whole-string decimal number (CLI11 validators see the text before its conversion).
bool parse_number(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(value);
}

std::string model_name(InstallationModel model) { return std::string(io::installation_model_name(model)); }

/// E of docs/formats.md section 5 for one run: each figure's largest absolute value in display units.
nlohmann::json figures_to_json(const NavigationErrors& peak) {
  nlohmann::json E = nlohmann::json::object();
  for (const FigureFormat& format : figure_formats()) {
    E[format.json_key] = display_value(peak, format);
  }
  return E;
}

/// The simplified model (misalignment or lower-triangular) with the smaller error of a row;
/// "tie" when they agree to the displayed precision of the row.
std::string better_simplified(const std::vector<NavigateModelResult>& results, const FigureFormat& format) {
  const NavigateModelResult* best = nullptr;
  const NavigateModelResult* other = nullptr;
  for (const NavigateModelResult& result : results) {
    if (result.model == InstallationModel::full) continue;
    if (best == nullptr) {
      best = &result;
    } else if (display_value(result.nonlinear.peak, format) < display_value(best->nonlinear.peak, format)) {
      other = best;
      best = &result;
    } else {
      other = &result;
    }
  }
  if (best == nullptr || other == nullptr) return "-";
  const double resolution = 0.5 * std::pow(10.0, -format.decimals);
  if (display_value(other->nonlinear.peak, format) - display_value(best->nonlinear.peak, format) < resolution) {
    return "tie";
  }
  return model_name(best->model);
}

/// The largest relative difference between the two methods over all models and figures.
struct Agreement {
  double worst = 0.0;
  std::string where = "-";
};

Agreement agreement(const std::vector<NavigateModelResult>& results) {
  Agreement a;
  for (const NavigateModelResult& result : results) {
    for (const FigureFormat& format : figure_formats()) {
      const double difference = relative_difference(display_value(result.nonlinear.peak, format),
                                                    display_value(result.linear.peak, format), format.zero_floor);
      if (difference > a.worst) {
        a.worst = difference;
        a.where = std::string(format.json_key) + ", " + model_name(result.model);
      }
    }
  }
  return a;
}

std::string series_csv(const NavigateModelResult& result) {
  std::string csv =
      "t,pitch,roll,yaw,v_east,v_north,latitude,longitude,position,"
      "linear_pitch,linear_roll,linear_yaw,linear_v_east,linear_v_north,linear_latitude,linear_longitude,"
      "linear_position\n";
  const std::size_t rows = std::min(result.nonlinear.series.size(), result.linear.series.size());
  for (std::size_t k = 0; k < rows; ++k) {
    const NavigationErrors& nonlinear = result.nonlinear.series[k];
    const NavigationErrors& linear = result.linear.series[k];
    io::append_double(csv, nonlinear.t);
    for (const NavigationErrors* errors : {&nonlinear, &linear}) {
      for (const NavigationFigure figure : kNavigationFigures) {
        csv += ',';
        io::append_double(csv, figure_value(*errors, figure) + 0.0);  // + 0.0: no "-0" in the file
      }
    }
    csv += '\n';
  }
  return csv;
}

std::string series_file(const std::string& dir, InstallationModel model) {
  return (std::filesystem::path(dir) / ("navigate_" + model_name(model) + ".csv")).string();
}

std::string residual_description(const Matrix3& dC, InstallationModel model) {
  const double max_entry = installation_residual(dC, model).cwiseAbs().maxCoeff();
  return io::format_fixed(max_entry * kArcminPerRad * 60.0, 2) + " arcsec";
}

/// --budget: the navigation errors the result's covariance leaves (simulator/navigation_budget.hpp).
int run_budget(const NavigateOptions& options) {
  report::BudgetRequest request;
  request.result_path = options.params_path;
  request.hours = options.hours;
  if (options.latitude_given) request.latitude = options.latitude_deg * units::kDeg;
  request.monte_carlo = options.monte_carlo;
  request.seed = options.seed;
  request.trajectory_path = options.trajectory;
  const report::BudgetOutcome outcome = report::budget_run(request);
  const report::BudgetInputs& inputs = outcome.inputs;
  const NavigationBudgetConfig& config = outcome.config;
  const std::vector<NavigationSigma>& budget = outcome.budget;
  const std::vector<NavigationSigma>& monte_carlo = outcome.monte_carlo;
  std::ostringstream table;
  table << "sinscal navigate --budget: " << options.params_path << "\n";
  if (outcome.trajectory) {
    table << "free-inertial navigation along " << options.trajectory << " at latitude "
          << io::format_fixed(config.site.latitude / units::kDeg, 4) << " deg (its "
          << io::format_fixed(outcome.trajectory->duration(), 1) << " s, then at rest in its final attitude), true "
          << "initial state, height held, for " << io::format_fixed(options.hours, 3) << " h.\n";
  } else {
    table << "free-inertial navigation at rest at latitude " << io::format_fixed(config.site.latitude / units::kDeg, 4)
          << " deg, level, body axes East-North-Up, true initial state, height held, for "
          << io::format_fixed(options.hours, 3) << " h.\n";
  }
  table << "1-sigma (root-mean-square) errors left by the result's covariance over the 24 parameters\n"
        << "(linear covariance propagation through the static error model";
  if (!monte_carlo.empty()) table << "; in brackets a Monte Carlo of " << options.monte_carlo << " draws, seed " << options.seed;
  table << "):\n";
  if (!inputs.left_out.empty()) {
    table << "left out (not in the sensor model):";
    for (const std::string& name : inputs.left_out) table << " " << name;
    table << "\n";
  }
  table << pad_left("t [h]", 10) << pad_left("position [m]", kNumberWidth + 8) << pad_left("velocity [m/s]", kNumberWidth + 8)
        << pad_left("heading [arcmin]", kNumberWidth + 8) << "\n";
  const auto cell = [&monte_carlo](double value, std::size_t k, double NavigationSigma::*member, double scale) {
    std::string text = io::format_significant(value * scale, 4);
    if (!monte_carlo.empty()) text += " (" + io::format_significant(monte_carlo[k].*member * scale, 4) + ")";
    return text;
  };
  for (std::size_t k = 0; k < budget.size(); ++k) {
    const double hours = budget[k].t / kSecondsPerHour;
    const bool whole_hour = std::abs(hours - std::round(hours)) < 1e-9;
    const bool shown = k + 1 == budget.size() || (whole_hour && (hours <= 4.0 || std::fmod(std::round(hours), 6.0) == 0.0));
    if (!shown || k == 0) continue;
    table << pad_left(io::format_fixed(hours, 2), 10)
          << pad_left(cell(budget[k].position, k, &NavigationSigma::position, 1.0), kNumberWidth + 8)
          << pad_left(cell(budget[k].velocity, k, &NavigationSigma::velocity, 1.0), kNumberWidth + 8)
          << pad_left(cell(budget[k].heading, k, &NavigationSigma::heading, kArcminPerRad), kNumberWidth + 8) << "\n";
  }
  const std::optional<double> linear_end = small_angle_range_end(budget);
  if (linear_end) {
    const std::string note = "from t = " + io::format_fixed(*linear_end / kSecondsPerHour, 2) +
                             " h an attitude sigma exceeds " + io::format_fixed(kSmallAngleBudgetLimit / units::kDeg, 0) +
                             " deg: the small-angle error model no longer holds there, and the figures from then on "
                             "are an order of magnitude only (a calibration this coarse does not navigate free-inertially)";
    table << "\n" << note << "\n";
    std::cerr << "sinscal: warning: " << options.params_path << ": " << note << "\n";
  }
  if (!options.json_path.empty()) {
    nlohmann::json json = outcome.json;
    if (linear_end) json["linear_model_ends_s"] = *linear_end;
    io::write_file_atomically(options.json_path, io::dump_json(json));
    table << "\nresults written to " << options.json_path << "\n";
  }
  std::cout << table.str() << std::flush;
  return 0;
}

// The series folder is made before the run: a folder that cannot be made fails at once and
// leaves no JSON behind.
void make_series_folder(const std::string& series_dir) {
  if (series_dir.empty()) return;
  std::error_code error;
  std::filesystem::create_directories(series_dir, error);
  if (error || !std::filesystem::is_directory(series_dir)) {
    io::throw_input_error(series_dir, "",
                          "cannot create the series folder" + (error ? ": " + error.message() : std::string()));
  }
}

// The table: the run's settings, each model's residual and its largest errors.
void print_navigate_table(std::ostream& table, const NavigateOptions& options, const ImuParameters& parameters,
                          const std::vector<NavigateModelResult>& results) {
  table << "sinscal navigate: " << options.params_path << "\n"
        << "static navigation at latitude " << io::format_fixed(options.latitude_deg, 4) << " deg, height 0 m, for "
        << io::format_fixed(options.hours, 3) << " h: level, body axes\n"
        << "East-North-Up, true initial attitude, zero velocity, fixed-height vertical channel.\n"
        << "The only error is the installation residual dC - dC_model of each model\n"
        << "(largest entry, gyro / accelerometer):\n";
  for (const NavigateModelResult& result : results) {
    table << "  " << pad_right(model_name(result.model), 18)
          << residual_description(parameters.gyro.installation, result.model) << " / "
          << residual_description(parameters.accelerometer.installation, result.model) << "\n";
  }
  table << "\nlargest absolute error over the run (nonlinear mechanization, 100 Hz)\n";
  table << pad_right("", kLabelWidth);
  for (const NavigateModelResult& result : results) {
    table << pad_left(model_name(result.model), kNumberWidth);
  }
  table << "   better simplified model\n";
  for (const FigureFormat& format : figure_formats()) {
    table << pad_right(format.label, kLabelWidth);
    for (const NavigateModelResult& result : results) {
      table << pad_left(io::format_fixed(display_value(result.nonlinear.peak, format), format.decimals), kNumberWidth);
    }
    table << "   " << better_simplified(results, format) << "\n";
  }
}

// The --json document (docs/formats.md section 5).
nlohmann::json navigate_json(const NavigateOptions& options, const NavigateConfig& config,
                             const std::vector<NavigateModelResult>& results, const Agreement& worst) {
  nlohmann::json document;
  nlohmann::json linear_models = nlohmann::json::object();
  for (const NavigateModelResult& result : results) {
    document["models"][model_name(result.model)] = figures_to_json(result.nonlinear.peak);
    linear_models[model_name(result.model)] = figures_to_json(result.linear.peak);
  }
  document["linear_error_model"] = {{"models", linear_models}};
  document["max_relative_difference"] = worst.worst;
  document["settings"] = {{"params", options.params_path},
                          {"latitude_deg", options.latitude_deg},
                          {"height_m", 0.0},
                          {"hours", options.hours},
                          {"rate_hz", config.rate_hz},
                          {"method", "nonlinear mechanization (models); linear error model (linear_error_model)"}};
  return document;
}

int run_navigate(const NavigateOptions& options) {
  if (options.budget) return run_budget(options);
  const ImuParameters parameters = io::load_imu_parameters(options.params_path);
  make_series_folder(options.series_dir);

  NavigateConfig config;
  config.site = Geodetic{options.latitude_deg * units::kDeg, 0.0, 0.0};
  config.duration = options.hours * kSecondsPerHour;
  const std::vector<NavigateModelResult> results =
      run_navigate_experiment(config, parameters.gyro.installation, parameters.accelerometer.installation);

  // Everything is computed before anything is written: an error leaves no output behind.
  std::ostringstream table;
  print_navigate_table(table, options, parameters, results);
  const Agreement worst = agreement(results);
  table << "\nlinear static error model (Boost.Odeint) against the nonlinear mechanization: largest\n"
        << "relative difference " << io::format_fixed(100.0 * worst.worst, 3) << " % (" << worst.where << ")\n";

  // Outputs: every file goes to its temporary name first and all are renamed into place only
  // when every one was written, so a failure (an unwritable path, a folder where a series file
  // goes) leaves none of them behind. The series folder exists already.
  std::vector<std::unique_ptr<io::AtomicFileWriter>> outputs;
  const auto add_output = [&outputs](const std::string& path, const std::string& content) {
    outputs.push_back(std::make_unique<io::AtomicFileWriter>(path));
    outputs.back()->stream() << content;
  };
  if (!options.json_path.empty()) {
    add_output(options.json_path, io::dump_json(navigate_json(options, config, results, worst)));
    table << "\nresults written to " << options.json_path << "\n";
  }
  if (!options.series_dir.empty()) {
    for (const NavigateModelResult& result : results) {
      add_output(series_file(options.series_dir, result.model), series_csv(result));
    }
    table << "time series (one row a minute, SI units: rad, m/s, m) written to " << options.series_dir
          << "/navigate_<model>.csv\n";
  }
  for (const std::unique_ptr<io::AtomicFileWriter>& output : outputs) output->commit();
  std::cout << table.str() << std::flush;
  return 0;
}

}  // namespace

void add_navigate_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<NavigateOptions>();
  CLI::App* sub = app.add_subcommand(
      "navigate",
      "Static navigation errors left by each simplified installation model (full, misalignment, "
      "lower-triangular): the residual dC - dC_model of both triads is the only error of an otherwise "
      "perfect IMU at rest, level, axes East-North-Up. Computed by the nonlinear mechanization at 100 Hz "
      "and by the linearised static error model; prints the largest absolute errors per model");
  sub->add_option("params", options->params_path, "parameter file (docs/formats.md section 4; only the installation matrices are used)")
      ->required()
      ->type_name("PARAMS.json")
      ->transform(shipped_file("params"));
  sub->add_option("--latitude", options->latitude_deg, "site latitude in degrees, north positive (default 45.75)")
      ->type_name("DEG")
      ->check([](const std::string& text) {
        double value = 0.0;
        if (!parse_number(text, value)) return std::string("expected a number of degrees, got '" + text + "'");
        return std::abs(value) < 90.0 ? std::string() : std::string("latitude must be inside (-90, 90) deg");
      });
  sub->add_option("--hours", options->hours, "duration of the static navigation in hours (default 48)")
      ->type_name("H")
      ->check([](const std::string& text) {
        double value = 0.0;
        if (!parse_number(text, value)) return std::string("expected a number of hours, got '" + text + "'");
        // At least one sample of the 100 Hz mechanization; at most a year (~1 min of CPU per 10 days).
        return value * kSecondsPerHour >= 0.01 && value <= kMaxHours
                   ? std::string()
                   : std::string("hours must be at least 0.01 s and at most 8766 h (a year)");
      });
  sub->add_option("--json", options->json_path,
                  "also write {\"models\": {\"full\": E, \"misalignment\": E, \"lower-triangular\": E}} with "
                  "E = {pitch_arcmin, roll_arcmin, yaw_arcmin, v_east_mps, v_north_mps, latitude_arcmin, "
                  "longitude_arcmin, position_nmi} (largest absolute errors), atomically")
      ->type_name("OUT.json")
      ->check([](const std::string& path) { return path.empty() ? std::string("empty file name") : std::string(); });
  CLI::Option* series = sub->add_option("--series", options->series_dir,
                  "also write DIR/navigate_<model>.csv: the error time series of both methods, one row a "
                  "minute, SI units (rad, m/s, m)")
      ->type_name("DIR")
      ->check([](const std::string& path) { return path.empty() ? std::string("empty folder name") : std::string(); });
  sub->add_flag("--budget", options->budget,
                "PARAMS.json is a calibration result: the position, velocity and heading 1-sigma of free-inertial "
                "navigation that its covariance leaves, by linear covariance propagation (docs/navigate.md); --json "
                "writes {\"budget\": {\"t_s\", \"position_sigma_m\", \"velocity_sigma_mps\", \"heading_sigma_rad\", ...}}")
      ->excludes(series);
  sub->add_option("--monte-carlo", options->monte_carlo,
                  "with --budget: also N draws of the parameters from the covariance, navigated one by one (a check of "
                  "the propagation)")
      ->type_name("N")
      ->check(CLI::Range(2, 100000))
      ->needs("--budget");
  sub->add_option("--seed", options->seed, "seed of the --monte-carlo draws (default 1)")->type_name("N")->needs("--monte-carlo");
  sub->add_option("--trajectory", options->trajectory,
                  "with --budget: the budget along a turntable sequence (docs/formats.md section 4) at its site, then at "
                  "rest in its final attitude, instead of at rest, level, East-North-Up")
      ->type_name("SEQ.json")
      ->needs("--budget")
      ->excludes("--latitude")
      ->transform(shipped_file("sequences"));
  commands.push_back({sub, [options, sub] {
                        options->latitude_given = sub->count("--latitude") > 0;
                        return run_navigate(*options);
                      }});
}

}  // namespace sinscal::cli
