#include "sinscal/interop/export_formats.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sinscal/io/format.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal::interop {

using namespace sinscal::io;  // the readers, writers and number formats these formats are made of

namespace {

using sinscal::units::kPi;
constexpr double kArcsecPerRad = 180.0 * 3600.0 / kPi;
constexpr double kPpmPerUnit = 1e6;
constexpr double kDegPerHourPerRadPerS = 180.0 / kPi * 3600.0;
constexpr double kStandardGravityUg = 9.80665e-6;  // [m/s^2] one ug of standard gravity (sinscal's ug)

// PSINS units (psins base/glvf.m): glv.deg = pi/180, glv.dph = glv.deg/3600, glv.g0 = 9.7803267715,
// glv.ug = 1e-6 glv.g0, glv.ugpg2 = glv.ug/glv.g0^2, glv.dphpg = glv.dph/glv.g0. clbtfile writes eb /
// glv.dph, db / glv.ug, Ka2 / glv.ugpg2, gSens / glv.dphpg, rx*100 (cm) and tGA*1000 (ms), so these
// are PSINS's units, not ours.
constexpr double kPsinsDph = kPi / 180.0 / 3600.0;    // [rad/s]
constexpr double kPsinsG0 = 9.7803267715;             // [m/s^2]
constexpr double kPsinsUg = 1e-6 * kPsinsG0;          // [m/s^2]
constexpr double kPsinsUgpg2 = kPsinsUg / (kPsinsG0 * kPsinsG0);  // [1/(m/s^2)]
constexpr double kPsinsDphpg = kPsinsDph / kPsinsG0;  // [rad/s per m/s^2]

constexpr const char* kKalibrRostopic = "/imu0";

struct FormatName {
  ExportFormat format;
  const char* name;
};
constexpr std::array<FormatName, 7> kFormatNames = {{{ExportFormat::kalibr, "kalibr"},
                                                      {ExportFormat::openvins_kalibr, "openvins-kalibr"},
                                                      {ExportFormat::openvins_rpng, "openvins-rpng"},
                                                      {ExportFormat::imu_tk, "imu_tk"},
                                                      {ExportFormat::psins, "psins"},
                                                      {ExportFormat::json, "json"},
                                                      {ExportFormat::text, "text"}}};

// ---- number and matrix text -----------------------------------------------------------------

std::string yaml_row(const double* values, int count) {
  std::string row = "[";
  for (int i = 0; i < count; ++i) {
    if (i > 0) row += ", ";
    row += yaml_number(values[i]);
  }
  return row + "]";
}

std::string yaml_vector(const Vector3& v) { return yaml_row(v.data(), 3); }

/// A matrix as a block sequence of flow rows, the layout Kalibr and OpenVINS files use.
void yaml_matrix(std::ostringstream& out, const std::string& indent, const Eigen::MatrixXd& M) {
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    std::vector<double> row(static_cast<std::size_t>(M.cols()));
    for (Eigen::Index j = 0; j < M.cols(); ++j) row[static_cast<std::size_t>(j)] = M(i, j);
    out << indent << "- " << yaml_row(row.data(), static_cast<int>(M.cols())) << "\n";
  }
}

Eigen::Matrix4d homogeneous(const Matrix3& C) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = C;
  return T;
}

/// Space-separated numbers of a row, for imu_tk (read with operator>>) and PSINS (MATLAB).
std::string plain_row(const Eigen::RowVector3d& row, const char* separator) {
  std::string text;
  for (int j = 0; j < 3; ++j) {
    if (j > 0) text += separator;
    append_double(text, row(j) + 0.0);  // + 0.0: no "-0"
  }
  return text;
}

// ---- metadata --------------------------------------------------------------------------------

double largest_axis(const JsonView& value) {
  if (value.is_number()) return value.number_in(0.0, 1e300);
  const Vector3 v = value.vector3();
  if (v.minCoeff() < 0.0) value.fail_expected("non-negative noise densities");
  return v.maxCoeff();
}

std::string header_source(const ExportMetadata& metadata) {
  return metadata.source.empty() ? std::string("the calibration") : metadata.source;
}

struct NoiseKey {
  const char* key;
  const char* unit;
  const std::optional<NoiseSetting> ExportMetadata::*member;
};
constexpr std::array<NoiseKey, 4> kNoiseKeys = {{
    {"accelerometer_noise_density", "m/s^2/sqrt(Hz)", &ExportMetadata::accel_noise_density},
    {"accelerometer_random_walk", "m/s^3/sqrt(Hz)", &ExportMetadata::accel_random_walk},
    {"gyroscope_noise_density", "rad/s/sqrt(Hz)", &ExportMetadata::gyro_noise_density},
    {"gyroscope_random_walk", "rad/s^2/sqrt(Hz)", &ExportMetadata::gyro_random_walk}}};

/// Collects what a file leaves out, for its comments and the caller's warnings.
struct Notes {
  std::string format;
  std::vector<std::string>* warnings = nullptr;
  void warn(const std::string& what) const {
    if (warnings) warnings->push_back(format + ": " + what);
  }
};

/// The four noise keys, each with its source in a comment line above it (a comment after a value
/// is not read the same way by every YAML reader). A missing value stays a comment and a warning:
/// the tools reject a file without it.
void noise_lines(std::ostringstream& out, const ExportMetadata& metadata, const std::string& indent, const Notes& notes) {
  for (const NoiseKey& k : kNoiseKeys) {
    const std::optional<NoiseSetting>& setting = metadata.*(k.member);
    if (setting) {
      out << indent << "# " << k.key << " [" << k.unit << "]: " << setting->source << "\n"
          << indent << k.key << ": " << yaml_number(setting->value) << "\n";
    } else {
      out << indent << "# " << k.key << " [" << k.unit << "]: no value (not in " << header_source(metadata)
          << "; give --noise NOISE.json from sinscal noise, or the value); the tool rejects the file without it\n";
      notes.warn(std::string(k.key) + " has no value: the tool rejects the file without it (give --noise NOISE.json "
                                       "from sinscal noise, or the value)");
    }
  }
}

