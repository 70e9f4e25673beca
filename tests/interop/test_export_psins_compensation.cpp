// The PSINS export of an IMU with the real-data terms, applied the way PSINS's imuclbt applies a
// clbt structure (docs/conventions.md section 7), compensates noise-free simulated data of ramped
// turns to the simulator's ideal increments: below 1 ug in the turns. The same file without the
// real-data terms (zeros, as a SPEC-model export writes them) leaves the lever-arm, quadratic and
// time-offset errors in.
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "sinscal/interop/export_formats.hpp"
#include "sinscal/mechanization/units.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

using namespace sinscal;
using namespace sinscal::io;
using namespace sinscal::interop;

namespace {

using sinscal::units::kPi;
using sinscal::units::kDeg;
using sinscal::units::kDegPerHour;
constexpr double kG = 9.80665;
constexpr double kMicroG = 1e-6 * kG;
// PSINS base/glvf.m: glv.g0 = 9.7803267715; glv.ug = 1e-6 g0; glv.ugpg2 = glv.ug / g0^2;
// glv.dph = pi/180/3600; glv.dphpg = glv.dph / g0.
constexpr double kPsinsG0 = 9.7803267715;
constexpr double kPsinsUg = 1e-6 * kPsinsG0;
constexpr double kPsinsUgpg2 = kPsinsUg / (kPsinsG0 * kPsinsG0);
constexpr double kPsinsDph = kPi / 180.0 / 3600.0;
constexpr double kPsinsDphpg = kPsinsDph / kPsinsG0;
// Required: less than 1 ug of specific-force error in the turns (docs/conventions.md section 7).
constexpr double kMaxAccelErrorUg = 1.0;
// Gyro: G f is 0.02 deg/h at 1 g; what is left is the first-order treatment of gSens on raw vm.
constexpr double kMaxGyroErrorDegPerHour = 1e-4;
// A finite difference of the rate straddling a jump of the angular acceleration (ramp ends) is
// not the acceleration of either side, in PSINS as in any causal compensation: samples within
// this many of a ramp end are left out of the comparison.
constexpr std::size_t kKinkMargin = 3;

/// The rows of "NAME = [ ... ];" in clbtfile's text layout.
Eigen::MatrixXd clbt_variable(const std::string& text, const std::string& name) {
  const std::size_t position = text.find("\n" + name + " = [\n");
  REQUIRE(position != std::string::npos);
  std::istringstream lines(text.substr(position + name.size() + 6));
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(lines, line) && line.find(']') == std::string::npos;) {
    std::istringstream numbers(line);
    std::vector<double> row;
    for (double x = 0.0; numbers >> x;) row.push_back(x);
    rows.push_back(row);
  }
  Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.front().size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < rows[i].size(); ++j) {
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
    }
  }
  return M;
}

/// clbt as clbtfile('clbt.m') loads it, converted to SI the way the file's header says.
struct Clbt {
  Matrix3 Kg, Ka, gSens;
  Vector3 eb, db, Ka2, rx, ry, rz;
  double tGA = 0.0;
};

Clbt load_clbt(const std::string& text) {
  Clbt c;
  c.Kg = clbt_variable(text, "Kg");
  c.Ka = clbt_variable(text, "Ka");
  c.eb = Vector3(clbt_variable(text, "eb").transpose()) * kPsinsDph;
  c.db = Vector3(clbt_variable(text, "db").transpose()) * kPsinsUg;
  c.Ka2 = Vector3(clbt_variable(text, "Ka2").transpose()) * kPsinsUgpg2;
  c.rx = Vector3(clbt_variable(text, "rx").transpose()) / 100.0;
  c.ry = Vector3(clbt_variable(text, "ry").transpose()) / 100.0;
  c.rz = Vector3(clbt_variable(text, "rz").transpose()) / 100.0;
  c.tGA = clbt_variable(text, "tGA")(0, 0) / 1000.0;
  c.gSens = clbt_variable(text, "gSens") * kPsinsDphpg;
  CHECK(clbt_variable(text, "Kap").isZero(0.0));
  return c;
}

