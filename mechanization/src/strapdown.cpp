#include "sinscal/mechanization/strapdown.hpp"

#include <cmath>
#include <stdexcept>

#include "sinscal/mechanization/units.hpp"

namespace sinscal {

namespace {

// Below this theta^2 (|phi| < 0.1 rad) the quaternion of a rotation vector uses the series to
// theta^8; the first omitted term is below (theta/2)^10 / 10! < 3e-20.
constexpr double kSeriesThetaSquared = 1e-2;
constexpr double kOneTwelfth = 1.0 / 12.0;
constexpr double kOneSixth = 1.0 / 6.0;

/// q = [cos(t/2), sin(t/2)/t phi] (Savage 1998 eq. 3.2.2.1-8) without trigonometry for the small
/// rotations of one sample interval; quat_exp() otherwise.
Quaternion rotation_quaternion(const Vector3& phi) {
  const double t2 = phi.squaredNorm();
  if (t2 >= kSeriesThetaSquared) {
    return quat_exp(phi);
  }
  // cos(t/2) = 1 - t^2/8 + t^4/384 - t^6/46080 + t^8/10321920 (Horner, reciprocals: no division)
  constexpr double c1 = 1.0 / 8.0, c2 = 1.0 / 48.0, c3 = 1.0 / 120.0, c4 = 1.0 / 224.0;
  const double c = 1.0 - t2 * c1 * (1.0 - t2 * c2 * (1.0 - t2 * c3 * (1.0 - t2 * c4)));
  // sin(t/2)/t = (1 - t^2/24 + t^4/1920 - t^6/322560 + t^8/92897280) / 2
  constexpr double s1 = 1.0 / 24.0, s2 = 1.0 / 80.0, s3 = 1.0 / 168.0, s4 = 1.0 / 288.0;
  const double s = 0.5 * (1.0 - t2 * s1 * (1.0 - t2 * s2 * (1.0 - t2 * s3 * (1.0 - t2 * s4))));
  return Quaternion(c, s * phi.x(), s * phi.y(), s * phi.z());
}

/// sum += increment with Kahan's compensated summation (Higham 2002, "Accuracy and Stability of
/// Numerical Algorithms", sect. 4.3): the latitude (~1 rad, ulp 1.1e-16) receives increments of
/// v dt / R ~ 1.6e-15 rad per step for 1 um/s, which plain addition would round systematically.
void compensated_add(double& sum, double& carry, double increment) {
  const double corrected = increment - carry;
  const double total = sum + corrected;
  carry = (total - sum) - corrected;
  sum = total;
}

/// First-order renormalisation q (3 - |q|^2) / 2: exact to O((|q|^2 - 1)^2), no square root.
void renormalize(Quaternion& q) { q.coeffs() *= 0.5 * (3.0 - q.squaredNorm()); }

}  // namespace

Strapdown::Strapdown(const StrapdownConfig& config, const NavState& initial) : config_(config) {
  set_state(initial);
}

void Strapdown::set_state(const NavState& s) {
  if (!s.q_n_b.coeffs().allFinite() || !s.v_n.allFinite() || !std::isfinite(s.position.latitude) ||
      !std::isfinite(s.position.longitude) || !std::isfinite(s.position.height)) {
    throw std::invalid_argument("Strapdown: the navigation state must be finite");
  }
  if (std::abs(s.position.latitude) >= 0.5 * units::kPi) {
    throw std::invalid_argument("Strapdown: latitude must be inside (-90, 90) deg");
  }
  state_ = s;
  state_.q_n_b.normalize();
  initial_position_ = s.position;
  apply_vertical_constraint();
  dtheta_prev_.setZero();
  dv_prev_.setZero();
  a_n_prev_.setZero();
  latitude_carry_ = 0.0;
  longitude_carry_ = 0.0;
  f_ib_n_.setZero();
  latitude_sin_cos_.reset();  // a run from this state does not depend on the states before
  earth_ = earth_terms(config_.gravity, state_.position, state_.v_n);
}

void Strapdown::apply_vertical_constraint() {
  if (config_.position_mode == PositionMode::integrate &&
      config_.vertical == VerticalChannel::fixed_height) {
    state_.v_n.z() = 0.0;
  }
}

void Strapdown::step(const Vector3& dtheta_b, const Vector3& dv_b, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("Strapdown::step: dt must be positive and finite");
  }
  const bool integrate_position = config_.position_mode == PositionMode::integrate;
  const bool free_height = integrate_position && config_.vertical == VerticalChannel::free;
  const double half_dt = 0.5 * dt;
  const double inv_dt = 1.0 / dt;

