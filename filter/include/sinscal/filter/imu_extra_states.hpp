// The optional state groups of the IMU real-data terms (model and compensation in
// mechanization/imu_extra_errors.hpp). Each term is one StateGroup appended after the triads, in
// this order, only when turned on (ImuExtraTerms, default all off: the SPEC layouts):
//
//   accelerometer.lever_arm             accelerometer.lever_arm[i][j], i = 1, 2 (the y, z
//                                       accelerometer), j = 0, 1, 2 (x, y, z component in b) [m]
//   accelerometer.quadratic_scale_factor  accelerometer.quadratic_scale_factor[i] [1/(m/s^2)]
//   gyro.g_sensitivity                  gyro.g_sensitivity[i][j] (gyro i, specific force j) [rad/s / (m/s^2)]
//   time_offset                         time_offset (accelerometer lag behind the gyro) [s]
//   gyro.scale_factor_asymmetry         gyro.scale_factor_asymmetry[i] [-]
//   gyro.rate_scale_factor              gyro.rate_scale_factor[i] [1/(rad/s)]
//   accelerometer.cubic_scale_factor    accelerometer.cubic_scale_factor[i] [1/(m/s^2)^2]
//   accelerometer.cross_coupling        accelerometer.cross_coupling[i][j], j != i (in the order
//                                       [0][1], [0][2], [1][0], [1][2], [2][0], [2][1]) [1/(m/s^2)]
//
// Their columns of F_np (error estimate minus truth; phi_dot = ... - C_n_b domega,
// dv_dot = ... + C_n_b df, Titterton & Weston 2004 eq. 12.6 / 12.12) with the derivatives of
// compensate_sample (imu_extra_jacobian):
//   lever_arm[i][j]:          df = -e_i W(i, j),  W = [omega x]^2 + [omega_dot x]
//   quadratic_scale_factor[i]: df = -(I + dC_a) e_i z_i^2 / ((1 + k_i) dt^2)
//   g_sensitivity[i][j]:      domega = -e_i f_eff_j, df = (d s / d omega) e_i f_eff_j (size effect)
//   time_offset:              df = (I + dC_a) (du/dz) diag(1 + k)^-1 D / dt, du/dz the Jacobian of u(z)
//                             (quadratic, cubic and cross-coupling terms of step 2)
//   scale_factor_asymmetry[i]: domega = -(I + dC_g) e_i |z_i| / ((1 + k_i) dt), df = -(d s / d omega) domega
//   rate_scale_factor[i]:     domega = -(I + dC_g) e_i z_i |z_i| / ((1 + k_i) dt^2), df as above
//   cubic_scale_factor[i]:    df = -(I + dC_a) e_i z_i^3 / ((1 + k_i) dt^3)
//   cross_coupling[i][j]:     df = -(I + dC_a) e_i z_i z_j / ((1 + k_i) dt^2)
// Neglected (second order, below 0.01 ug for r < 5 cm, |omega| < 0.5 rad/s, errors < 1e-4): the
// change of the size effect through omega and omega_dot caused by the gyro triad's errors, and
// the triad Jacobians' dependence on q and tau (and on a, c, K3, K_ij), the change of omega_dot
// (size effect) through a and c, and the change of omega through G by K3 and K_ij.
#pragma once

#include <Eigen/Core>
#include <string>

#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/imu_extra_errors.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

inline constexpr const char* kLeverArmGroup = "accelerometer.lever_arm";
inline constexpr const char* kQuadraticScaleFactorGroup = "accelerometer.quadratic_scale_factor";
inline constexpr const char* kGSensitivityGroup = "gyro.g_sensitivity";
inline constexpr const char* kTimeOffsetGroup = "time_offset";
inline constexpr const char* kScaleFactorAsymmetryGroup = "gyro.scale_factor_asymmetry";
inline constexpr const char* kRateScaleFactorGroup = "gyro.rate_scale_factor";
inline constexpr const char* kCubicScaleFactorGroup = "accelerometer.cubic_scale_factor";
inline constexpr const char* kCrossCouplingGroup = "accelerometer.cross_coupling";

