// Turntable sequences (docs/formats.md section 4) and their exact kinematics.
//
// A sequence is a list of steps run one after the other by a turntable at a fixed site:
//   - dwell:  the body stays still for `duration` seconds;
//   - rotate: the body turns by `angle` (signed, right-handed) about the x, y or z axis of either the
//             body frame (axis fixed in b, like an inner gimbal) or the navigation frame (axis fixed in
//             n, like a vertical outer axis), at `rate` (rad/s, > 0). Without `accel` the rate starts
//             and stops instantly; with `accel` (rad/s^2) the rate profile is a trapezoid (or a
//             triangle when the angle is too small to reach `rate`).
//
// Frames (docs/formats.md section 1): n = ENU at the site, Earth-fixed (the table does not move over the Earth),
// so omega_en_n = 0 and omega_in_n = omega_ie_n. The IMU sits at the table centre (the simulator adds
// a table lever arm on top, ImuSpec::table_lever_arm), so
// the specific force is gravity alone: f_ib_b = C_b_n (-g_n) with g_n the plumb-bob gravity of
// earth_terms() at v = 0 (it contains the centrifugal term of the Earth rotation).
//
// Kinematics of one rotation step starting from C_n_b0 with the rotation angle theta(t):
//   body axis u_b:        C_n_b(t) = C_n_b0 exp(theta [u_b x])
//   navigation axis u_n:  C_n_b(t) = exp(theta [u_n x]) C_n_b0 = C_n_b0 exp(theta [u_b x]),
//                         u_b = C_b0_n u_n (the axis is fixed in both frames during a single-axis turn)
//   omega_nb_b(t) = theta_dot(t) u_b,   d/dt omega_nb_b = theta_ddot(t) u_b,
//   omega_ib_b(t) = omega_nb_b(t) + C_b_n(t) omega_ie_n   (Groves 2013 eq. 2.48, omega_en = 0),
//   f_ib_b(t)     = C_b_n(t) (-g_n).
//
// Time: the sample interval is dt = 1 / rate_hz; sample k (k = 1..sample_count()) covers
// ((k - 1) dt, k dt]. Every step lasts a whole number of samples (checked here; the io layer reports
// it with the JSON path). To keep the angles exact, a rotation whose duration is within
// kWholeSampleTolerance samples of a whole number is run in exactly that whole number of samples:
// the cruise rate is adjusted by a relative amount below 1e-12 so that the angle is reached exactly.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

enum class RotationAxis { x, y, z };
enum class RotationFrame { body, navigation };

/// One step of a sequence: a dwell, or a rotation about a coordinate axis.
struct TurntableStep {
  enum class Kind { dwell, rotate };
  Kind kind = Kind::dwell;
  double duration = 0.0;                       // dwell: [s] (> 0)
  RotationAxis axis = RotationAxis::x;         // rotate: coordinate axis of `frame`
  RotationFrame frame = RotationFrame::body;   // rotate: frame in which the axis is fixed
  double angle = 0.0;                          // rotate: signed angle [rad] (!= 0)
  double rate = 0.0;                           // rotate: cruise rate [rad/s] (> 0)
  std::optional<double> accel;                 // rotate: [rad/s^2] (> 0) trapezoid; empty: instant

  static TurntableStep dwell(double duration_s);
  static TurntableStep rotate(RotationAxis axis, RotationFrame frame, double angle_rad, double rate_radps,
                              std::optional<double> accel_radps2 = std::nullopt);
};

/// A turntable program at a site (docs/formats.md section 4), SI units.
struct TurntableSequence {
  Geodetic site;                                 // latitude/longitude [rad], height [m]
  GravityModel gravity;                          // normal gravity unless surveyed
  double rate_hz = 100.0;                        // IMU sample rate [Hz] (> 0)
  Quaternion q_n_b0 = Quaternion::Identity();    // initial attitude (unit quaternion)
  std::vector<TurntableStep> steps;              // at least one
};

/// Durations within this many samples of a whole number are accepted as that whole number
/// (absorbs the round-off of deg -> rad conversions such as 90 deg / 10 deg/s = 9 s).
inline constexpr double kWholeSampleTolerance = 1e-6;

/// The number of samples of a duration, or empty if it is not a whole number of samples.
std::optional<std::size_t> whole_samples(double duration_s, double rate_hz);

/// The duration of a rotation step from its angle, rate and acceleration (before snapping to whole
/// samples): |angle|/rate (instant), |angle|/rate + rate/accel (trapezoid), 2 sqrt(|angle|/accel)
/// (triangle, when |angle| < rate^2/accel). Throws std::invalid_argument on a non-rotation step.
double rotation_duration(const TurntableStep& step);

/// Unit vector of a coordinate axis.
Vector3 axis_vector(RotationAxis axis);

