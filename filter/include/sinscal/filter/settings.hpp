// The settings of a calibration (CalibrationConfig): the installation model, the observations, the
// site, the noise, the priors, the initial estimates, the gate, the passes, the real-data terms.
#pragma once

#include <optional>
#include <vector>

#include "sinscal/filter/error_model.hpp"
#include "sinscal/filter/glitch_detection.hpp"
#include "sinscal/filter/imu_extra_states.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/filter/temperature_states.hpp"
#include "sinscal/mechanization/earth.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"
#include "sinscal/mechanization/turntable_geometry.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

/// 1-sigma of the 12 parameters of a triad (prior uncertainty).
struct TriadSigma {
  double bias = 0.0;                // [rad/s] or [m/s^2]
  double scale_factor_error = 0.0;  // [-]
  double installation = 0.0;        // [rad]
};

/// A time span in which the table is at rest (rest_detection.hpp finds them in the data).
struct RestInterval {
  double t_begin = 0.0;  // time stamp of the first rest sample [s]
  double t_end = 0.0;    // time stamp of the last rest sample [s]
  double duration() const { return t_end - t_begin; }
};

/// Static detection of runs without a reference attitude (rest_detection.hpp explains the test).
struct RestDetectionConfig {
  double window = 0.2;                            // averaging window [s]
  double gyro_threshold = 0.0;   // on | |omega| - Omega_ie | and the change of omega at rest [rad/s]; 0: from the data
  double accel_threshold = 0.0;  // on the change of f over a window at rest [m/s^2]; 0: from the data
  double min_rest_duration = 2.0;                 // shorter runs of rest samples are not rest intervals [s]
  // If true: the rate level is judged against the data's own still rate (a MEMS gyro's bias of
  // degrees per second hides Earth rate), not against Earth rate (rest_detection.hpp) [-].
  bool level_from_still_data = false;
};

/// A span of time [s].
struct TimeSpan {
  double t_begin = 0.0;
  double t_end = 0.0;
};

/// White noise of the sensors and the observations, random walk of the biases.
struct NoiseSettings {
  Vector3 gyro_arw = Vector3::Constant(0.001 * units::kDegPerSqrtHour);  // ARW per gyro axis [rad/sqrt(s)]
  Vector3 accel_vrw = Vector3::Constant(5.0 * units::kMicroG);  // VRW per accelerometer axis, 5 ug/sqrt(Hz) [m/s/sqrt(s)]
  double velocity_observation = 1e-4;   // zero-velocity observation 1-sigma per axis (table micro-motion) [m/s]
  double attitude_observation = 2.0 * units::kArcsec;  // reference attitude observation 1-sigma per axis [rad]
  double gyro_bias_random_walk = 0.0;   // parameter random walk of the gyro biases [rad/s/sqrt(s)]
  double accel_bias_random_walk = 0.0;  // parameter random walk of the accelerometer biases [m/s^2/sqrt(s)]

  /// The sensors' white noise as the navigation block's process noise takes it.
  NavProcessNoise white_noise() const { return {gyro_arw, accel_vrw}; }
};

/// Prior 1-sigma of the states.
struct PriorSettings {
  double attitude_sigma = 10.0 * units::kArcsec;  // on phi per axis [rad]
  std::optional<Vector3> attitude_sigma_n;  // if set: on phi per n axis (E, N, U), replaces the above [rad]
  double velocity_sigma = 1e-3;             // on dv per axis [m/s]
  TriadSigma gyro{0.1 * units::kDegPerHour, 300.0 * units::kPpm, 300.0 * units::kArcsec};  // gyro [rad/s, -, rad]
  TriadSigma accel{500.0 * units::kMicroG, 300.0 * units::kPpm, 300.0 * units::kArcsec};  // accelerometer [m/s^2, -, rad]
  ImuExtraSigma extra;                      // real-data terms turned on (units per term, imu_extra_states.hpp)
};