void rate_line(std::ostringstream& out, const ExportMetadata& metadata, const std::string& indent, const Notes& notes) {
  if (metadata.rate_hz) {
    out << indent << "update_rate: " << yaml_number(*metadata.rate_hz) << "\n";
  } else {
    out << indent << "# update_rate: not in " << header_source(metadata) << " (Hz): add it\n";
    notes.warn("update_rate is not in " + header_source(metadata) + ": add it (Hz)");
  }
}

// ---- the real-data terms ---------------------------------------------------------------------

enum class ExtraTerm {
  lever_arm,
  quadratic_scale_factor,
  g_sensitivity,
  time_offset,
  scale_factor_asymmetry,
  rate_scale_factor,
  cubic_scale_factor,
  cross_coupling
};

std::string vector_text(const Vector3& v) { return "[" + plain_row(v.transpose(), ", ") + "]"; }

std::string matrix_text(const Matrix3& M) {
  return "[" + vector_text(M.row(0).transpose()) + ", " + vector_text(M.row(1).transpose()) + ", " +
         vector_text(M.row(2).transpose()) + "]";
}

/// The terms of `extra` that are present (non-zero), in SI, for comments and warnings.
std::vector<std::pair<ExtraTerm, std::string>> present_terms(const ImuExtraErrors& extra) {
  std::vector<std::pair<ExtraTerm, std::string>> terms;
  if (!extra.accel_lever_arm.isZero(0.0)) {
    terms.emplace_back(ExtraTerm::lever_arm, "accelerometer.lever_arm (r_y = " +
                                                 vector_text(extra.accel_lever_arm.col(1)) + " m, r_z = " +
                                                 vector_text(extra.accel_lever_arm.col(2)) + " m, body axes)");
  }
  if (!extra.accel_quadratic_scale_factor.isZero(0.0)) {
    terms.emplace_back(ExtraTerm::quadratic_scale_factor, "accelerometer.quadratic_scale_factor = " +
                                                              vector_text(extra.accel_quadratic_scale_factor) +
                                                              " 1/(m/s^2)");
  }
  if (!extra.gyro_g_sensitivity.isZero(0.0)) {
    terms.emplace_back(ExtraTerm::g_sensitivity,
                       "gyro.g_sensitivity = " + matrix_text(extra.gyro_g_sensitivity) + " rad/s per m/s^2");
  }
  if (extra.time_offset != 0.0) {
    terms.emplace_back(ExtraTerm::time_offset, "time_offset = " + format_double(extra.time_offset) +
                                                   " s (the accelerometers lag the gyros)");
  }
  if (!extra.gyro_scale_factor_asymmetry.isZero(0.0)) {
    terms.emplace_back(ExtraTerm::scale_factor_asymmetry,
                       "gyro.scale_factor_asymmetry = " + vector_text(extra.gyro_scale_factor_asymmetry) + " (-)");
  }
  if (!extra.gyro_rate_scale_factor.isZero(0.0)) {
    terms.emplace_back(ExtraTerm::rate_scale_factor,
                       "gyro.rate_scale_factor = " + vector_text(extra.gyro_rate_scale_factor) + " 1/(rad/s)");
  }
  if (!extra.accel_cubic_scale_factor.isZero(0.0)) {
    terms.emplace_back(ExtraTerm::cubic_scale_factor,
                       "accelerometer.cubic_scale_factor = " + vector_text(extra.accel_cubic_scale_factor) + " 1/(m/s^2)^2");
  }
  if (!extra.accel_cross_coupling.isZero(0.0)) {
    terms.emplace_back(ExtraTerm::cross_coupling,
                       "accelerometer.cross_coupling = " + matrix_text(extra.accel_cross_coupling) + " 1/(m/s^2)");
  }
  return terms;
}

/// Comment lines (with `comment` as the comment mark) and warnings naming the present terms that
/// the format cannot hold.
std::string left_out_terms(const ImuExtraErrors& extra, const std::vector<ExtraTerm>& supported, const char* comment,
                           const Notes& notes) {
  std::string text;
  for (const auto& [term, description] : present_terms(extra)) {
    if (std::find(supported.begin(), supported.end(), term) != supported.end()) continue;
    if (text.empty()) {
      text += std::string(comment) + " Left out, no place in this format (compensate them first with sinscal compensate,\n" +
              comment + " or apply them yourself, docs/conventions.md):\n";
    }
    text += std::string(comment) + "   " + description + "\n";
    notes.warn(description + " is left out: the format has no place for it");
  }
  return text;
}

// ---- the formats -----------------------------------------------------------------------------

/// Kalibr's IMU input file (kalibr_calibrate_imu_camera --imu imu.yaml), flat: what
/// kalibr_common/ConfigReader.py ImuParameters reads (rostopic, update_rate, the noise terms).
std::string kalibr_input_yaml(const ExportMetadata& metadata, const Notes& notes) {
  std::ostringstream out;
  out << "# sinscal export --format kalibr: Kalibr's IMU input file (kalibr_calibrate_imu_camera --imu imu.yaml)\n"
         "# for the IMU of "
      << header_source(metadata)
      << ". Continuous-time noise densities and bias random walks, SI units;\n"
         "# Kalibr estimates the intrinsics itself (results-imu.yaml has sinscal's, in Kalibr's result layout).\n";
  noise_lines(out, metadata, "", notes);
  out << "rostopic: " << kKalibrRostopic << "\n";
  rate_line(out, metadata, "", notes);
  return out.str();
}

