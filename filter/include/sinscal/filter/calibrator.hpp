// System-level calibration: replays a turntable run through a closed-loop error-state Kalman
// filter (StateLayout, error_dynamics, ErrorStateKalman) and estimates the sensor errors.
//
// Per IMU sample: compensate the raw increments with the current estimates (docs/formats.md section 2),
// run the strapdown mechanization (position held at the site), accumulate the transition matrix.
// Per filter epoch (filter_rate_hz): predict the covariance, update with the zero velocity of
// the table and, with Observation::velocity_attitude, the turntable's reference attitude
// (interpolated to the epoch); gate each observation with a chi-square test; feed the estimate
// back into the navigation solution and the compensation (closed loop) and reset it to zero.
// Several passes over the data (PSINS does the same), each starting from the previous pass's
// estimate with a prior of passes.prior_inflation times the previous pass's sigma, capped by the
// configured prior (PassControl, replay.hpp), until a pass is known to be inside the linear range: either
// it moved no parameter by more than passes.convergence sigma, or the second-order bound of its
// linearisation, (largest excursion of a dimensionless parameter from the pass's start, or
// largest attitude correction)^2, is
// below passes.convergence times the smallest sigma of a dimensionless parameter.
//
// Data come from streaming sources (memory does not grow with the run length).
//
// The headers: sources.hpp (the data streams), settings.hpp (CalibrationConfig), attitude_input.hpp
// (a recorded reference or the self-alignment at rest), result.hpp (CalibrationResult, the pass
// summaries, the misfit); this one calibrate() itself.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>

#include "sinscal/filter/attitude_input.hpp"
#include "sinscal/filter/result.hpp"
#include "sinscal/filter/settings.hpp"
#include "sinscal/filter/sources.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// Largest |change| / prior sigma over the SPEC parameters of both triads (a prior sigma of zero
/// counts as not estimated).
double largest_prior_excursion(const ImuParameters& change, const TriadSigma& gyro_prior, const TriadSigma& accel_prior);

/// Replays the run. `attitude` says where the attitude comes from (attitude_input.hpp): a
/// recorded reference, required for Observation::velocity_attitude and giving the initial attitude
/// in both observation modes, or the self-alignment at rest (velocity only). `on_history`
/// (optional) receives records every history_interval.
/// Throws std::invalid_argument on unusable data (too few samples, reference not covering the
/// run) and FilterDivergence when the covariance loses positive definiteness or when the
/// innovations of the last pass are inconsistent with it (mean NIS per dof above 10, or an update
/// forced through after a gate lock-out with NIS per dof above kMaxForcedNisPerDof), so that a
/// diverged result is never returned: a CalibrationMisfit whose message and cause name what most
/// likely does not fit (MisfitCause). A lock-out whose forced update would exceed
/// kMaxForcedNisPerDof (a jump in the data) reinitialises the navigation states from the reference
/// at the first epoch where the table is still (Replay::gated_update), listed in
/// CalibrationResult::navigation_resets; without a reference attitude at the epoch it is forced.
CalibrationResult calibrate(const CalibrationConfig& config, ImuSource& imu, const AttitudeInput& attitude,
                            const std::function<void(const HistoryRecord&)>& on_history = nullptr);

/// calibrate() with a recorded reference (RecordedReference{reference}).
CalibrationResult calibrate(const CalibrationConfig& config, ImuSource& imu, ReferenceSource& reference,
                            const std::function<void(const HistoryRecord&)>& on_history = nullptr);

/// Prior covariance of a layout from the config (diagonal; optional groups: StateGroup::prior_sigma).
Eigen::MatrixXd prior_covariance(const StateLayout& layout, const CalibrationConfig& config);

/// The state layout calibrate() uses for `config`: StateLayout(config.model) with the optional
/// groups the config turns on appended (none by default: the SPEC layouts).
StateLayout calibration_layout(const CalibrationConfig& config);

/// 1-sigma of an optional state group of a result (SI, in the group's state order; the estimate
/// is CalibrationResult::state_estimate's segment). Throws std::invalid_argument if the result has
/// no such group.
Eigen::VectorXd group_sigma(const CalibrationResult& result, const std::string& name);

}  // namespace sinscal