/// Initial estimates of the parameters (default: zero). `extra` is applied (and is the initial
/// estimate of the terms turned on) either way, so that known terms can be compensated without
/// estimating them.
struct InitialEstimate {
  TriadErrors gyro;     // gyro parameters [rad/s, -, rad]
  TriadErrors accel;    // accelerometer parameters [m/s^2, -, rad]
  ImuExtraErrors extra; // real-data terms (units per term, imu_extra_states.hpp)
};

/// Chi-square gate of the observations.
struct GateSettings {
  double probability = 0.99999;         // gate probability per observation; 0 disables gating [-]
  int max_consecutive_rejections = 10;  // then the next observation is applied regardless [-]
};

/// Passes over the data.
struct PassSettings {
  int max = 5;                  // most passes [-]
  double convergence = 0.1;     // convergence threshold of the passes [sigma]
  double prior_inflation = 10.0;  // prior of pass k > 1: this times pass k-1's sigma, capped by the prior [-]
};

/// Runs without a reference of IMUs whose gyro bias hides Earth rate (MEMS): how the frame and the
/// starting estimates are found (no_reference.hpp).
struct SelfAlignmentSettings {
  // false: the heading from the horizontal Earth rate (the coarse alignment's gyrocompassing);
  // true: the frame is fixed at the first rest, level from gravity and the heading defined by the
  // IMU's x axis (its horizontal projection points north): a heading the data neither observe nor
  // need when the gyro bias exceeds Earth rate [-].
  bool heading_fixed_at_first_rest = false;
  // true: the starting estimates come from the multi-position fit (multi_position_fit.hpp) over the
  // rest intervals, started from the config's initial estimates [-].
  bool multi_position_start = false;
  // true: at the end of each rest the filter observes |f| = g, the magnitude of the rest's mean
  // compensated specific force (Replay::observe_rest_gravity; Tedaldi et al. 2014 eq. 10 as a
  // Kalman update) [-].
  bool gravity_magnitude_at_rest = false;
};

/// Filter settings; defaults are for a navigation-grade IMU on a precision turntable.
struct CalibrationConfig {
  InstallationModel model = InstallationModel::full;     // installation model of the layout [-]
  Observation observe = Observation::velocity_attitude;  // observations used [-]
  Geodetic site;                        // turntable site (the IMU is held there) [rad, rad, m]
  GravityModel gravity;                 // normal gravity unless surveyed [m/s^2]
  double filter_rate_hz = 10.0;         // covariance propagation and update rate [Hz]

  NoiseSettings noise;                  // sensor and observation noise
  PriorSettings prior;                  // prior 1-sigma
  InitialEstimate initial;              // initial estimates
  GateSettings gate;                    // chi-square gate
  PassSettings passes;                  // passes over the data
  RestDetectionConfig rest_detection;   // static detection of the rest intervals (runs without a reference, rest_detection.hpp)
  SelfAlignmentSettings self_alignment; // ... and, for IMUs whose gyro bias hides Earth rate (MEMS), the frame and the start

  // Real-data terms (imu_extra_states.hpp): estimated when turned on (prior.extra, initial.extra).
  ImuExtraTerms extra_terms;            // all off by default (the SPEC layouts) [-]
  // The IMU's lever arm from the table's rotation centre (table_lever_arm.hpp), in b [m]: the
  // zero-velocity observation becomes v_n = C_n_b (omega_nb_b x r). The known value when
  // extra_terms.table_lever_arm is off, the initial estimate when it is on (its prior:
  // prior.extra.table_lever_arm). Zero and off: the SPEC observation v_n = 0.
  Vector3 table_lever_arm = Vector3::Zero();
  // The temperature coefficients (extra_terms.temperature): reference temperature and priors.
  TemperatureSettings temperature;
  std::optional<TurntableGeometry> turntable;  // gimbal-angle reference geometry (units in turntable_geometry.hpp)
  // Open spans (t_begin, t_end), sorted and disjoint, without attitude observations: the
  // neighbourhood of a reference row excluded as a glitch (glitch_detection.hpp) [s].
  std::vector<TimeSpan> attitude_exclusions;
  GlitchConfig glitches;                // range and glitch detection of the data (the pre-scan of runs/glitch_scan.hpp)
  double history_interval = 1.0;        // history record interval [s]
};

}  // namespace sinscal