/// Kalibr's IMU result layout (the <bag>-imu.yaml kalibr_calibrate_imu_camera writes).
std::string kalibr_result_yaml(const ImuParameters& parameters, const ExportMetadata& metadata, const Notes& notes) {
  const KalibrScaleMisalignment k = to_kalibr(parameters);
  const Matrix3 C_gyro_b = k.C_gyro_i * k.C_i_b;
  // Kalibr's gyro model: w = M C_gyro_b w_b + A C_gyro_b a_b + b (IccSensors.py, addGyroscopeErrorTerms).
  // sinscal's gyros sense w_b + G f_b, so A C_gyro_b = M C_gyro_b G.
  const Matrix3 A = k.M_gyro * C_gyro_b * metadata.extra.gyro_g_sensitivity * C_gyro_b.transpose();
  const bool size_effect = !metadata.extra.accel_lever_arm.isZero(0.0);
  std::ostringstream out;
  out << "# sinscal export --format kalibr: " << header_source(metadata)
      << " in Kalibr's \"" << (size_effect ? "scale-misalignment-size-effect" : "scale-misalignment")
      << "\" IMU model\n"
         "# (Kalibr IccSensors.py IccScaledMisalignedImu"
      << (size_effect ? "SizeEffectImu" : "") << ", result layout), measurement direction, SI units:\n"
         "#   a_meas = M_accel * C_i_b * f_b + b_a                     M lower triangular\n"
         "#   w_meas = M_gyro * C_gyro_i * C_i_b * w_b + A * C_gyro_i * C_i_b * a_b + b_g\n"
         "# (A: g-sensitivity, applied to the specific force in the gyro frame)";
  if (size_effect) {
    out << "; accelerometer j senses the\n# lever-arm force at r_j = C_i_b^T r_j_i (rx_i, ry_i, rz_i: positions in the IMU frame i)";
  }
  out << ".\n# b = the sinscal body frame (turntable fixture); T_i_b holds C_i_b with zero translation.\n"
         "# docs/conventions.md derives the factorisation.\n";
  out << left_out_terms(metadata.extra, {ExtraTerm::lever_arm, ExtraTerm::g_sensitivity}, "#", notes);
  out << "imu0:\n"
         "  T_i_b:\n";
  yaml_matrix(out, "    ", homogeneous(k.C_i_b));
  out << "  accelerometers:\n    M:\n";
  yaml_matrix(out, "      ", k.M_accel);
  if (size_effect) {
    const char* names[3] = {"rx_i", "ry_i", "rz_i"};
    for (int j = 0; j < 3; ++j) {
      out << "    " << names[j] << ": " << yaml_vector(k.C_i_b * metadata.extra.accel_lever_arm.col(j)) << "\n";
    }
  }
  out << "  gyroscopes:\n    A:\n";
  yaml_matrix(out, "      ", A);
  out << "    C_gyro_i:\n";
  yaml_matrix(out, "      ", k.C_gyro_i);
  out << "    M:\n";
  yaml_matrix(out, "      ", k.M_gyro);
  noise_lines(out, metadata, "  ", Notes{notes.format, nullptr});  // warned once, for imu.yaml
  out << "  model: " << (size_effect ? "scale-misalignment-size-effect" : "scale-misalignment") << "\n"
      << "  rostopic: " << kKalibrRostopic << "\n"
      << "  time_offset: 0.0\n";
  rate_line(out, metadata, "  ", Notes{notes.format, nullptr});
  out << "  # sinscal extension, not read by Kalibr (which estimates biases online): b_a [m/s^2], b_g [rad/s]\n"
      << "  sinscal_accelerometer_bias: " << yaml_vector(k.accel_bias) << "\n"
      << "  sinscal_gyroscope_bias: " << yaml_vector(k.gyro_bias) << "\n";
  return out.str();
}

std::string openvins_yaml(const ImuParameters& parameters, const ExportMetadata& metadata, OpenVinsModel model,
                          const Notes& notes) {
  const OpenVinsIntrinsics o = to_openvins(parameters, model);
  // w_I = R_GYROtoIMU Dw (w_m - b_g - Tg a_I) and sinscal's w_b = N_g (w_m - b_g) - G f_b, with
  // C_I_b N_g = R_GYROtoIMU Dw, give Tg = Dw^-1 R_GYROtoIMU^T C_I_b G C_I_b^T = Tw R_IMUtoGYRO C_I_b G C_I_b^T.
  const Matrix3 Tg = o.Tw * o.R_IMUtoGYRO * o.C_I_b * metadata.extra.gyro_g_sensitivity * o.C_I_b.transpose();
  const bool kalibr_model = model == OpenVinsModel::kalibr;
  std::ostringstream out;
  out << "%YAML:1.0\n"
      << "# sinscal export --format " << (kalibr_model ? "openvins-kalibr" : "openvins-rpng") << ": "
      << header_source(metadata) << " as OpenVINS IMU intrinsics (kalibr_imu_chain.yaml),\n"
      << "# model \"" << (kalibr_model ? "kalibr" : "rpng") << "\" (Tw, Ta "
      << (kalibr_model ? "lower" : "upper") << " triangular), compensation direction, SI units:\n"
         "#   a_I = R_ACCtoIMU * Da * (a_m - b_a),  w_I = R_GYROtoIMU * Dw * (w_m - b_g - Tg * a_I)\n"
         "#   Dw = Tw^-1, Da = Ta^-1, R_XtoIMU = R_IMUtoX^T (ov_msckf Propagator / VioManagerOptions);\n"
         "#   Tg = g-sensitivity. The OpenVINS IMU frame I differs from the sinscal body frame b by the rotation\n"
         "# of T_i_b (x_I = C_I_b x_b; OpenVINS does not read T_i_b, Kalibr writes it so): express camera\n"
         "# extrinsics measured against b in I. docs/conventions.md.\n";
  out << left_out_terms(metadata.extra, {ExtraTerm::g_sensitivity}, "#", notes);
  out << "\n"
         "imu0:\n"
         "  T_i_b:\n";
  yaml_matrix(out, "    ", homogeneous(o.C_I_b));
  noise_lines(out, metadata, "  ", notes);
  out << "  rostopic: " << kKalibrRostopic << "\n"
      << "  time_offset: 0.0\n";
  rate_line(out, metadata, "  ", notes);
  out << "  model: \"" << (kalibr_model ? "kalibr" : "rpng") << "\"\n"
      << "  Tw:\n";
  yaml_matrix(out, "    ", o.Tw);
  out << "  R_IMUtoGYRO:\n";
  yaml_matrix(out, "    ", o.R_IMUtoGYRO);
  out << "  Ta:\n";
  yaml_matrix(out, "    ", o.Ta);
  out << "  R_IMUtoACC:\n";
  yaml_matrix(out, "    ", o.R_IMUtoACC);
  out << "  Tg:\n";
  yaml_matrix(out, "    ", Tg);
  out << "  # sinscal extensions, not read by OpenVINS (which estimates biases online): b_a [m/s^2],\n"
         "  # b_g [rad/s] and the rotation from the sinscal body frame to the IMU frame\n"
      << "  sinscal_accelerometer_bias: " << yaml_vector(o.accel_bias) << "\n"
      << "  sinscal_gyroscope_bias: " << yaml_vector(o.gyro_bias) << "\n"
      << "  sinscal_R_BODYtoIMU:\n";
  yaml_matrix(out, "    ", o.C_I_b);
  return out.str();
}