/// Which real-data terms the filter estimates (all off by default).
struct ImuExtraTerms {
  bool size_effect = false;             // accelerometer.lever_arm (6 states)
  bool quadratic_scale_factor = false;  // accelerometer.quadratic_scale_factor (3)
  bool g_sensitivity = false;           // gyro.g_sensitivity (9)
  bool time_offset = false;             // time_offset (1)
  // The optional IEEE model terms ("all" leaves them off: named on their own or as "nonlinear").
  bool scale_factor_asymmetry = false;  // gyro.scale_factor_asymmetry (3)
  bool rate_scale_factor = false;       // gyro.rate_scale_factor (3)
  bool cubic_scale_factor = false;      // accelerometer.cubic_scale_factor (3)
  bool cross_coupling = false;          // accelerometer.cross_coupling (6)
  // The mounting's table lever arm (table_lever_arm.hpp; 3 states). Not an IMU term: "all" leaves
  // it off, it is named on its own ("table-lever-arm").
  bool table_lever_arm = false;
  // The first-order temperature coefficients (temperature_states.hpp; 12 states, needs the IMU
  // file's temp_c column). Not in "all": named on its own ("temperature").
  bool temperature = false;
  bool any() const {
    return size_effect || quadratic_scale_factor || g_sensitivity || time_offset || table_lever_arm || scale_factor_asymmetry ||
           rate_scale_factor || cubic_scale_factor || cross_coupling || temperature;
  }
};

/// Prior 1-sigma of the real-data terms (SI; defaults for a navigation-grade IMU).
struct ImuExtraSigma {
  double lever_arm = 0.1;               // [m] (10 cm)
  double quadratic_scale_factor = 100e-6 / units::kStandardGravity;  // [1/(m/s^2)]: 100 ug/g^2
  double g_sensitivity = 1.0 * units::kDegPerHour / units::kStandardGravity;  // [rad/s / (m/s^2)]: 1 deg/h/g
  double time_offset = 0.01;            // [s] (10 ms)
  double table_lever_arm = 0.1;         // [m] (10 cm: an IMU mounted near, not at, the table centre)
  double scale_factor_asymmetry = 100e-6;  // [-]: 100 ppm
  double rate_scale_factor = 1e-6 / units::kDeg;  // [1/(rad/s)]: 1 ppm/(deg/s)
  double cubic_scale_factor = 100e-6 / (units::kStandardGravity * units::kStandardGravity);  // 100 ug/g^3
  double cross_coupling = 100e-6 / units::kStandardGravity;  // [1/(m/s^2)]: 100 ug/g^2
};

/// Appends the groups of the terms turned on, with `initial` as their initial estimate.
void add_imu_extra_groups(StateLayout& layout, const ImuExtraTerms& terms, const ImuExtraSigma& prior,
                          const ImuExtraErrors& initial);

/// The extra errors of a layout's group states: the entries of the groups present are taken from
/// `state` (a full state vector of the layout), the others from `base`.
ImuExtraErrors imu_extra_from_state(const StateLayout& layout, const Eigen::VectorXd& state, const ImuExtraErrors& base);
/// Writes the groups' entries of `extra` into `state` (a full state vector of the layout).
void imu_extra_to_state(const StateLayout& layout, const ImuExtraErrors& extra, Eigen::VectorXd& state);

/// True if the layout has any of the groups above.
bool has_imu_extra_groups(const StateLayout& layout);
/// True if `name` is the name of one of the groups above.
bool is_imu_extra_group(const std::string& name);

/// The number of terms in ImuExtraJacobian's columns.
inline constexpr int kImuExtraTermCount = 34;
/// J (6 x 34) of the compensated rate (rows 0-2, omega_ib_b) and specific force (rows 3-5, dv_b / dt)
/// with respect to all 34 terms in group order (lever_arm 6, quadratic 3, g_sensitivity 9,
/// time_offset 1, scale_factor_asymmetry 3, rate_scale_factor 3, cubic_scale_factor 3,
/// cross_coupling 6), at the compensated sample `s` of compensate_sample(gyro, accel, extra, window).
/// The gyro triad's errors enter the asymmetry and rate columns.
using ImuExtraJacobian = Eigen::Matrix<double, 6, kImuExtraTermCount>;
ImuExtraJacobian imu_extra_jacobian(const TriadErrors& gyro, const TriadErrors& accel, const ImuExtraErrors& extra,
                                    const CompensatedSample& s, double dt);

/// Adds the columns of the layout's extra groups to F.F_np (rows: phi by -C_n_b J_omega, dv by C_n_b J_f).
void add_imu_extra_columns(const StateLayout& layout, const Matrix3& C_n_b, const ImuExtraJacobian& J, ErrorDynamics& F);

}  // namespace sinscal
