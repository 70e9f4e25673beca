#include "sinscal/mechanization/turntable.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sinscal/mechanization/units.hpp"

namespace sinscal {

namespace {

// Tolerance on |q| of the initial attitude: quaternions typed with 7-8 significant digits pass.
constexpr double kUnitQuaternionTolerance = 1e-6;
constexpr double kHalfPi = 0.5 * units::kPi;

std::string step_name(std::size_t index, const TurntableStep& step) {
  return "step " + std::to_string(index) + (step.kind == TurntableStep::Kind::dwell ? " (dwell)" : " (rotate)");
}

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("turntable sequence: " + what); }

std::string number(double x) {
  std::ostringstream out;
  out.precision(12);
  out << x;
  return out.str();
}

struct Profile {
  double theta = 0.0;
  double theta_dot = 0.0;
  double theta_ddot = 0.0;
};

// The rotation angle profile of a rotating segment at tau since its start (see turntable.hpp).
Profile profile(const TurntableSegment& s, double tau) {
  const double sign = s.angle < 0.0 ? -1.0 : 1.0;
  const double T = s.duration();
  Profile p;
  if (s.t_accel <= 0.0) {
    // Instant start/stop: theta = angle tau / T reaches the angle exactly at tau = T.
    p.theta = s.angle * (tau / T);
    p.theta_dot = sign * s.peak_rate;
    return p;
  }
  if (tau <= s.t_accel) {
    p.theta = sign * 0.5 * s.accel * tau * tau;
    p.theta_dot = sign * s.accel * tau;
    p.theta_ddot = sign * s.accel;
  } else if (tau < T - s.t_accel) {
    p.theta = sign * (0.5 * s.accel * s.t_accel * s.t_accel + s.peak_rate * (tau - s.t_accel));
    p.theta_dot = sign * s.peak_rate;
  } else {
    const double to_go = T - tau;
    p.theta = s.angle - sign * 0.5 * s.accel * to_go * to_go;
    p.theta_dot = sign * s.accel * to_go;
    p.theta_ddot = -sign * s.accel;
  }
  return p;
}

}  // namespace

TurntableStep TurntableStep::dwell(double duration_s) {
  TurntableStep step;
  step.kind = Kind::dwell;
  step.duration = duration_s;
  return step;
}

TurntableStep TurntableStep::rotate(RotationAxis axis, RotationFrame frame, double angle_rad, double rate_radps,
                                    std::optional<double> accel_radps2) {
  TurntableStep step;
  step.kind = Kind::rotate;
  step.axis = axis;
  step.frame = frame;
  step.angle = angle_rad;
  step.rate = rate_radps;
  step.accel = accel_radps2;
  return step;
}

std::optional<std::size_t> whole_samples(double duration_s, double rate_hz) {
  const double samples = duration_s * rate_hz;
  if (!std::isfinite(samples) || samples < 0.5 || samples > 9.0e15) {
    return std::nullopt;
  }
  const double rounded = std::round(samples);
  if (std::abs(samples - rounded) > kWholeSampleTolerance) {
    return std::nullopt;
  }
  return static_cast<std::size_t>(rounded);
}

double rotation_duration(const TurntableStep& step) {
  if (step.kind != TurntableStep::Kind::rotate) {
    throw std::invalid_argument("rotation_duration: not a rotation step");
  }
  const double angle = std::abs(step.angle);
  if (!step.accel) {
    return angle / step.rate;
  }
  const double a = *step.accel;
  if (angle < step.rate * step.rate / a) {
    return 2.0 * std::sqrt(angle / a);  // triangle: the peak rate sqrt(angle a) stays below `rate`
  }
  return angle / step.rate + step.rate / a;
}

Vector3 axis_vector(RotationAxis axis) {
  switch (axis) {
    case RotationAxis::x:
      return Vector3::UnitX();
    case RotationAxis::y:
      return Vector3::UnitY();
    case RotationAxis::z:
      return Vector3::UnitZ();
  }
  return Vector3::UnitX();
}

