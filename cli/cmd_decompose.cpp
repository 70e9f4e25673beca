// sinscal decompose PARAMS.json [--json OUT.json]: the polar decomposition of docs/formats.md section 3 for both
// installation matrices of a parameter file, as a table (arcsec and 1e-3 rad) and optionally as the
// docs/formats.md section 5 JSON (rad).
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "shipped_files.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"

namespace sinscal::cli {

namespace {
using units::kPi;
constexpr double kArcsecPerRad = 180.0 * 3600.0 / kPi;
constexpr double kMilliradPerRad = 1e3;  // the table's "1e-3 rad" columns

// Table layout: label column, then numbers right-aligned in fixed-width columns.
constexpr std::size_t kLabelWidth = 18;
constexpr std::size_t kNumberWidth = 13;
constexpr int kArcsecDecimals = 3;       // 1e-3 arcsec ~ 5e-9 rad, below any calibration accuracy
constexpr int kMilliradDecimals = 6;     // the same resolution in 1e-3 rad
constexpr int kDifferenceDecimals = 4;   // second-order differences are small: one more digit

struct DecomposeOptions {
  std::string params_path;  // PARAMS.json
  std::string json_path;    // OUT.json, empty: no JSON output
};

using io::pad_left;
using io::pad_right;

std::string center(const std::string& text, std::size_t width) {
  if (text.size() >= width) return " " + text;
  const std::size_t left = (width - text.size() + 1) / 2;
  return std::string(left, ' ') + text + std::string(width - text.size() - left, ' ');
}

std::string arcsec(double rad, int decimals = kArcsecDecimals) {
  return pad_left(io::format_fixed(rad * kArcsecPerRad, decimals), kNumberWidth);
}

std::string millirad(double rad) {
  return pad_left(io::format_fixed(rad * kMilliradPerRad, kMilliradDecimals), kNumberWidth);
}

void print_angle_row(std::ostream& out, const std::string& label, double exact, double first_order) {
  out << "  " << pad_right(label, kLabelWidth) << arcsec(exact) << millirad(exact) << arcsec(first_order)
      << millirad(first_order) << arcsec(exact - first_order, kDifferenceDecimals) << "\n";
}

void print_angles(std::ostream& out, const std::string& symbol, const Vector3& exact, const Vector3& first_order,
                  double exact_inf, double first_order_inf, double exact_l2, double first_order_l2) {
  static const char* const kAxes[3] = {"_x", "_y", "_z"};
  for (int i = 0; i < 3; ++i) {
    print_angle_row(out, symbol + kAxes[i], exact(i), first_order(i));
  }
  print_angle_row(out, "|" + symbol + "|_inf", exact_inf, first_order_inf);
  print_angle_row(out, "|" + symbol + "|_2", exact_l2, first_order_l2);
}

void print_triad(std::ostream& out, const std::string& sensor, const Matrix3& dC, const PolarDecomposition& d) {
  out << sensor << "\n";
  out << "  " << pad_right("", kLabelWidth) << center("exact", 2 * kNumberWidth)
      << center("first order", 2 * kNumberWidth) << pad_left("exact-f.o.", kNumberWidth) << "\n";
  out << "  " << pad_right("angle", kLabelWidth);
  for (int form = 0; form < 2; ++form) {
    out << pad_left("arcsec", kNumberWidth) << pad_left("1e-3 rad", kNumberWidth);
  }
  out << pad_left("arcsec", kNumberWidth) << "\n";
  print_angles(out, "mu", d.exact.mu, d.first_order.mu, d.exact.mu_inf, d.first_order.mu_inf, d.exact.mu_l2,
               d.first_order.mu_l2);
  print_angles(out, "eta", d.exact.eta, d.first_order.eta, d.exact.eta_inf, d.first_order.eta_inf,
               d.exact.eta_l2, d.first_order.eta_l2);

  out << "\n  residual dC - dC_model after compensating with a simplified model (first order)\n";
  out << "  " << pad_right("", kLabelWidth) << center("max |entry|", 2 * kNumberWidth)
      << center("L2 (Frobenius)", 2 * kNumberWidth) << "\n";
  out << "  " << pad_right("model", kLabelWidth);
  for (int norm = 0; norm < 2; ++norm) {
    out << pad_left("arcsec", kNumberWidth) << pad_left("1e-3 rad", kNumberWidth);
  }
  out << "\n";
  for (const InstallationModel model : kInstallationModels) {
    const Matrix3 residual = installation_residual(dC, model);
    const double max_abs = residual.cwiseAbs().maxCoeff();
    const double l2 = residual.norm();
    out << "  " << pad_right(std::string(io::installation_model_name(model)), kLabelWidth) << arcsec(max_abs)
        << millirad(max_abs) << arcsec(l2) << millirad(l2) << "\n";
  }
}

PolarDecomposition decompose_or_throw(const std::string& file, const std::string& sensor, const Matrix3& dC) {
  try {
    return decompose_installation(dC);
  } catch (const std::invalid_argument& e) {
    // The reader already requires det(I + dC) > 0, so this is a safety net, not an expected path.
    io::throw_input_error(file, sensor + ".installation", e.what());
  }
}

// Removes the padding that centred headers leave at the end of a line.
std::string strip_trailing_spaces(const std::string& text) {
  std::string out;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    line.erase(line.find_last_not_of(' ') + 1);
    out += line + "\n";
  }
  return out;
}

int run_decompose(const DecomposeOptions& options) {
  const ImuParameters parameters = io::load_imu_parameters(options.params_path);
  const PolarDecomposition gyro = decompose_or_throw(options.params_path, "gyro", parameters.gyro.installation);
  const PolarDecomposition accelerometer =
      decompose_or_throw(options.params_path, "accelerometer", parameters.accelerometer.installation);

  // Everything is computed before anything is written: an error leaves no output behind.
  std::ostringstream table;
  table << "sinscal decompose: " << options.params_path << "\n"
        << "C = I + dC = R P; exact: SVD polar factors (eta = log R, mu = off-diagonal of P);\n"
        << "first order: S(mu) = (dC + dC^T)/2 off the diagonal, [eta x] = (dC - dC^T)/2.\n\n";
  print_triad(table, "gyro", parameters.gyro.installation, gyro);
  table << "\n";
  print_triad(table, "accelerometer", parameters.accelerometer.installation, accelerometer);

  if (!options.json_path.empty()) {
    io::write_file_atomically(options.json_path, io::dump_json(io::decomposition_to_json(gyro, accelerometer)));
    table << "\ndecomposition written to " << options.json_path << "\n";
  }
  std::cout << strip_trailing_spaces(table.str()) << std::flush;
  return 0;
}
}  // namespace

void add_decompose_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<DecomposeOptions>();
  CLI::App* sub = app.add_subcommand(
      "decompose",
      "Polar decomposition C = I + dC = R P of both installation matrices of a parameter file: "
      "misalignment angles eta and non-orthogonal angles mu (exact and first order), their norms, "
      "and the residual of each simplified installation model");
  sub->add_option("params", options->params_path, "parameter file (gyro and accelerometer, SI units)")
      ->required()
      ->type_name("PARAMS.json")
      ->transform(shipped_file("params"));
  sub->add_option("--json", options->json_path,
                  "also write {\"gyro\": {\"exact\": D, \"first_order\": D}, \"accelerometer\": ...} "
                  "(angles in rad) to this file, atomically")
      ->type_name("OUT.json")
      ->check([](const std::string& path) { return path.empty() ? std::string("empty file name") : std::string(); });
  commands.push_back({sub, [options] { return run_decompose(*options); }});
}

}  // namespace sinscal::cli