/// One step as run on the time line. Segments are in step order, one per step, and tile
/// [0, duration()] without gaps. Static segments have omega_nb_b = 0; rotating segments turn about
/// the fixed body axis `axis_b` with the profile theta(tau), tau = t - t_start:
///   accel phase   [0, t_accel]:              theta_ddot = +s accel
///   cruise phase  [t_accel, T - t_accel]:    theta_dot  = s peak_rate
///   decel phase   [T - t_accel, T]:          theta_ddot = -s accel        (s = sign(angle))
/// with t_accel = 0 for an instant start/stop. theta and theta_dot are continuous inside a segment;
/// theta_dot jumps at the ends of an instant rotation, theta_ddot jumps at every phase boundary
/// ("kinks": breakpoints() lists them for integrators).
struct TurntableSegment {
  std::size_t step_index = 0;                 // index into TurntableSequence::steps
  bool rotating = false;                      // false: dwell (static)
  double t_start = 0.0;                       // [s] = sample_begin * dt
  double t_end = 0.0;                         // [s] = sample_end * dt
  std::size_t sample_begin = 0;               // samples k in (sample_begin, sample_end] lie inside
  std::size_t sample_end = 0;
  Quaternion q_n_b_start = Quaternion::Identity();  // attitude at t_start
  Quaternion q_n_b_end = Quaternion::Identity();    // attitude at t_end (exactly the rotated one)
  // Rotating segments only:
  RotationFrame frame = RotationFrame::body;  // as in the step
  Vector3 axis_b = Vector3::Zero();           // unit rotation axis in b (fixed during the segment)
  Vector3 axis_n = Vector3::Zero();           // the same axis in n (fixed during the segment)
  double angle = 0.0;                         // signed total angle [rad]
  double peak_rate = 0.0;                     // cruise |theta_dot| [rad/s]
  double accel = 0.0;                         // |theta_ddot| in the ramps [rad/s^2] (0: instant)
  double t_accel = 0.0;                       // duration of each ramp [s] (0: instant)

  double duration() const { return t_end - t_start; }
};

/// The exact kinematics of the body at one instant.
struct TurntableKinematics {
  Quaternion q_n_b = Quaternion::Identity();     // attitude, b -> n
  Matrix3 C_n_b = Matrix3::Identity();           // the same as a DCM
  double theta = 0.0;                            // rotation angle since the segment start [rad]
  Vector3 omega_nb_b = Vector3::Zero();          // body rate relative to n, in b [rad/s]
  Vector3 omega_nb_b_dot = Vector3::Zero();      // its time derivative [rad/s^2]
  Vector3 omega_ib_b = Vector3::Zero();          // inertial body rate, in b (gyro truth) [rad/s]
  Vector3 f_ib_b = Vector3::Zero();              // specific force, in b (accelerometer truth) [m/s^2]
};

/// The time line of a sequence with closed-form kinematics at any instant.
///
/// Typical use (calibrator, observability analysis):
///   TurntableTrajectory trajectory(sequence);            // validates; throws std::invalid_argument
///   for (const TurntableSegment& s : trajectory.segments()) { ... s.rotating, s.t_start ... }
///   TurntableKinematics k = trajectory.at(t);             // any t in [0, duration()]
/// The simulator integrates at_segment() between breakpoints (one-sided at the segment ends).
class TurntableTrajectory {
 public:
  /// Validates the sequence (finite values, rate_hz > 0, |latitude| <= pi/2, a unit initial
  /// quaternion within 1e-6, positive durations/rates/accels, non-zero angles, whole numbers of
  /// samples) and lays out the segments. Throws std::invalid_argument naming the step.
  explicit TurntableTrajectory(const TurntableSequence& sequence);

  const TurntableSequence& sequence() const { return sequence_; }
  const std::vector<TurntableSegment>& segments() const { return segments_; }
  /// Earth terms at the site with v = 0 (omega_ie_n, g_n, radii).
  const EarthTerms& earth() const { return earth_; }

  double rate_hz() const { return sequence_.rate_hz; }
  double sample_interval() const { return 1.0 / sequence_.rate_hz; }
  /// Number of IMU samples of the whole run (= duration() * rate_hz).
  std::size_t sample_count() const { return sample_count_; }
  /// End time of sample k (k dt), computed as k / rate_hz to keep the grid exact.
  double sample_time(std::size_t k) const { return static_cast<double>(k) / sequence_.rate_hz; }
  double duration() const { return sample_time(sample_count_); }

  /// Index of the segment containing t: the segment with t_start <= t < t_end (the last one for
  /// t >= duration(); the first for t <= 0).
  std::size_t segment_index(double t) const;
  /// Index of the segment holding sample k (k in 1..sample_count()), whose interval lies inside it.
  std::size_t segment_of_sample(std::size_t k) const;

  /// Kinematics at time t in [0, duration()] (clamped outside), from the segment containing t.
  TurntableKinematics at(double t) const;
  /// Kinematics of segment `index` at tau = t - t_start, from that segment's formula even at its
  /// ends (tau in [0, duration], not clamped): the one-sided limits at the boundaries.
  TurntableKinematics at_segment(std::size_t index, double tau) const;

  /// Times tau (from the segment start, ascending, strictly inside (0, duration)) where
  /// theta_ddot jumps: the ends of the ramps of a trapezoidal rotation. Empty otherwise.
  std::vector<double> breakpoints(std::size_t index) const;

 private:
  TurntableSequence sequence_;
  EarthTerms earth_;
  std::vector<TurntableSegment> segments_;
  std::size_t sample_count_ = 0;
};

}  // namespace sinscal
