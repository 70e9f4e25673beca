// Where a calibration's attitude comes from: the initial attitude of each pass, the attitude prior,
// and which observations the data allow. One alternative per kind of run:
//   RecordedReference    the turntable's recorded attitudes (a reference file): the initial attitude
//                        is the reference at the first IMU sample, the zero velocity is observed at
//                        every epoch and, with Observation::velocity_attitude, the reference
//                        attitude too (interpolated to the epoch);
//   SelfAlignmentAtRest  no reference at all (no_reference.hpp): each pass starts from a coarse
//                        alignment over the first rest interval at the pass's starting estimates,
//                        the zero velocity is observed inside the rest intervals only, and the
//                        common misalignment of both triads, which nothing observes, is kept
//                        consistent (the constrained covariance reset, held after the first pass).
//   CommandedProgram     no recorded attitude, but the program the table executed
//                        (commanded_program.hpp): as SelfAlignmentAtRest, plus the commanded
//                        motions between rests as attitude-change observations.
// The places that depend on the kind of run are in calibrator.cpp (std::get_if and
// std::holds_alternative on it) and the Replay's settings it fills: a new alternative is added there.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <variant>
#include <vector>

#include "sinscal/filter/multi_position_fit.hpp"
#include "sinscal/filter/commanded_transition.hpp"
#include "sinscal/filter/rest_detection.hpp"
#include "sinscal/filter/settings.hpp"
#include "sinscal/filter/sources.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// The initial attitude of a pass from the data themselves (runs without a reference,
/// no_reference.hpp), at the pass's starting estimates: the attitude, the Jacobian of its error
/// phi0 with respect to the SPEC parameter errors (phi0 = J_att_param dp + noise, dp = estimate -
/// truth, [gyro 12 | accelerometer 12] in TriadParam order) and the 1-sigma of the noise per n axis.
struct AlignedAttitude {
  Quaternion q_n_b = Quaternion::Identity();
  Eigen::Matrix<double, 3, 2 * TriadParam::size> J_att_param = Eigen::Matrix<double, 3, 2 * TriadParam::size>::Zero();
  Vector3 noise_sigma_n = Vector3::Zero();  // [rad]
};

/// What the rest detection and the coarse alignment of a run without a reference found
/// (align_without_reference, no_reference.hpp).
struct NoReferenceAlignment {
  std::vector<RestInterval> rest;           // detected rest intervals
  RestDetection detection;                  // the detection's thresholds and trim (detection.intervals = rest)
  RestInterval alignment_interval;          // the one the coarse alignment used (the first)
  Quaternion q_n_b0 = Quaternion::Identity();  // coarse attitude at the first sample
  Vector3 attitude_sigma_n = Vector3::Zero();  // the attitude prior of the first pass, per E, N, U [rad]
  // Raw sums over the alignment interval (the alignment at any estimate: compensation is affine).
  Vector3 dtheta_sum = Vector3::Zero();  // [rad]
  Vector3 dv_sum = Vector3::Zero();      // [m/s]
  double span = 0.0;                     // [s]
  Vector3 noise_sigma_n = Vector3::Zero();  // the alignment's noise per E, N, U [rad]
  // config.self_alignment.multi_position_start: the fit over the rests, the filter's starting estimates.
  std::optional<MultiPositionFit> start_fit;
};

/// The turntable's recorded attitudes, in increasing time (read again in every pass). They must
/// cover the IMU data: the first sample (the initial attitude) and, with
/// Observation::velocity_attitude, every filter epoch.
struct RecordedReference {
  std::reference_wrapper<ReferenceSource> source;
};

