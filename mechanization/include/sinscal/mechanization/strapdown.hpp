// Strapdown inertial navigation in the local-level frame n = ENU from compensated increments.
//
// One step integrates the increments (dtheta_b, dv_b) of one sample interval (t_prev, t]:
//
//   attitude   q_n_b(t) = q_n(t)_n(t_prev) * q_n_b(t_prev) * q_b(t_prev)_b(t)
//              q_b(t_prev)_b(t) = exp(phi_b),  phi_b = dtheta + (1/12) dtheta_prev x dtheta
//                  (one-plus-previous-sample coning compensation: Ignagni 1996; Savage 1998
//                   sect. 7.1.1; PSINS "cnscl"; same order and, per unit time, the same error
//                   coefficient as the two-sample form (2/3) dtheta_1 x dtheta_2 of Groves 2013
//                   eq. 5.97 at the same sample rate: residual coning drift Omega a b lambda^4 / 60,
//                   lambda = Omega dt, against Omega a b lambda^2 / 12 uncompensated)
//              q_n(t)_n(t_prev) = exp(-zeta_n),  zeta_n = omega_in_n dt   (Savage 1998 sect. 7.1.2)
//   velocity   dv_sf_n = (I - [zeta_n x]/2) C_n_b(t_prev) (dv + dv_rot + dv_scul)
//              dv_rot  = (1/2) dtheta x dv              (Savage 1998 sect. 7.2.2; Groves 2013 eq. 5.98)
//              dv_scul = (1/12) (dtheta_prev x dv + dv_prev x dtheta)  (Ignagni 1998, coning/sculling
//                                                                        duality; PSINS "cnscl")
//              v_n(t)  = v_n(t_prev) + dv_sf_n + (g_n - (2 omega_ie_n + omega_en_n) x v_n) dt
//                                                                         (Groves 2013 eq. 5.54 in ENU)
//   position   latitude  += v_N / (R_M + h) dt,  longitude += v_E / ((R_N + h) cos L) dt,
//              height    += v_U dt                       (Groves 2013 eq. 5.56, trapezoidal in v)
//              latitude and longitude with compensated (Kahan) summation, so that the tiny increments
//              of static navigation are not lost to rounding.
//
// The Earth terms of a step (radii, omega_ie_n, omega_en_n, g_n) are computed once per step by
// sinscal::earth_terms at the mid-interval position and velocity, extrapolated from the previous step
// (PSINS "insupdate" does the same), and kept for the error model (earth()); the sine and cosine of the
// latitude come by angle addition from an anchor latitude (LatitudeSineCosine, within 2^-53 of the
// exact values; at a fixed position they are std::sin and std::cos).
//
// Vertical channel: the free-inertial vertical channel is unstable (time constant sqrt(R / 2g) ~ 9.5 min,
// Titterton & Weston 2004 sect. 3.7); static navigation therefore holds the height (fixed_height: h
// constant, v_up forced to 0). PositionMode::fixed holds the whole position at its initial value (the
// IMU on a turntable at a surveyed site) while the velocity, vertical included, is fully integrated.
//
// Attitude is kept as a unit quaternion, renormalised every step to first order,
// q <- q (3 - |q|^2) / 2, which is exact to O((|q|^2 - 1)^2) ~ 1e-32 per step.
#pragma once

#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

/// The navigation solution.
struct NavState {
  Quaternion q_n_b = Quaternion::Identity();  // attitude, body to n = ENU (Hamilton)
  Vector3 v_n = Vector3::Zero();              // velocity over the Earth in n [m/s]
  Geodetic position;                          // latitude, longitude [rad], height [m]
};

/// fixed: position held at its initial value (IMU on a turntable at the site); velocity still fully
/// integrated, vertical included, with Coriolis and gravity.
enum class PositionMode { integrate, fixed };

/// Only for PositionMode::integrate: fixed_height holds h and forces v_up = 0 (static navigation).
enum class VerticalChannel { free, fixed_height };

struct StrapdownConfig {
  GravityModel gravity;                                // normal gravity or a surveyed value
  PositionMode position_mode = PositionMode::integrate;
  VerticalChannel vertical = VerticalChannel::fixed_height;
  bool coning_sculling = true;                         // false: no coning / sculling terms
};

class Strapdown {
 public:
  Strapdown(const StrapdownConfig& config, const NavState& initial);

  /// Integrates the compensated increments of (t_prev, t] in body axes: dtheta_b [rad], dv_b [m/s],
  /// dt = t - t_prev [s] (> 0).
  void step(const Vector3& dtheta_b, const Vector3& dv_b, double dt);

  const NavState& state() const { return state_; }
  /// The Earth terms used by the last step (before the first step: at the initial state).
  const EarthTerms& earth() const { return earth_; }
  /// Mean specific force over the last step in n [m/s^2] (for the error model: f_n x phi).
  const Vector3& f_ib_n() const { return f_ib_n_; }
  const StrapdownConfig& config() const { return config_; }

  /// Filter feedback with the error convention C_n_b_est = (I - [phi x]) C_n_b_true and
  /// v_est = v_true + dv_n: C_n_b <- exp([phi x]) C_n_b, v_n <- v_n - dv_n.
  void correct(const Vector3& phi, const Vector3& dv_n);

  /// Replaces the solution; also clears the coning/sculling history and the extrapolation state.
  void set_state(const NavState& s);

 private:
  void apply_vertical_constraint();

  StrapdownConfig config_;
  NavState state_;
  Geodetic initial_position_;
  EarthTerms earth_;
  LatitudeSineCosine latitude_sin_cos_;  // sin/cos of the mid-interval latitude
  Vector3 f_ib_n_ = Vector3::Zero();
  Vector3 dtheta_prev_ = Vector3::Zero();  // increments of the previous step (coning/sculling) [rad]
  Vector3 dv_prev_ = Vector3::Zero();      // [m/s]
  Vector3 a_n_prev_ = Vector3::Zero();     // mean acceleration of the previous step, extrapolation [m/s^2]
  double latitude_carry_ = 0.0;            // compensated-summation carries of the position [rad]
  double longitude_carry_ = 0.0;
};

}  // namespace sinscal