namespace {

// The checks of the whole sequence: rate, site, gravity, initial attitude, at least one step.
void check_sequence(const TurntableSequence& q) {
  if (!std::isfinite(q.rate_hz) || q.rate_hz <= 0.0) {
    fail("rate_hz must be a positive finite number, got " + number(q.rate_hz));
  }
  if (!std::isfinite(q.site.latitude) || std::abs(q.site.latitude) > kHalfPi) {
    fail("site latitude must be within [-90, 90] deg, got " + number(q.site.latitude) + " rad");
  }
  if (!std::isfinite(q.site.longitude) || !std::isfinite(q.site.height)) {
    fail("site longitude and height must be finite");
  }
  if (q.gravity.surveyed_gravity && (!std::isfinite(*q.gravity.surveyed_gravity) || *q.gravity.surveyed_gravity <= 0.0)) {
    fail("surveyed gravity must be a positive finite number");
  }
  const double q_norm = q.q_n_b0.norm();
  if (!std::isfinite(q_norm) || std::abs(q_norm - 1.0) > kUnitQuaternionTolerance) {
    fail("initial attitude must be a unit quaternion, got norm " + number(q_norm));
  }
  if (q.steps.empty()) {
    fail("at least one step is required");
  }
}

// The nominal duration of step i, after the checks of its fields [s].
double checked_step_duration(std::size_t i, const TurntableStep& step) {
  if (step.kind == TurntableStep::Kind::dwell) {
    if (!std::isfinite(step.duration) || step.duration <= 0.0) {
      fail(step_name(i, step) + ": duration must be positive and finite, got " + number(step.duration) + " s");
    }
    return step.duration;
  }
  if (!std::isfinite(step.angle) || step.angle == 0.0) {
    fail(step_name(i, step) + ": angle must be non-zero and finite, got " + number(step.angle) + " rad");
  }
  if (!std::isfinite(step.rate) || step.rate <= 0.0) {
    fail(step_name(i, step) + ": rate must be positive and finite, got " + number(step.rate) + " rad/s");
  }
  if (step.accel && (!std::isfinite(*step.accel) || *step.accel <= 0.0)) {
    fail(step_name(i, step) + ": accel must be positive and finite, got " + number(*step.accel) + " rad/s^2");
  }
  return rotation_duration(step);
}

// The rate profile of a rotating segment run in exactly its whole number of samples (see the
// header): peak_rate, and with a ramp accel and t_accel, from the step's angle and accel.
void fit_rotation_profile(const TurntableStep& step, TurntableSegment& s) {
  const double T = s.duration();
  const double angle = std::abs(step.angle);
  if (!step.accel) {
    s.peak_rate = angle / T;
    return;
  }
  const double a = *step.accel;
  const bool triangle = angle < step.rate * step.rate / a;
  const double discriminant = T * T - 4.0 * angle / a;
  if (triangle || discriminant <= 0.0) {
    s.accel = 4.0 * angle / (T * T);
    s.t_accel = 0.5 * T;
    s.peak_rate = s.accel * s.t_accel;
  } else {
    // angle = w (T - w / a): the smaller root, in the cancellation-free form.
    s.accel = a;
    s.peak_rate = 2.0 * angle / (T + std::sqrt(discriminant));
    s.t_accel = s.peak_rate / a;
  }
}

}  // namespace

