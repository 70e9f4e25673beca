#include "sinscal/filter/no_reference.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sinscal/mechanization/coarse_alignment.hpp"

namespace sinscal {

namespace {

std::string seconds_text(double t) {
  std::ostringstream text;
  text.precision(10);
  text << t << " s";
  return text.str();
}

/// The frame fixed at the first rest: TRIAD with f_ib_b -> up and the IMU's x axis (y when x is
/// within 6 deg of the vertical) -> north (Shuster & Oh 1981; no_reference.hpp).
Matrix3 level_alignment(const Vector3& f_ib_b) {
  if (!(f_ib_b.norm() > 0.0)) throw std::invalid_argument("the first rest's specific force is zero: no level");
  const Vector3 r1_b = f_ib_b.normalized();
  const Vector3 secondary_b = std::abs(r1_b.x()) < std::cos(6.0 * units::kDeg) ? Vector3::UnitX() : Vector3::UnitY();
  const Vector3 r2_b = r1_b.cross(secondary_b).normalized();
  const Vector3 r1_n = Vector3::UnitZ();
  const Vector3 r2_n = r1_n.cross(Vector3::UnitY());
  Matrix3 B;
  B << r1_b, r2_b, r1_b.cross(r2_b);
  Matrix3 N;
  N << r1_n, r2_n, r1_n.cross(r2_n);
  return N * B.transpose();
}

// The alignment's noise over `span` seconds (Titterton & Weston 2004 sec. 10.2.1; Groves 2013
// eqs. 5.102-5.103).
Vector3 alignment_noise_sigma(const CalibrationConfig& config, const EarthTerms& earth, double span) {
  const double g = earth.g_n.norm();
  const double omega_h = wgs84::kEarthRate * earth.cos_lat;  // horizontal Earth rate [rad/s]
  const double sqrt_T = std::sqrt(span);
  const double level = config.noise.accel_vrw.maxCoeff() / (g * sqrt_T);
  const double heading = std::hypot(config.noise.gyro_arw.maxCoeff() / (omega_h * sqrt_T), level * std::abs(earth.tan_lat));
  return Vector3(level, level, config.self_alignment.heading_fixed_at_first_rest ? level : heading);
}

}  // namespace

NoReferenceAlignment align_without_reference(const CalibrationConfig& config, ImuSource& imu) {
  const RestDetectionConfig& detection = config.rest_detection;
  NoReferenceAlignment alignment;
  const EarthTerms earth = earth_terms(config.gravity, config.site, Vector3::Zero());
  const double g = earth.g_n.norm();
  alignment.detection = detect_rest(imu, g, detection);
  alignment.rest = alignment.detection.intervals;
  if (alignment.rest.empty()) {
    const RestDetection& d = alignment.detection;
    std::ostringstream what;
    what << "no rest interval of at least " << detection.min_rest_duration
         << " s found in the IMU data (rest detection over " << d.window_samples << "-sample windows: | |omega| - "
         << "Omega_ie | <= " << d.gyro_level_threshold << " rad/s, the change of omega <= " << d.gyro_change_threshold
         << " rad/s and of f <= " << d.accel_change_threshold
         << " m/s^2, ends trimmed by " << d.trim << " s): a run without a reference attitude needs dwells";
    throw NoRestInterval(what.str(), d);
  }
  imu.rewind();
  ImuSample sample;
  if (!imu.next(sample)) throw std::invalid_argument("the IMU data hold no samples");
  const double t_first = sample.t;
  const RestInterval& first = alignment.rest.front();
  if (first.t_begin - t_first > detection.window) {
    throw std::invalid_argument("the IMU data do not start at rest (the first rest interval begins at t = " +
                                seconds_text(first.t_begin) + ", the data at t = " + seconds_text(t_first) +
                                "): without a reference attitude the initial attitude comes from a coarse "
                                "alignment over a dwell at the start of the run");
  }
  alignment.alignment_interval = first;
  // Raw sums over the first rest interval.
  double t_prev = t_first;
  while (imu.next(sample) && sample.t <= first.t_end) {
    alignment.dtheta_sum += sample.dtheta;
    alignment.dv_sum += sample.dv;
    alignment.span += sample.t - t_prev;
    t_prev = sample.t;
  }
  imu.rewind();
  if (!(alignment.span > 0.0)) throw std::invalid_argument("the first rest interval holds no IMU interval to align over");

  alignment.noise_sigma_n = alignment_noise_sigma(config, earth, alignment.span);
  const double omega_h = wgs84::kEarthRate * earth.cos_lat;  // horizontal Earth rate [rad/s]

  TriadErrors gyro_start = config.initial.gyro;
  TriadErrors accel_start = config.initial.accel;
  if (config.self_alignment.multi_position_start) {
    const MultiPositionData data = collect_multi_position_data(imu, alignment.rest);
    MultiPositionSettings settings;
    settings.gravity = g;
    settings.earth_rate_up = wgs84::kEarthRate * earth.sin_lat;
    settings.earth_rate_horizontal = omega_h;
    settings.gyro_arw = config.noise.gyro_arw.maxCoeff();
    settings.accel_vrw = config.noise.accel_vrw.maxCoeff();
    settings.gyro_prior = config.prior.gyro;
    settings.accel_prior = config.prior.accel;
    alignment.start_fit = fit_multi_position(data, settings, gyro_start, accel_start);
    gyro_start = alignment.start_fit->gyro;
    accel_start = alignment.start_fit->accel;
  }
  const AlignedAttitude first_pass = align_at(config, alignment, gyro_start, accel_start);
  alignment.q_n_b0 = first_pass.q_n_b;
  // The first pass's attitude prior per axis: J P_param J^T + noise (diagonal parameter prior).
  Eigen::Matrix<double, 2 * TriadParam::size, 1> prior = Eigen::Matrix<double, 2 * TriadParam::size, 1>::Zero();
  for (int k = 0; k < 2; ++k) {
    const TriadSigma& s = k == 0 ? config.prior.gyro : config.prior.accel;
    const int o = k * TriadParam::size;
    prior.segment<3>(o + TriadParam::bias).setConstant(s.bias * s.bias);
    prior.segment<3>(o + TriadParam::scale_factor_error).setConstant(s.scale_factor_error * s.scale_factor_error);
    prior.segment<TriadParam::size - TriadParam::installation>(o + TriadParam::installation)
        .setConstant(s.installation * s.installation);
  }
  const Matrix3 P_att = first_pass.J_att_param * prior.asDiagonal() * first_pass.J_att_param.transpose();
  alignment.attitude_sigma_n = (P_att.diagonal() + first_pass.noise_sigma_n.cwiseAbs2()).cwiseSqrt();
  return alignment;
}

AlignedAttitude align_at(const CalibrationConfig& config, const NoReferenceAlignment& alignment,
                         const TriadErrors& gyro, const TriadErrors& accel) {
  const EarthTerms earth = earth_terms(config.gravity, config.site, Vector3::Zero());
  const auto triad = [&](const TriadErrors& g, const TriadErrors& a) {
    const Vector3 omega_ib_b = compensate_increment(g, alignment.dtheta_sum, alignment.span) / alignment.span;
    const Vector3 f_ib_b = compensate_increment(a, alignment.dv_sum, alignment.span) / alignment.span;
    if (!config.self_alignment.heading_fixed_at_first_rest) return coarse_alignment(f_ib_b, omega_ib_b, earth);
    return level_alignment(f_ib_b);
  };
  AlignedAttitude aligned;
  const Matrix3 C_est = triad(gyro, accel);
  aligned.q_n_b = Quaternion(C_est).normalized();
  if (aligned.q_n_b.w() < 0.0) aligned.q_n_b.coeffs() = -aligned.q_n_b.coeffs();
  aligned.noise_sigma_n = alignment.noise_sigma_n;
  // phi0(dp) with truth = estimate - dp: C_est = (I - [phi0 x]) C_true, phi0 = -log(C_est C_true^T).
  // Central differences; steps well inside the linear range and far above round-off (the TRIAD
  // is smooth: the O(h^2) error is ~1e-12 relative).
  const TriadParamVector p_g = pack(gyro);
  const TriadParamVector p_a = pack(accel);
  for (int k = 0; k < 2 * TriadParam::size; ++k) {
    const int i = k % TriadParam::size;
    const bool is_gyro = k < TriadParam::size;
    double h = 1e-6;  // scale factors, installation [-], [rad]
    if (i < TriadParam::bias + 3) h = is_gyro ? 1e-8 : 1e-5;  // biases: [rad/s] (0.002 deg/h), [m/s^2] (1 ug)
    const auto phi_at = [&](double delta) {
      TriadParamVector g = p_g;
      TriadParamVector a = p_a;
      (is_gyro ? g : a)(i) -= delta;  // truth = estimate - dp
      return Vector3(-log_so3(C_est * triad(unpack(g), unpack(a)).transpose()));
    };
    aligned.J_att_param.col(k) = (phi_at(h) - phi_at(-h)) / (2.0 * h);
  }
  return aligned;
}

AlignedAttitude nominal_alignment(const CalibrationConfig& config, const Matrix3& C_n_b, double span) {
  if (!(span > 0.0)) throw std::invalid_argument("the alignment interval must be longer than zero");
  const EarthTerms earth = earth_terms(config.gravity, config.site, Vector3::Zero());
  NoReferenceAlignment alignment;
  alignment.span = span;
  // At rest: omega_ib = omega_ie, f_ib = -g (Groves 2013 eq. 5.100).
  alignment.dtheta_sum = C_n_b.transpose() * earth.omega_ie_n * span;
  alignment.dv_sum = -C_n_b.transpose() * earth.g_n * span;
  alignment.noise_sigma_n = alignment_noise_sigma(config, earth, span);
  return align_at(config, alignment, config.initial.gyro, config.initial.accel);
}

CalibrationConfig no_reference_filter_config(const CalibrationConfig& config, const NoReferenceAlignment& alignment) {
  CalibrationConfig filter_config = config;
  filter_config.observe = Observation::velocity;
  filter_config.prior.attitude_sigma_n = alignment.attitude_sigma_n;
  return filter_config;
}

bool ImuSourceFrom::next(ImuSample& sample) {
  while (source_.next(sample)) {
    if (sample.t >= t_from_) return true;
  }
  return false;
}

CalibrationResult calibrate_without_reference(const CalibrationConfig& config, ImuSource& imu,
                                              NoReferenceAlignment* alignment,
                                              const std::function<void(const HistoryRecord&)>& on_history) {
  const NoReferenceAlignment aligned = align_without_reference(config, imu);
  if (alignment) *alignment = aligned;
  // The filter starts at the last sample of the alignment interval (the table still at rest there).
  ImuSourceFrom filter_imu(imu, aligned.alignment_interval.t_end);
  filter_imu.rewind();
  ImuSample first;
  if (!filter_imu.next(first)) throw std::invalid_argument("the IMU data end with the alignment interval");
  filter_imu.rewind();
  CalibrationConfig filter_config = no_reference_filter_config(config, aligned);
  if (aligned.start_fit) {
    filter_config.initial.gyro = aligned.start_fit->gyro;
    filter_config.initial.accel = aligned.start_fit->accel;
  }
  // Every pass re-aligns with its starting estimates, so the passes converge like PSINS's
  // iterations; the common misalignment, which the data cannot see, is held at the first pass's
  // value and the covariance turns with the attitude corrections (SelfAlignmentAtRest).
  return calibrate(filter_config, filter_imu, SelfAlignmentAtRest{aligned}, on_history);
}

Vector3 accelerometer_frame_rotation(const Matrix3& dC_accelerometer) {
  return Vector3(-dC_accelerometer(1, 2), dC_accelerometer(0, 2), -dC_accelerometer(0, 1));
}

ImuParamMatrix accelerometer_frame_map() {
  // Column by column: T e_k for each unit parameter vector (the map is linear).
  ImuParamMatrix T = ImuParamMatrix::Zero();
  for (int k = 0; k < 2 * TriadParam::size; ++k) {
    ImuParamVector p = ImuParamVector::Zero();
    p(k) = 1.0;
    ImuParameters params;
    params.gyro = unpack(p.head<TriadParam::size>());
    params.accelerometer = unpack(p.tail<TriadParam::size>());
    const ImuParameters rotated = to_accelerometer_frame(params);
    T.col(k) << pack(rotated.gyro), pack(rotated.accelerometer);
  }
  return T;
}

ImuParameters to_accelerometer_frame(const ImuParameters& parameters) {
  const Matrix3 rho_x = skew(accelerometer_frame_rotation(parameters.accelerometer.installation));
  ImuParameters rotated = parameters;
  rotated.gyro.installation -= rho_x;
  rotated.accelerometer.installation -= rho_x;
  return rotated;
}

ImuParamMatrix parameter_covariance(const CalibrationResult& result) {
  const StateLayout& layout = result.layout;
  Eigen::Matrix<double, 2 * TriadParam::size, Eigen::Dynamic> J =
      Eigen::Matrix<double, 2 * TriadParam::size, Eigen::Dynamic>::Zero(2 * TriadParam::size, layout.size());
  J.block(0, layout.gyro().offset, TriadParam::size, layout.gyro().size) = layout.gyro().J_param_state;
  J.block(TriadParam::size, layout.accelerometer().offset, TriadParam::size, layout.accelerometer().size) =
      layout.accelerometer().J_param_state;
  return J * result.covariance * J.transpose();
}

AccelerometerFrameComparison in_accelerometer_frame(const CalibrationResult& result,
                                                    const std::optional<ImuParameters>& truth) {
  AccelerometerFrameComparison frame;
  frame.estimate = to_accelerometer_frame(result.estimate);
  if (truth) frame.truth = to_accelerometer_frame(*truth);
  const ImuParamMatrix T = accelerometer_frame_map();
  const ImuParamVector sigma = (T * parameter_covariance(result) * T.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
  frame.sigma.gyro = unpack(sigma.head<TriadParam::size>());
  frame.sigma.accelerometer = unpack(sigma.tail<TriadParam::size>());
  for (TriadErrors* t : {&frame.sigma.gyro, &frame.sigma.accelerometer}) t->installation.diagonal().setZero();
  return frame;
}

}  // namespace sinscal