/// imu_tk CalibratedTriad_::save layout: T (3 rows), blank, K (3 rows), blank, B (3 lines), blank.
std::string imu_tk_triad(const ImuTkTriad& triad) {
  std::string text;
  for (int i = 0; i < 3; ++i) text += plain_row(triad.T.row(i), " ") + "\n";
  text += "\n";
  const Matrix3 K = triad.scale.asDiagonal();
  for (int i = 0; i < 3; ++i) text += plain_row(K.row(i), " ") + "\n";
  text += "\n";
  for (int i = 0; i < 3; ++i) {
    append_double(text, triad.bias(i) + 0.0);
    text += "\n";
  }
  return text + "\n";
}

std::string imu_tk_frame(const ImuTkCalibration& calibration, const ExportMetadata& metadata, const Notes& notes) {
  std::string text =
      "# sinscal export --format imu_tk: " + header_source(metadata) +
      "\n"
      "# C_t_b, the rotation from the sinscal body frame b to imu_tk's frame t (the accelerometer-defined\n"
      "# frame of acc.calib, whose T is upper triangular): x_t = C_t_b x_b, x_b = C_t_b^T T K (X - B).\n"
      "# imu_tk does not read this file (acc.calib and gyro.calib hold numbers only: imu_tk reads them with\n"
      "# operator>>, a comment would break them). B is a rate (rad/s, m/s^2) like the samples imu_tk\n"
      "# calibrates; on increments: X' dt = T K (dX - B dt).\n";
  text += left_out_terms(metadata.extra, {}, "#", notes);
  text += "# C_t_b rows:\n";
  for (int i = 0; i < 3; ++i) text += plain_row(calibration.C_t_b.row(i), " ") + "\n";
  return text;
}

std::string psins_matrix(const char* name, const Matrix3& M) {
  std::string text = std::string(name) + " = [\n";
  for (int i = 0; i < 3; ++i) text += "\t" + plain_row(M.row(i), " \t") + "\n";
  return text + "\t];\n";
}

std::string psins_vector(const char* name, const Vector3& v, const char* unit) {
  return std::string(name) + " = [\n\t" + plain_row(v.transpose(), " \t") + "\n\t]; \t% " + unit + "\n";
}

/// PSINS's Ka2 of sinscal's quadratic scale factor: imuclbt removes Ka2_i a_i^2 from the raw
/// rate a before Ka; sinscal's a_i = (1 + k_i) u_i + q_i u_i^2 + b_i gives, to first order in q,
/// u_i = (a_i - b_i - q_i ((a_i - b_i) / (1 + k_i))^2) / (1 + k_i), so Ka2_i = q_i / (1 + k_i)^2
/// (the b_i a_i part, q b a ~ 1e-9 m/s^2 for 50 ug and 30 ug/g^2, is below any accelerometer).
Vector3 psins_ka2(const ImuParameters& parameters, const ImuExtraErrors& extra) {
  const Vector3 one_plus_k = Vector3::Ones() + parameters.accelerometer.scale_factor_error;
  return extra.accel_quadratic_scale_factor.cwiseQuotient(one_plus_k.cwiseProduct(one_plus_k));
}

}  // namespace

PsinsFrameCalibration to_psins_frame(const ImuParameters& parameters, const ImuExtraErrors& extra) {
  // Ka = C_p_b^T L with L lower triangular with a positive diagonal: the QL factorisation.
  const PsinsCalibration body = to_psins(parameters);
  PsinsFrameCalibration frame;
  frame.C_p_b = ql_positive(body.Ka).Q.transpose();
  frame.calibration.Kg = frame.C_p_b * body.Kg;
  frame.calibration.eb = frame.C_p_b * body.eb;
  frame.calibration.Ka = frame.C_p_b * body.Ka;
  frame.calibration.Ka.triangularView<Eigen::StrictlyUpper>().setZero();  // zero to round-off by construction
  frame.calibration.db = frame.C_p_b * body.db;
  frame.extra = extra;
  frame.extra.accel_lever_arm = frame.C_p_b * extra.accel_lever_arm;
  frame.extra.gyro_g_sensitivity = frame.C_p_b * extra.gyro_g_sensitivity;
  return frame;
}