TurntableTrajectory::TurntableTrajectory(const TurntableSequence& sequence) : sequence_(sequence) {
  const TurntableSequence& q = sequence_;
  check_sequence(q);
  sequence_.q_n_b0.normalize();
  earth_ = earth_terms(q.gravity, q.site, Vector3::Zero());

  Quaternion q_n_b = sequence_.q_n_b0;
  std::size_t sample = 0;
  segments_.reserve(q.steps.size());
  for (std::size_t i = 0; i < q.steps.size(); ++i) {
    const TurntableStep& step = q.steps[i];
    TurntableSegment s;
    s.step_index = i;
    s.q_n_b_start = q_n_b;
    const double nominal = checked_step_duration(i, step);
    const std::optional<std::size_t> n = whole_samples(nominal, q.rate_hz);
    if (!n) {
      fail(step_name(i, step) + ": duration " + number(nominal) + " s is not a whole number of samples at " +
           number(q.rate_hz) + " Hz (" + number(nominal * q.rate_hz) + " samples)");
    }
    s.sample_begin = sample;
    s.sample_end = sample + *n;
    sample = s.sample_end;
    s.t_start = static_cast<double>(s.sample_begin) / q.rate_hz;
    s.t_end = static_cast<double>(s.sample_end) / q.rate_hz;
    if (step.kind == TurntableStep::Kind::rotate) {
      s.rotating = true;
      s.frame = step.frame;
      s.angle = step.angle;
      const Matrix3 C_n_b = q_n_b.toRotationMatrix();
      if (step.frame == RotationFrame::body) {
        s.axis_b = axis_vector(step.axis);
        s.axis_n = C_n_b * s.axis_b;
      } else {
        s.axis_n = axis_vector(step.axis);
        s.axis_b = (C_n_b.transpose() * s.axis_n).normalized();
      }
      fit_rotation_profile(step, s);
      q_n_b = (q_n_b * quat_exp(s.axis_b * step.angle)).normalized();
    }
    s.q_n_b_end = q_n_b;
    segments_.push_back(s);
  }
  sample_count_ = sample;
}

std::size_t TurntableTrajectory::segment_index(double t) const {
  // First segment whose end is after t.
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                                   [](double time, const TurntableSegment& s) { return time < s.t_end; });
  if (it == segments_.end()) {
    return segments_.size() - 1;
  }
  return static_cast<std::size_t>(it - segments_.begin());
}

std::size_t TurntableTrajectory::segment_of_sample(std::size_t k) const {
  if (k == 0 || k > sample_count_) {
    throw std::out_of_range("TurntableTrajectory::segment_of_sample: sample " + std::to_string(k) +
                            " outside 1.." + std::to_string(sample_count_));
  }
  const auto it = std::lower_bound(segments_.begin(), segments_.end(), k,
                                   [](const TurntableSegment& s, std::size_t sample) { return s.sample_end < sample; });
  return static_cast<std::size_t>(it - segments_.begin());
}

TurntableKinematics TurntableTrajectory::at(double t) const {
  const double clamped = std::clamp(t, 0.0, duration());
  const std::size_t index = segment_index(clamped);
  return at_segment(index, clamped - segments_[index].t_start);
}

TurntableKinematics TurntableTrajectory::at_segment(std::size_t index, double tau) const {
  const TurntableSegment& s = segments_.at(index);
  TurntableKinematics k;
  if (s.rotating) {
    const Profile p = profile(s, tau);
    k.theta = p.theta;
    k.q_n_b = s.q_n_b_start * quat_exp(s.axis_b * p.theta);
    k.omega_nb_b = s.axis_b * p.theta_dot;
    k.omega_nb_b_dot = s.axis_b * p.theta_ddot;
  } else {
    k.q_n_b = s.q_n_b_start;
  }
  k.C_n_b = k.q_n_b.toRotationMatrix();
  const Matrix3 C_b_n = k.C_n_b.transpose();
  k.omega_ib_b = k.omega_nb_b + C_b_n * earth_.omega_ie_n;
  k.f_ib_b = -(C_b_n * earth_.g_n);
  return k;
}

std::vector<double> TurntableTrajectory::breakpoints(std::size_t index) const {
  const TurntableSegment& s = segments_.at(index);
  std::vector<double> taus;
  if (s.rotating && s.t_accel > 0.0) {
    const double T = s.duration();
    if (s.t_accel < T) {
      taus.push_back(s.t_accel);
    }
    const double decel_start = T - s.t_accel;
    if (decel_start > s.t_accel && decel_start < T) {
      taus.push_back(decel_start);
    }
  }
  return taus;
}

}  // namespace sinscal
