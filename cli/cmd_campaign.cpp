// sinscal campaign RESULT.json... --out MODEL.json [--degree N] [--reference-temperature T] [--quiet]
// The calibrations of one IMU at several temperatures fitted as polynomials in (T - T0) with the
// runs' full covariances and the run-to-run repeatability (runs/campaign_run.hpp,
// campaign/temperature_model.hpp); MODEL.json written atomically, a table of the fit on stdout.
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "engineering_units.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/runs/campaign_run.hpp"

namespace sinscal::cli {

namespace {

struct CampaignOptions {
  std::vector<std::string> results;  // RESULT.json...
  std::string out;                   // MODEL.json
  int degree = 2;
  double reference_temperature_c = 25.0;
  bool quiet = false;
};

/// The display unit of a parameter state by its name (the names of docs/formats.md section 6).
EngineeringUnit unit_of(const std::string& state) {
  if (state.rfind("gyro.bias", 0) == 0) return engineering_unit(Quantity::gyro_bias);
  if (state.rfind("accelerometer.bias", 0) == 0) return engineering_unit(Quantity::accelerometer_bias);
  if (state.find(".scale_factor_error") != std::string::npos) return engineering_unit(Quantity::scale_factor);
  if (state.find(".installation") != std::string::npos || state.find(".misalignment") != std::string::npos) {
    return engineering_unit(Quantity::installation);
  }
  return {"SI", 1.0};
}

constexpr std::size_t kNameWidth = 44;
constexpr std::size_t kCell = 22;

void print_model(std::ostream& out, const runs::CampaignModel& model, const CampaignOptions& options) {
  const campaign::TemperatureModel& m = model.model;
  out << "sinscal campaign: " << model.results.size() << " results, " << m.distinct_temperatures
      << " temperatures from " << io::format_significant(m.min_temperature_c, 6) << " to "
      << io::format_significant(m.max_temperature_c, 6) << " degC (the model's range)\n"
      << "p(T) = sum_k c_k (T - " << io::format_significant(m.reference_temperature_c, 6) << " degC)^k, degree " << m.degree
      << "; +-: 1-sigma; r: repeatability (turn-on to turn-on 1-sigma); unit per degC^k\n\n"
      << "  " << io::pad_right("parameter [unit]", kNameWidth);
  for (int k = 0; k <= m.degree; ++k) out << io::pad_left("c" + std::to_string(k), kCell);
  out << io::pad_left("r", kCell / 2) << "  degree\n";
  for (std::size_t i = 0; i < model.states.size(); ++i) {
    const campaign::ParameterFit& f = m.parameters[i];
    const EngineeringUnit unit = unit_of(model.states[i]);
    out << "  " << io::pad_right(model.states[i] + " [" + unit.name + "]", kNameWidth);
    for (int k = 0; k <= m.degree; ++k) {
      out << io::pad_left(io::format_significant(f.coefficients(k) / unit.si_per_unit, 4) + " +-" +
                              io::format_significant(f.sigma(k) / unit.si_per_unit, 2),
                          kCell);
    }
    out << io::pad_left(io::format_significant(f.repeatability / unit.si_per_unit, 3), kCell / 2) << "  "
        << (f.degree_check == campaign::DegreeCheck::adequate   ? "adequate"
            : f.degree_check == campaign::DegreeCheck::too_low ? "too low (c" + std::to_string(m.degree + 1) + " at " +
                                                                       io::format_significant(*f.next_z, 2) + " sigma)"
                                                                 : "c" + std::to_string(m.degree) + " not significant")
        << "\n";
  }
  std::vector<std::string> too_low;
  std::size_t not_significant = 0;
  for (std::size_t i = 0; i < model.states.size(); ++i) {
    if (m.parameters[i].degree_check == campaign::DegreeCheck::too_low) too_low.push_back(model.states[i]);
    if (m.parameters[i].degree_check == campaign::DegreeCheck::not_significant) ++not_significant;
  }
  out << "\n";
  if (!too_low.empty()) {
    out << "degree " << m.degree << " is too low for " << too_low.size() << " parameter(s) (the degree "
        << m.degree + 1 << " coefficient beyond " << io::format_significant(m.too_low_threshold_z, 3)
        << " sigma, a 5 % false alarm over all parameters): ";
    for (std::size_t i = 0; i < too_low.size(); ++i) out << (i ? ", " : "") << too_low[i];
    out << "; try --degree " << m.degree + 1 << "\n";
  }
  if (m.degree >= 1 && not_significant == model.states.size()) {
    out << "degree " << m.degree << " is too high: no parameter's c" << m.degree
        << " is significant; try --degree " << m.degree - 1 << "\n";
  } else if (m.degree >= 1 && not_significant > 0) {
    out << not_significant << " of " << model.states.size() << " parameters have a c" << m.degree
        << " within 3 sigma of zero (a lower degree describes them)\n";
  }
  if (m.distinct_temperatures < m.degree + 2) {
    out << "the degree equals what " << m.distinct_temperatures
        << " temperatures can determine: nothing is left to check it (add a temperature)\n";
  }
  if (!m.converged) out << "warning: the repeatability's fit did not converge in " << m.iterations << " iterations\n";
  out << "model written to " << options.out << "\n";
}

int run_campaign(const CampaignOptions& options) {
  campaign::FitOptions fit;
  fit.degree = options.degree;
  fit.reference_temperature_c = options.reference_temperature_c;
  const runs::CampaignModel model = runs::fit_campaign(options.results, fit);
  io::write_file_atomically(options.out, io::dump_json(runs::campaign_model_to_json(model)));
  if (!options.quiet) {
    std::ostringstream text;
    print_model(text, model, options);
    std::cout << text.str() << std::flush;
  }
  return 0;
}

}  // namespace

void add_campaign_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<CampaignOptions>();
  CLI::App* sub = app.add_subcommand(
      "campaign",
      "Fit the calibrations of one IMU at several temperatures as polynomials in temperature: every parameter "
      "state with its coefficients' 1-sigma (each run's full covariance, generalised least squares), the "
      "run-to-run repeatability beyond each run's own sigma (restricted maximum likelihood), the degree checked "
      "against the data and the temperature range the model is valid for (docs/campaign.md)");
  sub->add_option("results", options->results,
                  "calibration results of one IMU, each with run.temperature_c (imu.csv's temp_c column or run.json's "
                  "temperature_c) and the same parameter states")
      ->required()
      ->type_name("RESULT.json...");
  sub->add_option("--out", options->out, "the model (docs/formats.md, campaign model), written atomically")
      ->required()
      ->type_name("MODEL.json")
      ->check([](const std::string& path) { return path.empty() ? std::string("empty file name") : std::string(); });
  sub->add_option("--degree", options->degree, "polynomial degree in temperature (default 2)")
      ->type_name("N")
      ->check(CLI::Range(0, 6));
  sub->add_option("--reference-temperature", options->reference_temperature_c,
                  "T0 of the polynomials (T - T0)^k in degC (default 25)")
      ->type_name("T")
      ->check(number_above(-273.15, true));
  sub->add_flag("--quiet", options->quiet, "print nothing on success");
  commands.push_back({sub, [options] { return run_campaign(*options); }});
}

}  // namespace sinscal::cli
