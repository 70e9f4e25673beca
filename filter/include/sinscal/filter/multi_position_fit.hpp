// Multi-position initial estimate of both triads from the rests of a hand or table session and the
// motions between them, without any reference attitude (Tedaldi, Pretto & Menegatti 2014, "A robust
// and easy to implement method for IMU calibration without external equipments", ICRA, sec. IV),
// in sinscal's sensor model (docs/formats.md section 2) instead of that paper's T K (raw - b):
//
//   1. accelerometer: at every static position i the compensated specific force has the local
//      gravity's magnitude, |compensate(a, f_meas,i)| = g (paper eq. 10, with the residual in m/s^2,
//      not in m^2/s^4). Nine parameters: bias, scale-factor errors and the installation's three
//      lower entries dC(1,0), dC(2,0), dC(2,1); the upper ones are zero, which defines the body frame
//      as the accelerometer's (no_reference.hpp's accelerometer frame: a rotation common to both
//      triads is not seen by data without a reference attitude).
//   2. gyro bias: the mean over the rests (weighted by their length) of the measured rate less Earth
//      rate's vertical component along the measured gravity direction u_i (the horizontal one needs
//      a heading that a hand session does not give; it is at most Omega_ie cos L per rest).
//   3. gyro scale factors and full installation (9 parameters): the rotation integrated from the
//      compensated increments between rests i and i+1 (C_bi_bj = prod exp([dtheta_k x])) takes the
//      gravity direction of rest i onto that of rest i+1: r_i = C_bi_bj^T u_i - u_{i+1} (paper eqs.
//      17-18; Earth's rotation during a motion of T seconds, Omega_ie T, is neglected).
// Both fits are Levenberg-Marquardt (Nocedal & Wright 2006, sec. 10.3) from the given start (the
// nominal: zero errors) with the accelerometer's Jacobian analytic (compensation_jacobian) and the
// gyro's by central differences. The 1-sigma of each fit is the Gauss-Newton covariance
// (J^T J)^-1 of the weighted rows at the solution, times the data rows' reduced chi-square when above 1.
#pragma once

#include <vector>

#include "sinscal/filter/settings.hpp"
#include "sinscal/filter/sources.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// One static position: the mean measured rate and specific force over a rest (sensor output after
/// the nominal scale factor, SI) and the rest's length.
struct StaticPosition {
  Vector3 omega_meas = Vector3::Zero();  // [rad/s]
  Vector3 f_meas = Vector3::Zero();      // [m/s^2]
  double duration = 0.0;                 // [s]
};

/// The measured rotation increments from the end of one rest to the start of the next, in order.
struct PositionMotion {
  std::vector<Vector3> dtheta;  // [rad]
  std::vector<double> dt;       // each increment's own interval [s]
};

/// motions[i] leads from positions[i] to positions[i + 1].
struct MultiPositionData {
  std::vector<StaticPosition> positions;
  std::vector<PositionMotion> motions;
};

struct MultiPositionFit {
  TriadErrors gyro;               // estimate [rad/s, -, rad]
  TriadErrors accel;              // estimate [m/s^2, -, rad]; dC's upper entries zero
  TriadErrors gyro_sigma;         // 1-sigma of the fit (bias: the horizontal Earth rate's bound)
  TriadErrors accel_sigma;        // 1-sigma of the fit (upper entries 0: fixed by the frame)
  double accel_rms_norm_error = 0.0;  // RMS over the positions of |f| - g after the fit [m/s^2]
  double gyro_rms_angle = 0.0;        // RMS over the motions of the gravity-direction angle after the fit [rad]
  int accel_iterations = 0;
  int gyro_iterations = 0;
};

/// Minimum positions for the fits (9 parameters each; the gyro fit has 3 residuals per motion).
inline constexpr std::size_t kMinStaticPositions = 10;

/// The positions and motions of a source over the given rest intervals (sorted, disjoint): the samples
/// with t_begin < t <= t_end of a rest are averaged into its position (an increment covers the
/// interval before its time stamp), those with t_end,i < t <= t_begin,i+1 form motion i. Samples
/// before the first rest or after the last are not used. The source is rewound before and after.
MultiPositionData collect_multi_position_data(ImuSource& imu, const std::vector<RestInterval>& rests);

/// The site, the noise that weights the residuals and the prior of each triad.
struct MultiPositionSettings {
  double gravity = 9.80665;            // [m/s^2]
  double earth_rate_up = 0.0;          // Omega_ie sin L [rad/s]
  double earth_rate_horizontal = 0.0;  // Omega_ie cos L [rad/s]: the gyro bias's 1-sigma
  double gyro_arw = 0.0;               // [rad/sqrt(s)]
  double accel_vrw = 0.0;              // [m/s/sqrt(s)]
  // Floors of the residuals' sigma: a hand-placed IMU is not perfectly still (its rests' specific
  // force and gravity direction move by more than the noise).
  double position_floor = 1e-4 * 9.80665;  // |f| - g of a position [m/s^2] (0.1 mg)
  double direction_floor = 1e-4;           // a rest's gravity direction [rad]
  TriadSigma gyro_prior;               // of the start estimate; 0: no prior on that entry
  TriadSigma accel_prior;
};

/// Steps 1-3 from the start estimates (their installation upper entries are ignored for the
/// accelerometer). Residuals are weighted by their sigma: a position's |f| - g by
/// hypot(VRW / sqrt(T), position_floor), a motion's direction by sqrt(ARW^2 T_motion + the two rests'
/// level noise (VRW / (g sqrt(T)))^2 + direction_floor^2); with prior rows (x - x_start) / prior
/// sigma (a MAP fit: six faces leave the accelerometer's installation to second order only, and the
/// prior holds what the data do not determine). Throws std::invalid_argument with fewer than
/// kMinStaticPositions positions, a position or motion of no samples, or a fit that does not converge.
MultiPositionFit fit_multi_position(const MultiPositionData& data, const MultiPositionSettings& settings,
                                    const TriadErrors& gyro_start, const TriadErrors& accel_start);

/// The rotation C_b0_bN of a motion's compensated increments (exact exp per increment).
Matrix3 integrate_motion(const TriadErrors& gyro, const PositionMotion& motion);

}  // namespace sinscal