namespace {

std::string psins_text(const ImuParameters& parameters, const ExportMetadata& metadata) {
  const PsinsFrameCalibration frame = to_psins_frame(parameters, metadata.extra);
  const PsinsCalibration& p = frame.calibration;
  const ImuExtraErrors& extra = frame.extra;
  const Vector3 rotation = log_so3(frame.C_p_b) * kArcsecPerRad;
  std::string text =
      "% sinscal export --format psins: " + header_source(metadata) +
      "\n"
      "% PSINS calibration in the clbtfile text layout (load with clbt = clbtfile('NAME.m')), applied by\n"
      "% imuclbt on increments, in PSINS's frame p, which the accelerometer triad defines (Ka lower triangular,\n"
      "% as sysclbt estimates it; no run without a reference attitude determines the rotation to the table):\n"
      "% p = C_p_b b from the sinscal body frame b, C_p_b = exp([rho x]), rho = [" +
      plain_row(rotation.transpose(), " ") + "] arcsec\n"
      "%   vm = vm - Ka2 .* vm.^2 / ts;  wm = Kg*wm - eb*ts - gSens*vm;  vm = Ka*vm - db*ts;\n"
      "%   fb = vm/ts - S(wb, dwb) [rx; ry; rz] - tGA * cross(wb, fb)   (imulvS: lever arms of the x, y, z\n"
      "%   accelerometers in body axes; tGA > 0: the accelerometers lag the gyros).\n"
      "% Units as clbtfile writes them, PSINS's glv with g0 = 9.7803267715 (base/glvf.m): eb deg/h, db ug,\n"
      "% Ka2 ug/g^2, Kap ppm, rx ry rz cm, tGA ms, gSens deg/h/g. clbtfile's .m reader converts none of them\n"
      "% back and does not read gSens: after loading, clbt.eb = clbt.eb*glv.dph; clbt.db = clbt.db*glv.ug;\n"
      "% clbt.Ka2 = clbt.Ka2*glv.ugpg2; clbt.Kap = clbt.Kap*glv.ppm; clbt.rx = clbt.rx/100 (ry, rz alike);\n"
      "% clbt.tGA = clbt.tGA/1000; clbt.gSens = gSens*glv.dphpg. Kap (a scale factor on |vm|) is not\n"
      "% modelled by sinscal and is zero.\n";
  text += psins_matrix("Kg", p.Kg);
  text += psins_vector("eb", p.eb / kPsinsDph, "deg/h");
  text += psins_matrix("Ka", p.Ka);
  text += psins_vector("db", p.db / kPsinsUg, "ug");
  text += psins_vector("Ka2", psins_ka2(parameters, extra) / kPsinsUgpg2, "ug/g^2");
  text += psins_vector("Kap", Vector3::Zero(), "ppm");
  text += psins_vector("rx", extra.accel_lever_arm.col(0) * 100.0, "cm");
  text += psins_vector("ry", extra.accel_lever_arm.col(1) * 100.0, "cm");
  text += psins_vector("rz", extra.accel_lever_arm.col(2) * 100.0, "cm");
  std::string tga;
  append_double(tga, extra.time_offset * 1000.0 + 0.0);
  text += "tGA = [\n\t" + tga + "\n\t]; \t% ms\n";
  text += psins_matrix("gSens", extra.gyro_g_sensitivity / kPsinsDphpg);
  return text;
}

nlohmann::json export_json(const ImuParameters& parameters, const ExportMetadata& metadata) {
  nlohmann::json j;
  j["format"] = "sinscal-export";
  j["format_version"] = 1;
  j["source"] = metadata.source;
  const auto map_json = [](const TriadErrors& e) {
    const CompensationMap map = compensation_map(e);
    return nlohmann::json{{"N", matrix_json(map.N)}, {"bias", vector_json(map.bias)}};
  };
  j["compensation"] = {{"gyro", map_json(parameters.gyro)}, {"accelerometer", map_json(parameters.accelerometer)}};

  const KalibrScaleMisalignment k = to_kalibr(parameters);
  const Matrix3 C_gyro_b = k.C_gyro_i * k.C_i_b;
  const Matrix3 A = k.M_gyro * C_gyro_b * metadata.extra.gyro_g_sensitivity * C_gyro_b.transpose();
  j["kalibr"] = {{"T_i_b", matrix_json(homogeneous(k.C_i_b))},
                 {"accelerometers", {{"M", matrix_json(k.M_accel)},
                                     {"rx_i", vector_json(k.C_i_b * metadata.extra.accel_lever_arm.col(0))},
                                     {"ry_i", vector_json(k.C_i_b * metadata.extra.accel_lever_arm.col(1))},
                                     {"rz_i", vector_json(k.C_i_b * metadata.extra.accel_lever_arm.col(2))}}},
                 {"gyroscopes", {{"M", matrix_json(k.M_gyro)}, {"C_gyro_i", matrix_json(k.C_gyro_i)},
                                 {"A", matrix_json(A)}}},
                 {"accelerometer_bias", vector_json(k.accel_bias)},
                 {"gyroscope_bias", vector_json(k.gyro_bias)}};
  for (const OpenVinsModel model : {OpenVinsModel::kalibr, OpenVinsModel::rpng}) {
    const OpenVinsIntrinsics o = to_openvins(parameters, model);
    j[model == OpenVinsModel::kalibr ? "openvins_kalibr" : "openvins_rpng"] = {
        {"model", model == OpenVinsModel::kalibr ? "kalibr" : "rpng"},
        {"Tw", matrix_json(o.Tw)},
        {"Ta", matrix_json(o.Ta)},
        {"R_IMUtoGYRO", matrix_json(o.R_IMUtoGYRO)},
        {"R_IMUtoACC", matrix_json(o.R_IMUtoACC)},
        {"Tg", matrix_json(o.Tw * o.R_IMUtoGYRO * o.C_I_b * metadata.extra.gyro_g_sensitivity * o.C_I_b.transpose())},
        {"R_BODYtoIMU", matrix_json(o.C_I_b)},
        {"accelerometer_bias", vector_json(o.accel_bias)},
        {"gyroscope_bias", vector_json(o.gyro_bias)}};
  }
  const ImuTkCalibration t = to_imu_tk(parameters);
  const auto tk_triad = [](const ImuTkTriad& triad) {
    return nlohmann::json{{"T", matrix_json(triad.T)},
                          {"K", matrix_json(Matrix3(triad.scale.asDiagonal()))},
                          {"B", vector_json(triad.bias)}};
  };
  j["imu_tk"] = {{"accelerometer", tk_triad(t.accelerometer)}, {"gyro", tk_triad(t.gyro)},
                 {"C_t_b", matrix_json(t.C_t_b)}};
  const PsinsFrameCalibration frame = to_psins_frame(parameters, metadata.extra);
  const PsinsCalibration& p = frame.calibration;
  j["psins"] = {{"C_p_b", matrix_json(frame.C_p_b)},
                {"Kg", matrix_json(p.Kg)}, {"eb_rad_per_s", vector_json(p.eb)},
                {"Ka", matrix_json(p.Ka)}, {"db_mps2", vector_json(p.db)},
                {"Ka2_per_mps2", vector_json(psins_ka2(parameters, metadata.extra))},
                {"rx_m", vector_json(frame.extra.accel_lever_arm.col(0))},
                {"ry_m", vector_json(frame.extra.accel_lever_arm.col(1))},
                {"rz_m", vector_json(frame.extra.accel_lever_arm.col(2))},
                {"tGA_s", metadata.extra.time_offset},
                {"gSens_rad_per_s_per_mps2", matrix_json(frame.extra.gyro_g_sensitivity)}};
  j["real_data_terms"] = imu_extra_to_json(metadata.extra);
  return j;
}

// ---- text ------------------------------------------------------------------------------------

std::string pad_left(const std::string& text, std::size_t width) {
  return text.size() >= width ? " " + text : std::string(width - text.size(), ' ') + text;
}

constexpr std::size_t kNumberWidth = 13;
constexpr int kPpmDecimals = 3;
constexpr int kArcsecDecimals = 3;
constexpr int kBiasDecimals = 5;

void text_matrix_ppm(std::ostringstream& out, const std::string& label, const Matrix3& M) {
  out << "  " << label << " - I [ppm]\n";
  const Matrix3 deviation = (M - Matrix3::Identity()) * kPpmPerUnit;
  for (int i = 0; i < 3; ++i) {
    out << "   ";
    for (int j = 0; j < 3; ++j) out << pad_left(format_fixed(deviation(i, j), kPpmDecimals), kNumberWidth);
    out << "\n";
  }
}

void text_rotation(std::ostringstream& out, const std::string& label, const Matrix3& C) {
  const Vector3 phi = log_so3(C) * kArcsecPerRad;
  out << "  " << label;
  for (int i = 0; i < 3; ++i) out << pad_left(format_fixed(phi(i), kArcsecDecimals), kNumberWidth);
  out << "   |phi| " << format_fixed(phi.norm(), kArcsecDecimals) << "\n";
}

std::string export_text(const ImuParameters& parameters, const ExportMetadata& metadata) {
  std::ostringstream out;
  out << "sinscal export: " << header_source(metadata)
      << " in the conventions of other tools (docs/conventions.md)\n\n";
  const CompensationMap gyro = compensation_map(parameters.gyro);
  const CompensationMap accel = compensation_map(parameters.accelerometer);
  out << "SPEC compensation x_b = N (x_meas - bias), N = (I + dC)(I + K)^-1\n";
  text_matrix_ppm(out, "gyro N", gyro.N);
  out << "  gyro bias [deg/h]  ";
  for (int i = 0; i < 3; ++i) out << pad_left(format_fixed(gyro.bias(i) * kDegPerHourPerRadPerS, kBiasDecimals), kNumberWidth);
  out << "\n";
  text_matrix_ppm(out, "accelerometer N", accel.N);
  out << "  accel bias [ug]    ";
  for (int i = 0; i < 3; ++i) out << pad_left(format_fixed(accel.bias(i) / kStandardGravityUg, kBiasDecimals - 2), kNumberWidth);
  out << "\n\n";

  const KalibrScaleMisalignment k = to_kalibr(parameters);
  const OpenVinsIntrinsics orpng = to_openvins(parameters, OpenVinsModel::rpng);
  const ImuTkCalibration t = to_imu_tk(parameters);
  out << "Frame rotations (rotation vector x, y, z and norm, arcsec)\n";
  text_rotation(out, "Kalibr C_i_b = OpenVINS-kalibr R_BODYtoIMU ", k.C_i_b);
  text_rotation(out, "Kalibr C_gyro_i = OpenVINS-kalibr R_IMUtoGYRO", k.C_gyro_i);
  text_rotation(out, "OpenVINS-rpng R_BODYtoIMU                  ", orpng.C_I_b);
  text_rotation(out, "OpenVINS-rpng R_IMUtoACC                   ", orpng.R_IMUtoACC);
  text_rotation(out, "imu_tk C_t_b                               ", t.C_t_b);
  out << "\nKalibr scale-misalignment (measurement direction; OpenVINS-kalibr Tw, Ta are the same)\n";
  text_matrix_ppm(out, "M_gyro", k.M_gyro);
  text_matrix_ppm(out, "M_accel", k.M_accel);
  out << "\nOpenVINS rpng (Tw, Ta upper triangular, Dw = Tw^-1, Da = Ta^-1)\n";
  text_matrix_ppm(out, "Tw", orpng.Tw);
  text_matrix_ppm(out, "Ta", orpng.Ta);
  out << "\nimu_tk X' = T K (X - B)\n";
  text_matrix_ppm(out, "gyro T", t.gyro.T);
  text_matrix_ppm(out, "gyro K", Matrix3(t.gyro.scale.asDiagonal()));
  text_matrix_ppm(out, "accelerometer T", t.accelerometer.T);
  text_matrix_ppm(out, "accelerometer K", Matrix3(t.accelerometer.scale.asDiagonal()));
  const PsinsCalibration p = to_psins_frame(parameters, metadata.extra).calibration;
  out << "\nPSINS wm = Kg wm - eb ts, vm = Ka vm - db ts (PSINS's frame: Ka lower triangular)\n";
  text_matrix_ppm(out, "Kg", p.Kg);
  text_matrix_ppm(out, "Ka", p.Ka);
  out << "  eb [deg/h]         ";
  for (int i = 0; i < 3; ++i) out << pad_left(format_fixed(p.eb(i) / kPsinsDph, kBiasDecimals), kNumberWidth);
  out << "\n  db [ug, PSINS g0]  ";
  for (int i = 0; i < 3; ++i) out << pad_left(format_fixed(p.db(i) / kPsinsUg, kBiasDecimals - 2), kNumberWidth);
  out << "\n";
  const auto terms = present_terms(metadata.extra);
  out << "\nReal-data terms (SI): " << (terms.empty() ? "none" : "") << "\n";
  for (const auto& term : terms) out << "  " << term.second << "\n";
  return out.str();
}

}  // namespace

