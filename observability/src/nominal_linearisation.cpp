#include "sinscal/observability/nominal_linearisation.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace sinscal {

namespace {

// Simpson's rule for the rate and the specific force on [tau_a, tau_b] of one segment.
void add_simpson(const TurntableTrajectory& trajectory, std::size_t segment, double tau_a, double tau_b,
                 NominalIncrements& sum) {
  const double h = tau_b - tau_a;
  if (!(h > 0.0)) return;
  const TurntableKinematics a = trajectory.at_segment(segment, tau_a);
  const TurntableKinematics m = trajectory.at_segment(segment, 0.5 * (tau_a + tau_b));
  const TurntableKinematics b = trajectory.at_segment(segment, tau_b);
  sum.dtheta_b += (h / 6.0) * (a.omega_ib_b + 4.0 * m.omega_ib_b + b.omega_ib_b);
  sum.dv_b += (h / 6.0) * (a.f_ib_b + 4.0 * m.f_ib_b + b.f_ib_b);
}

}  // namespace

NominalIncrements nominal_increments(const TurntableTrajectory& trajectory, std::size_t k) {
  const std::size_t index = trajectory.segment_of_sample(k);  // throws std::out_of_range
  const TurntableSegment& segment = trajectory.segments()[index];
  const double tau_begin = trajectory.sample_time(k - 1) - segment.t_start;
  const double tau_end = trajectory.sample_time(k) - segment.t_start;
  NominalIncrements sum;
  double tau = tau_begin;
  if (segment.rotating) {
    for (const double kink : trajectory.breakpoints(index)) {
      if (kink > tau && kink < tau_end) {
        add_simpson(trajectory, index, tau, kink, sum);
        tau = kink;
      }
    }
  }
  add_simpson(trajectory, index, tau, tau_end, sum);
  return sum;
}

ErrorModelPoint nominal_error_model_point(const TurntableTrajectory& trajectory, std::size_t k,
                                          const ImuParameters& nominal) {
  const std::size_t index = trajectory.segment_of_sample(k);
  const TurntableSegment& segment = trajectory.segments()[index];
  const double t_begin = trajectory.sample_time(k - 1);
  const double t_end = trajectory.sample_time(k);
  const NominalIncrements increments = nominal_increments(trajectory, k);
  ErrorModelPoint point;
  point.C_n_b = trajectory.at_segment(index, 0.5 * (t_begin + t_end) - segment.t_start).C_n_b;
  point.earth = trajectory.earth();
  point.f_ib_n = -point.earth.g_n;
  point.v_n = Vector3::Zero();
  point.dt = t_end - t_begin;
  point.dtheta_meas = measure_increment(nominal.gyro, increments.dtheta_b, point.dt);
  point.dv_meas = measure_increment(nominal.accelerometer, increments.dv_b, point.dt);
  return point;
}

ErrorModelPoint static_error_model_point(const TurntableTrajectory& trajectory, std::size_t segment,
                                         const ImuParameters& nominal) {
  const TurntableSegment& s = trajectory.segments().at(segment);
  if (s.rotating) {
    throw std::invalid_argument("static_error_model_point: segment " + std::to_string(segment) + " rotates");
  }
  const TurntableKinematics k = trajectory.at_segment(segment, 0.0);
  ErrorModelPoint point;
  point.C_n_b = k.C_n_b;
  point.earth = trajectory.earth();
  point.f_ib_n = -point.earth.g_n;
  point.v_n = Vector3::Zero();
  point.dt = trajectory.sample_interval();
  point.dtheta_meas = measure_increment(nominal.gyro, k.omega_ib_b * point.dt, point.dt);
  point.dv_meas = measure_increment(nominal.accelerometer, k.f_ib_b * point.dt, point.dt);
  return point;
}

SampleWindow nominal_sample_window(const ErrorModelPoint& prev, const ErrorModelPoint& point,
                                   const ErrorModelPoint* next) {
  SampleWindow window;
  window.dtheta = point.dtheta_meas;
  window.dv = point.dv_meas;
  window.dt = point.dt;
  window.dtheta_prev = prev.dtheta_meas;
  window.dv_prev = prev.dv_meas;
  window.dtheta_next = next != nullptr ? next->dtheta_meas : point.dtheta_meas;
  window.dv_next = next != nullptr ? next->dv_meas : point.dv_meas;
  window.span = next != nullptr ? point.dt + next->dt : point.dt;
  return window;
}

}  // namespace sinscal