Matrix3 skew(const Vector3& v) {
  Matrix3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

/// imuclbt (with imuadderr's negated errors and imulvS with Cba = I) on one sample:
///   vm = vm - Ka2 .* vm.^2 / ts;  wm = Kg wm - eb ts - gSens vm;  vm = Ka vm - db ts;
///   wb = wm/ts, fb = vm/ts, dwb = (wm - wm_prev)/ts^2;  fb = fb - [e_i . (W r_i)] - tGA wb x fb,
///   W = [dwb x] + [wb x]^2.
struct Compensated {
  Vector3 wm, fb;
};
Compensated imuclbt_sample(const Clbt& c, const ImuSample& raw, const Vector3& wm_previous, double ts) {
  Vector3 vm = raw.dv;
  vm -= c.Ka2.cwiseProduct(vm.cwiseAbs2()) / ts;
  const Vector3 wm = c.Kg * raw.dtheta - c.eb * ts - c.gSens * vm;
  vm = c.Ka * vm - c.db * ts;
  const Vector3 wb = wm / ts;
  const Vector3 dwb = (wm - wm_previous) / (ts * ts);
  const Matrix3 W = skew(dwb) + skew(wb) * skew(wb);
  const Vector3 lever(Vector3::UnitX().dot(W * c.rx), Vector3::UnitY().dot(W * c.ry), Vector3::UnitZ().dot(W * c.rz));
  Vector3 fb = vm / ts - lever;
  fb = fb - c.tGA * wb.cross(fb);
  return {wm, fb};
}

ImuSpec real_data_spec() {
  // data/imus/navigation_grade_real_data.json: SPEC terms plus lever arms ~1 cm, 20-30 ug/g^2,
  // 0.01-0.025 deg/h/g and a 2 ms accelerometer lag.
  ImuSpec spec;
  spec.gyro.fixed.bias = Vector3(0.01, -0.012, 0.008) * kDegPerHour;
  spec.gyro.fixed.scale_factor_error = Vector3(20e-6, -30e-6, 15e-6);
  spec.gyro.fixed.installation << 0, -12, 18, 15, 0, -20, -10, 25, 0;
  spec.gyro.fixed.installation *= kDeg / 3600.0;
  spec.accelerometer.fixed.bias = Vector3(50, -40, 60) * kMicroG;
  spec.accelerometer.fixed.scale_factor_error = Vector3(40e-6, -25e-6, 30e-6);
  spec.accelerometer.fixed.installation << 0, 20, -15, -18, 0, 12, 22, -16, 0;
  spec.accelerometer.fixed.installation *= kDeg / 3600.0;
  spec.extra.accel_lever_arm.col(1) = Vector3(12, -8, 10) * 1e-3;
  spec.extra.accel_lever_arm.col(2) = Vector3(-9, 11, 7) * 1e-3;
  spec.extra.accel_quadratic_scale_factor = Vector3(30, -20, 25) * (kMicroG / (kG * kG));
  spec.extra.gyro_g_sensitivity << 0.02, -0.015, 0.01, 0.012, 0.025, -0.01, -0.008, 0.015, 0.02;
  spec.extra.gyro_g_sensitivity *= kDegPerHour / kG;
  spec.extra.time_offset = 2e-3;
  return spec;
}

struct Errors {
  double accel_ug = 0.0;
  double gyro_deg_per_h = 0.0;
  std::size_t samples = 0;
};

}  // namespace