std::string yaml_number(double x) {
  if (!std::isfinite(x)) {
    throw std::invalid_argument("yaml_number: non-finite value");
  }
  std::string text = format_double(x);
  const std::size_t exponent = text.find('e');
  if (text.find('.') == std::string::npos) {
    if (exponent == std::string::npos) {
      text += ".0";
    } else {
      text.insert(exponent, ".0");
    }
  }
  return text;
}

ExportMetadata read_export_metadata(const JsonView& root) {
  ExportMetadata metadata;
  metadata.source = root.file();
  const auto setting = [&](double value, const std::string& what) -> std::optional<NoiseSetting> {
    if (!(value > 0.0)) return std::nullopt;
    return NoiseSetting{value, "the filter setting " + what + " of " + root.file() +
                                   " (calibrate's configuration or its default: not a measurement of this IMU), "
                                   "largest axis"};
  };
  if (const std::optional<JsonView> settings = root.find("settings")) {
    if (const std::optional<JsonView> rate = settings->find("imu_rate_hz")) {
      const double rate_hz = rate->number();
      if (rate_hz > 0.0) metadata.rate_hz = rate_hz;
    }
    if (const std::optional<JsonView> noise = settings->find("noise")) {
      if (const auto arw = noise->find("gyro_arw_rad_per_sqrt_s")) {
        metadata.gyro_noise_density = setting(largest_axis(*arw), "settings.noise.gyro_arw_rad_per_sqrt_s");
      }
      if (const auto vrw = noise->find("accel_vrw_mps_per_sqrt_s")) {
        metadata.accel_noise_density = setting(largest_axis(*vrw), "settings.noise.accel_vrw_mps_per_sqrt_s");
      }
    }
    if (const std::optional<JsonView> walk = settings->find("bias_random_walk")) {
      if (const auto g = walk->find("gyro")) {
        metadata.gyro_random_walk = setting(largest_axis(*g), "settings.bias_random_walk.gyro");
      }
      if (const auto a = walk->find("accelerometer")) {
        metadata.accel_random_walk = setting(largest_axis(*a), "settings.bias_random_walk.accelerometer");
      }
    }
  }
  if (!metadata.rate_hz) {
    if (const std::optional<JsonView> simulation = root.find("simulation")) {
      if (const std::optional<JsonView> rate = simulation->find("rate_hz")) {
        const double rate_hz = rate->number();
        if (rate_hz > 0.0) metadata.rate_hz = rate_hz;
      }
    }
  }
  if (const std::optional<JsonView> extra = root.find("real_data_terms")) metadata.extra = read_imu_extra(*extra);
  return metadata;
}

