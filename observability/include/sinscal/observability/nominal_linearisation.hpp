// The linearisation point of the observability analysis: the nominal trajectory of a turntable
// sequence (the exact turntable kinematics, the IMU at rest at the site) seen by an IMU whose errors
// are the nominal ones (zero by default) and are compensated exactly (estimate = truth).
//
// Per IMU interval (t_{k-1}, t_k] the analysis needs the same ErrorModelPoint the calibration filter
// builds from its data (filter/calibrator.cpp), here from the closed-form kinematics:
//   C_n_b        attitude at mid-interval (exact, TurntableTrajectory::at_segment);
//   f_ib_n       = -g_n (the table does not accelerate; f_ib_b = C_b_n (-g_n), turntable.hpp);
//   v_n          = 0, earth = trajectory.earth() (omega_en_n = 0);
//   dtheta_meas  = the raw increments: measure_increment (docs/formats.md section 2) of the ideal ones, the
//                  integrals of omega_ib_b and f_ib_b over the interval (with zero errors the raw
//                  increments are the ideal ones). The ideal increments are computed by
//                  composite Simpson quadrature on the pieces between the kinks of the rate profile
//                  (the ramp ends of a trapezoidal rotation; segment ends are sample-aligned), from
//                  the interval's own segment formula. Inside a piece omega_ib_b and f_ib_b are
//                  smooth with derivatives bounded by the table rate (at most ~0.5 rad/s), and
//                  Simpson's error (h^5/2880) |x''''| is below 1e-15 of the increment at 100 Hz,
//                  i.e. the same as the odeint integration of simulator/ideal_increments.hpp to
//                  round-off (tests/observability/test_nominal_linearisation.cpp), at three kinematics
//                  evaluations per sample instead of an adaptive RKF78 integration (which would
//                  dominate the run time of the analysis).
#pragma once

#include <cstddef>

#include "sinscal/filter/error_model.hpp"
#include "sinscal/mechanization/imu_extra_errors.hpp"
#include "sinscal/mechanization/turntable.hpp"

namespace sinscal {

/// The ideal increments of one sample interval by Simpson quadrature (see above).
struct NominalIncrements {
  Vector3 dtheta_b = Vector3::Zero();  // integral of omega_ib_b [rad]
  Vector3 dv_b = Vector3::Zero();      // integral of f_ib_b [m/s]
};

/// Increments of sample k (1..trajectory.sample_count()); throws std::out_of_range otherwise.
NominalIncrements nominal_increments(const TurntableTrajectory& trajectory, std::size_t k);

/// The error-model point of sample k on the nominal trajectory (see above), for an IMU with the
/// errors `nominal` (the raw increments; pass the same errors as the estimates to error_dynamics).
ErrorModelPoint nominal_error_model_point(const TurntableTrajectory& trajectory, std::size_t k,
                                          const ImuParameters& nominal = {});

/// The error-model point of a static segment: constant attitude, omega_ib_b = C_b_n omega_ie_n,
/// f_ib_b = C_b_n (-g_n), raw increments of one IMU interval. Throws std::invalid_argument if the
/// segment rotates.
ErrorModelPoint static_error_model_point(const TurntableTrajectory& trajectory, std::size_t segment,
                                         const ImuParameters& nominal = {});

/// The raw increments of interval `point` and its neighbours as compensate_sample reads them, the
/// window calibrate() reads one sample ahead: `prev` (the interval itself at the start of the data)
/// and `next` (nullptr at the end of the data: the interval itself); the span point.dt + next.dt, or
/// point.dt without a next interval. A dwell has no angular acceleration: pass the point three times.
SampleWindow nominal_sample_window(const ErrorModelPoint& prev, const ErrorModelPoint& point,
                                   const ErrorModelPoint* next);

}  // namespace sinscal