TEST_CASE("PSINS export with the real-data terms, applied as imuclbt does, leaves < 1 ug in ramped turns",
          "[export][psins]") {
  TurntableSequence q;
  q.site = Geodetic{45.75 * kDeg, 126.63 * kDeg, 150.0};
  q.rate_hz = 100.0;
  q.steps = {TurntableStep::dwell(5.0),
             TurntableStep::rotate(RotationAxis::x, RotationFrame::body, 90 * kDeg, 10 * kDeg, 20 * kDeg),
             TurntableStep::dwell(2.0),
             TurntableStep::rotate(RotationAxis::y, RotationFrame::body, -180 * kDeg, 10 * kDeg, 20 * kDeg),
             TurntableStep::dwell(2.0),
             TurntableStep::rotate(RotationAxis::z, RotationFrame::navigation, 90 * kDeg, 10 * kDeg, 20 * kDeg),
             TurntableStep::dwell(2.0)};
  const TurntableTrajectory trajectory(q);
  const ImuSpec spec = real_data_spec();
  const ImuParameters truth = draw_parameters(spec, 1);
  std::vector<ImuSample> raw, ideal;
  TurntableSimulator(trajectory, truth, spec, SimulationOptions{false, 1, {}})
      .run([&](const ImuSample& s) { raw.push_back(s); }, {});
  TurntableSimulator(trajectory, ImuParameters{}, ImuSpec{}, SimulationOptions{false, 1, {}})
      .run([&](const ImuSample& s) { ideal.push_back(s); }, {});
  REQUIRE(raw.size() == ideal.size());

  // Samples inside turns, away from the ramp ends (the kinks of theta_ddot).
  std::vector<bool> compared(raw.size(), false);
  for (const TurntableSegment& s : trajectory.segments()) {
    if (!s.rotating) continue;
    const std::vector<double> kinks = {s.t_start, s.t_start + s.t_accel, s.t_end - s.t_accel, s.t_end};
    for (std::size_t k = s.sample_begin; k < s.sample_end; ++k) {  // index k: sample k + 1
      bool near = false;
      for (const double t : kinks) {
        near = near || std::abs(static_cast<double>(k + 1) / q.rate_hz - t) <= kKinkMargin / q.rate_hz + 1e-9;
      }
      compared[k] = !near;
    }
  }

  ExportMetadata metadata;
  metadata.extra = spec.extra;
  const std::vector<ExportFile> files = export_calibration(truth, metadata, ExportFormat::psins);
  REQUIRE(files.size() == 1);
  ExportMetadata without_terms;  // the same calibration written without the real-data terms
  const std::vector<ExportFile> spec_only = export_calibration(truth, without_terms, ExportFormat::psins);

  const double ts = 1.0 / q.rate_hz;
  // imuclbt's output is in PSINS's frame p (Ka lower triangular): the ideal increments turned into it.
  const Matrix3 C_p_b = to_psins_frame(truth, spec.extra).C_p_b;
  const auto errors_of = [&](const Clbt& c) {
    Errors e;
    Vector3 wm_previous = imuclbt_sample(c, raw[0], Vector3::Zero(), ts).wm;
    for (std::size_t k = 1; k < raw.size(); ++k) {
      const Compensated out = imuclbt_sample(c, raw[k], wm_previous, ts);
      wm_previous = out.wm;
      if (!compared[k]) continue;
      const Vector3 f_true = C_p_b * ideal[k].dv / ts;
      const Vector3 w_true = C_p_b * ideal[k].dtheta / ts;
      e.accel_ug = std::max(e.accel_ug, (out.fb - f_true).cwiseAbs().maxCoeff() / kMicroG);
      e.gyro_deg_per_h = std::max(e.gyro_deg_per_h, (out.wm / ts - w_true).cwiseAbs().maxCoeff() / kDegPerHour);
      ++e.samples;
    }
    return e;
  };
  const Errors with = errors_of(load_clbt(files.front().content));
  const Errors without = errors_of(load_clbt(spec_only.front().content));
  INFO("compared samples " << with.samples << "; with the real-data terms: " << with.accel_ug << " ug, "
                           << with.gyro_deg_per_h << " deg/h; without: " << without.accel_ug << " ug, "
                           << without.gyro_deg_per_h << " deg/h");
  REQUIRE(with.samples > 2000);
  CHECK(with.accel_ug < kMaxAccelErrorUg);
  CHECK(with.gyro_deg_per_h < kMaxGyroErrorDegPerHour);
  // Without them the lever arms alone leave omega_dot x r = 0.35 rad/s^2 x 1 cm ~ 400 ug.
  CHECK(without.accel_ug > 100.0);
}