void apply_noise_file(ExportMetadata& metadata, const JsonView& noise_root) {
  std::vector<std::string> not_identified;
  if (const std::optional<JsonView> list = noise_root.find("not_identified")) {
    if (!list->is_array()) list->fail_expected("an array of term names");
    for (std::size_t i = 0; i < list->size(); ++i) not_identified.push_back(list->at(i).string());
  }
  const auto term = [&](const char* sensor, const char* name) -> std::optional<NoiseSetting> {
    const JsonView values = noise_root.at(sensor).at(name);
    const Vector3 v = values.vector3();
    if (!(v.minCoeff() >= 0.0)) values.fail_expected("non-negative values");
    const double largest = v.maxCoeff();
    if (!(largest > 0.0)) return std::nullopt;
    std::string bounded;
    for (int axis = 0; axis < 3; ++axis) {
      const std::string entry = std::string(sensor) + "." + name + "[" + std::to_string(axis) + "]";
      if (std::find(not_identified.begin(), not_identified.end(), entry) != not_identified.end()) {
        bounded += (bounded.empty() ? "" : ", ") + std::to_string(axis);
      }
    }
    const std::string file = noise_root.file();
    if (bounded.empty()) return NoiseSetting{largest, "measured by sinscal noise (" + file + "), largest axis"};
    return NoiseSetting{largest, "upper bound from the Allan curve of sinscal noise (" + file +
                                     "): not identified in the data on axis " + bounded + "; largest axis"};
  };
  if (auto s = term("gyro", "angle_random_walk")) metadata.gyro_noise_density = s;
  if (auto s = term("accelerometer", "velocity_random_walk")) metadata.accel_noise_density = s;
  if (auto s = term("gyro", "rate_random_walk")) metadata.gyro_random_walk = s;
  if (auto s = term("accelerometer", "acceleration_random_walk")) metadata.accel_random_walk = s;
}