  // Earth terms once per step at mid-interval: velocity and position extrapolated with the previous
  // step's acceleration (PSINS insupdate: vn01 = vn + an nts/2, pos01 = pos + Mpv vn01 nts/2). The
  // previous step's radii serve for the half-step extrapolation (they change by ~1e-9 per step).
  const Vector3 v_mid = state_.v_n + a_n_prev_ * half_dt;
  Geodetic position_mid = state_.position;
  if (integrate_position) {
    // Only latitude and height enter the Earth terms; longitude is not extrapolated.
    position_mid.latitude += v_mid.y() / earth_.R_M_h * half_dt;
    if (free_height) {
      position_mid.height += v_mid.z() * half_dt;
    }
  }
  // sin/cos of the latitude by angle addition from an anchor (LatitudeSineCosine): the latitude moves
  // by ~1e-10 rad a step, and a sincos costs a third of earth_terms().
  double sin_lat = 0.0;
  double cos_lat = 1.0;
  latitude_sin_cos_.at(position_mid.latitude, sin_lat, cos_lat);
  earth_ = earth_terms(config_.gravity, position_mid, v_mid, sin_lat, cos_lat);

  // Body-frame increments: rotation vector with coning compensation, velocity increment with the
  // rotation term and sculling compensation (one-plus-previous-sample, see the header).
  Vector3 phi_b = dtheta_b;
  Vector3 dv_body = dv_b + 0.5 * dtheta_b.cross(dv_b);
  if (config_.coning_sculling) {
    phi_b += kOneTwelfth * dtheta_prev_.cross(dtheta_b);
    dv_body += kOneTwelfth * (dtheta_prev_.cross(dv_b) + dv_prev_.cross(dtheta_b));
    // Third-order rotation term: the body attitude inside the interval to second order,
    // C(tau) = C(t_prev) (I + [alpha x] + [alpha x]^2 / 2), adds (1/2) int alpha x (alpha x a) dtau
    // = (1/6) dtheta x (dtheta x dv) for a constant rate. Without it a turn at a constant rate
    // under gravity leaves a velocity error of (1/6) (omega dt)^2 |f| per step (4.5e-5 m/s per
    // 90 deg turn at 10 deg/s, 100 Hz), which a calibration reads as a 0.1 ppm scale error.
    dv_body += kOneSixth * dtheta_b.cross(dtheta_b.cross(dv_b));
  }
  dtheta_prev_ = dtheta_b;
  dv_prev_ = dv_b;

  // Specific-force increment in n(t_prev), then the rotation of n over the interval
  // (I - [zeta x]/2): Savage 1998 sect. 7.2.2, PSINS rotv(-wnin nts/2, fn).
  const Vector3 zeta_n = earth_.omega_in_n * dt;
  const Vector3 dv_sf_prev_n = state_.q_n_b * dv_body;
  const Vector3 dv_sf_n = dv_sf_prev_n - 0.5 * zeta_n.cross(dv_sf_prev_n);
  f_ib_n_ = dv_sf_n * inv_dt;

  // Velocity: gravity and Coriolis at mid-interval (Groves 2013 eq. 5.54, ENU axes).
  const Vector3 coriolis_n = (2.0 * earth_.omega_ie_n + earth_.omega_en_n).cross(v_mid);
  Vector3 v_new = state_.v_n + dv_sf_n + (earth_.g_n - coriolis_n) * dt;
  if (integrate_position && !free_height) {
    v_new.z() = 0.0;
  }

  // Position from the mean velocity of the interval (Groves 2013 eq. 5.56), mid-interval radii.
  if (integrate_position) {
    const Vector3 v_mean = 0.5 * (state_.v_n + v_new);
    compensated_add(state_.position.latitude, latitude_carry_, v_mean.y() * dt / earth_.R_M_h);
    compensated_add(state_.position.longitude, longitude_carry_, v_mean.x() * dt / (earth_.R_N_h * earth_.cos_lat));
    if (free_height) {
      state_.position.height += v_mean.z() * dt;
    }
  }
  a_n_prev_ = (v_new - state_.v_n) * inv_dt;
  state_.v_n = v_new;

  // Attitude: q_n(t)_b(t) = exp(-zeta_n) q_n(t_prev)_b(t_prev) exp(phi_b) (Savage 1998 sect. 7.1).
  state_.q_n_b = rotation_quaternion(-zeta_n) * state_.q_n_b * rotation_quaternion(phi_b);
  renormalize(state_.q_n_b);
}

void Strapdown::correct(const Vector3& phi, const Vector3& dv_n) {
  // C_est = (I - [phi x]) C_true  =>  C_true = exp([phi x]) C_est (to first order, exactly for the
  // rotation exp(-[phi x]) of which I - [phi x] is the linearisation).
  state_.q_n_b = quat_exp(phi) * state_.q_n_b;
  state_.q_n_b.normalize();
  state_.v_n -= dv_n;
  apply_vertical_constraint();
}

}  // namespace sinscal