/// No reference attitude: the attitude from the data at rest (no_reference.hpp). Velocity only
/// (calibrate() refuses Observation::velocity_attitude), zero-velocity observations only at epochs
/// inside alignment.rest.
struct SelfAlignmentAtRest {
  // Each pass's initial attitude and the attitude block of its prior: align_at(config, alignment,
  // the pass's starting estimates), P_att = J P_param J^T + diag(noise^2), P_att,param = J P_param.
  NoReferenceAlignment alignment;
  // If true: after each feedback of an attitude correction phi (C_n_b <- exp([phi x]) C_n_b) the
  // attitude rows of the covariance are reset, P <- G* P G*^T with G* the error-state reset
  // constrained to keep the null direction below (replay.hpp observability_constrained_reset) [-].
  // The common misalignment is unobservable here, its null direction in the model linearised at
  // the estimate is (C_n_b delta, 0, [delta x] in both installations), and a covariance left
  // unrotated while C_n_b moves no longer has the model's null direction: the filter then
  // "observes" the mismatch and shrinks the sigma of the unobservable direction (the EKF
  // inconsistency of Huang, Mourikis & Roumeliotis 2010, "Observability-based rules for designing
  // consistent EKF SLAM estimators", IJRR 29(5); the constraint is their remedy for this null space).
  // Measured on the short 19-position run, seeds 1-8: without it posterior sigma 48-110 arcsec of a
  // 150 arcsec prior, error/sigma RMS 1.2-1.4; with it 108-146 arcsec and error/sigma consistent
  // (docs/reference_formats.md). With the full model the null direction is taken at the estimates
  // before and after each feedback (the exact body rotation, observability_constrained_reset(before,
  // after, phi)): tactical hand sessions' NEES per dof 1.43 -> 1.09 (docs/reference_formats.md, "The
  // null direction at the estimate").
  bool rotate_covariance_with_correction = true;
  // If true and the layout holds the common rotation of both installations (coupling.hpp: both
  // triads' dC + [zeta x], not representable when one triad is lower-triangular): from the second
  // pass on, the common misalignment zeta (state_layout.hpp) is held at its value after the first [-].
  // Each pass re-aligns over the same first dwell and re-attributes the same alignment noise to
  // zeta, which nothing observes, so zeta would walk by the same step every pass (measured on
  // data/sequences/short.json: 120 arcsec per pass).
  bool hold_common_misalignment = true;
  // If true and the heading comes from Earth rate (config.self_alignment.heading_fixed_at_first_rest
  // false): every pass starts from the configured prior P0 (centred at the previous pass's estimate),
  // not from passes.prior_inflation times the previous pass's sigma (PassControl, replay.hpp) [-].
  // The passes are closed-loop EKFs, not a linear least-squares iteration: their fixed point depends
  // on the pass prior. The reference is a single pass started at the truth from P0 (linearised at the
  // truth; tactical hand sessions, 20 seeds: NEES per dof 1.10, gyro biases RMS error/sigma 1.11):
  // with the tightened prior the converged estimates end 0.37 sigma RMS from it (gyro biases 0.54),
  // with P0 0.14 (0.21), as the iterated EKF keeps the original prior in every iteration (Bell &
  // Cathey 1993, "The iterated Kalman filter update as a Gauss-Newton method", IEEE TAC 38(2)).
  // The sigmas are the same either way (to 3 digits): the tightened prior moved the estimates, the
  // gyro biases' RMS error/sigma 1.27 against 1.15 (docs/reference_formats.md, "The pass prior").
  // A frame fixed at the first rest (MEMS priors of degrees per second and tens of per cent) keeps the
  // tightened prior: there P0 is outside the linear range even from the truth (mems_grade, 20 seeds:
  // the same single pass 1.37; every pass from P0 1.23 and imucal's Ferraris session inconsistent).
  bool original_prior_every_pass = true;
};

/// The commanded program as the reference (commanded_program.hpp): as SelfAlignmentAtRest (each
/// pass starts from the coarse alignment, zero velocity inside the rests), plus each commanded
/// motion between two rests as an observation of the attitude change (commanded_transition.hpp).
/// A body-axis turn observes the common misalignment: no constrained reset, nothing held. A program
/// of navigation-axis turns only (observes_common_misalignment false: full turns about the vertical,
/// repositions) leaves it unobservable: both measures of SelfAlignmentAtRest apply.
struct CommandedProgram {
  NoReferenceAlignment alignment;
  CommandedProgramSettings observations;  // the matched motions and their noise
};

/// The attitude input of calibrate().
using AttitudeInput = std::variant<RecordedReference, SelfAlignmentAtRest, CommandedProgram>;

}  // namespace sinscal