std::optional<ExportFormat> export_format_from_name(std::string_view name) {
  if (name == "openvins") return ExportFormat::openvins_kalibr;
  if (name == "imu-tk") return ExportFormat::imu_tk;
  for (const FormatName& f : kFormatNames) {
    if (name == f.name) return f.format;
  }
  return std::nullopt;
}

std::string_view export_format_name(ExportFormat format) {
  for (const FormatName& f : kFormatNames) {
    if (f.format == format) return f.name;
  }
  return "?";
}

std::string export_format_names() {
  std::string names;
  for (const FormatName& f : kFormatNames) {
    if (!names.empty()) names += ", ";
    names += f.name;
  }
  return names;
}

namespace {

std::vector<ExportFile> export_files(const ImuParameters& parameters, const ExportMetadata& metadata,
                                     ExportFormat format, const Notes& notes) {
  switch (format) {
    case ExportFormat::kalibr:
      return {{"imu.yaml", kalibr_input_yaml(metadata, notes)},
              {"results-imu.yaml", kalibr_result_yaml(parameters, metadata, notes)}};
    case ExportFormat::openvins_kalibr:
      return {{"kalibr_imu_chain.yaml", openvins_yaml(parameters, metadata, OpenVinsModel::kalibr, notes)}};
    case ExportFormat::openvins_rpng:
      return {{"kalibr_imu_chain.yaml", openvins_yaml(parameters, metadata, OpenVinsModel::rpng, notes)}};
    case ExportFormat::imu_tk: {
      const ImuTkCalibration calibration = to_imu_tk(parameters);
      return {{"acc.calib", imu_tk_triad(calibration.accelerometer)},
              {"gyro.calib", imu_tk_triad(calibration.gyro)},
              {"body_to_imu_tk.txt", imu_tk_frame(calibration, metadata, notes)}};
    }
    case ExportFormat::psins:
      return {{"clbt.m", psins_text(parameters, metadata)}};
    case ExportFormat::json:
      return {{"export.json", dump_json(export_json(parameters, metadata))}};
    case ExportFormat::text:
      return {{"export.txt", export_text(parameters, metadata)}};
  }
  throw std::invalid_argument("export_calibration: unknown format");
}

/// The text format's table of a campaign model: per parameter its coefficients and repeatability (SI).
std::string thermal_text(const ThermalModelExport& thermal) {
  const nlohmann::json& m = thermal.model;
  std::ostringstream out;
  out << "\nTemperature model (sinscal campaign, docs/campaign.md): p(T) = sum_k c_k (T - "
      << format_double(m.at("reference_temperature_c").get<double>()) << " degC)^k, valid over ["
      << format_double(m.at("temperature_range_c").at(0).get<double>()) << ", "
      << format_double(m.at("temperature_range_c").at(1).get<double>()) << "] degC; the parameters above are its values at "
      << format_double(thermal.evaluated_at_c) << " degC. SI, c_k per degC^k; r: repeatability (1-sigma)\n";
  for (const auto& item : m.at("parameters").items()) {
    out << "  " << item.key() << ":";
    for (const auto& c : item.value().at("coefficients")) out << " " << format_double(c.get<double>());
    out << "  r " << format_double(item.value().at("repeatability").get<double>()) << "\n";
  }
  return out.str();
}

/// The comment of a format without a place for a temperature model (`mark`: its comment mark).
std::string no_thermal_place(const ThermalModelExport& thermal, const char* mark, const Notes& notes) {
  const std::string what = "a temperature model has no place in this format: the parameters are the campaign model's values at " +
                           format_double(thermal.evaluated_at_c) +
                           " degC (--temperature; sinscal compensate --params MODEL.json applies the model at each run's temperature)";
  notes.warn(what);
  return std::string(mark) + " Note: " + what + "\n";
}

}  // namespace

std::vector<ExportFile> export_calibration(const ImuParameters& parameters, const ExportMetadata& metadata,
                                           ExportFormat format, std::vector<std::string>* warnings) {
  const Notes notes{std::string(export_format_name(format)), warnings};
  std::vector<ExportFile> files = export_files(parameters, metadata, format, notes);
  if (!metadata.thermal) return files;
  const ThermalModelExport& thermal = *metadata.thermal;
  switch (format) {
    case ExportFormat::json: {
      nlohmann::json j = export_json(parameters, metadata);
      j["temperature_model"] = thermal.model;
      j["temperature_model_evaluated_at_c"] = thermal.evaluated_at_c;
      files.front().content = dump_json(j);
      break;
    }
    case ExportFormat::text:
      files.front().content += thermal_text(thermal);
      break;
    case ExportFormat::psins:
      files.front().content += no_thermal_place(thermal, "%", notes);
      break;
    case ExportFormat::imu_tk:
      files.back().content += no_thermal_place(thermal, "#", notes);  // body_to_imu_tk.txt: the only file with comments
      break;
    case ExportFormat::kalibr:
    case ExportFormat::openvins_kalibr:
    case ExportFormat::openvins_rpng:
      files.back().content += no_thermal_place(thermal, "#", notes);
      break;
  }
  return files;
}

}  // namespace sinscal::interop
