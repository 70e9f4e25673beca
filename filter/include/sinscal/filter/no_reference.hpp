// Calibration without any reference attitude (PSINS-style).
//
// Only the zero velocity of the table at rest is observed:
//   1. the rest intervals are detected from the data (rest_detection.hpp);
//   2. the initial attitude comes from an analytic coarse alignment (coarse_alignment.hpp) over the
//      first rest interval, which must start with the data (within one detection window), using the
//      increments compensated with the config's initial estimate;
//   3. the filter (calibrate) starts at the end of the alignment interval (its data are in the
//      alignment; using them again would count them twice) and runs its passes with
//      Observation::velocity, velocity updates only inside the rest intervals (SelfAlignmentAtRest,
//      attitude_input.hpp). Each pass re-aligns with its starting estimates (PSINS's sysclbt
//      re-aligns on each iteration alike), so the linearisation point improves from pass to pass
//      and the passes converge; the common misalignment below is held at the first pass's value
//      (SelfAlignmentAtRest::hold_common_misalignment: every pass re-uses the same alignment data).
//      The alignment error enters each pass's prior with its correlation to the
//      parameter errors: phi0 = J dp + w, J by central differences of the TRIAD with respect to the
//      compensation parameters (a bias or installation error of the triads is an attitude error of
//      the alignment), w the noise of the mean over the interval T:
//        level   sigma_w = VRW / (g sqrt(T)),
//        heading sigma_w = hypot(ARW / (Omega cos L sqrt(T)), level sigma_w tan L)
//      (Titterton & Weston 2004 sec. 10.2.1, Groves 2013 eqs. 5.102-5.103: an east gyro error over
//      the horizontal Earth rate, a tilt times tan L).
// IMUs whose gyro bias hides Earth rate (config.self_alignment, MEMS): the rest level is judged against
// the data's own still rate (rest_detection.hpp), the starting estimates may come from the
// multi-position fit over the rests (multi_position_fit.hpp), and the frame is fixed at the first
// rest instead of gyrocompassing: level from gravity, the heading defined by the IMU's x axis (the
// TRIAD with the secondary pair x_b -> north; y_b when x_b is within 6 deg of the vertical), its noise
// that of the level. Its Earth-rate error, |omega_ie| times the heading, is below such a gyro's bias.
// Consequence: the common misalignment of both triads (a rotation of the body frame,
// observability/coupling.hpp) is not observable; it stays at the alignment's prior, and with it each
// triad's installation matrix and the attitude (the heading above all). The differences between the
// triads, the biases and the scale factors are observable from the rotations.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sinscal/filter/attitude_input.hpp"
#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/multi_position_fit.hpp"
#include "sinscal/filter/rest_detection.hpp"

namespace sinscal {

/// No rest interval in the data (align_without_reference), with what the detection found.
class NoRestInterval : public std::invalid_argument {
 public:
  NoRestInterval(const std::string& what, RestDetection detection)
      : std::invalid_argument(what), detection_(std::move(detection)) {}
  const RestDetection& detection() const { return detection_; }

 private:
  RestDetection detection_;
};

/// The coarse alignment of `alignment`'s interval at the given estimates, with J_att_param.
AlignedAttitude align_at(const CalibrationConfig& config, const NoReferenceAlignment& alignment,
                         const TriadErrors& gyro, const TriadErrors& accel);

/// Detection and coarse alignment only (step 1 and 2). Throws NoRestInterval when no rest
/// interval is found, std::invalid_argument when the data do not start at rest, or the alignment is undefined.
/// The detection settings are config.rest_detection.
NoReferenceAlignment align_without_reference(const CalibrationConfig& config, ImuSource& imu);

/// Steps 1-3: calibrate() with SelfAlignmentAtRest{what step 1-2 found} on the samples from the
/// end of the alignment interval on. `alignment` (optional) receives what step 1-2 found.
/// `config.observe` is ignored (velocity only). no_reference_filter_config() is the configuration
/// the filter runs with.
CalibrationResult calibrate_without_reference(const CalibrationConfig& config, ImuSource& imu,
                                              NoReferenceAlignment* alignment = nullptr,
                                              const std::function<void(const HistoryRecord&)>& on_history = nullptr);

/// The coarse alignment (align_at, with its noise) over `span` seconds at rest at C_n_b with
/// error-free data and the config's initial estimate: align_without_reference's first pass on the
/// nominal sums (the design's prediction of a run with the program reference, design/scorer.hpp).
AlignedAttitude nominal_alignment(const CalibrationConfig& config, const Matrix3& C_n_b, double span);

/// The filter configuration of step 3: velocity only, the attitude prior of the first pass the
/// alignment's (prior.attitude_sigma_n; each pass's attitude prior comes from its alignment).
CalibrationConfig no_reference_filter_config(const CalibrationConfig& config, const NoReferenceAlignment& alignment);

/// The SPEC parameters of both triads, [gyro 12 | accelerometer 12] in TriadParam order.
using ImuParamVector = Eigen::Matrix<double, 2 * TriadParam::size, 1>;
using ImuParamMatrix = Eigen::Matrix<double, 2 * TriadParam::size, 2 * TriadParam::size>;

/// The accelerometer frame (PSINS's convention: Ka lower triangular). Without a reference attitude
/// the body frame is defined only up to a small rotation rho common to both triads: b' = (I - [rho x]) b
/// turns each installation into dC' = dC - [rho x] (first order; biases and scale factors, in sensor
/// axes, do not change). The rho that makes the accelerometer's dC' lower triangular is
///   rho = (-dC_a(1,2), dC_a(0,2), -dC_a(0,1)),
/// so p' = T p with T linear and constant: T = I - (the gyro's and the accelerometer's installation
/// entries) x (the accelerometer's upper entries). Comparing p' of an estimate with p' of the truth
/// removes the rotation no data without a reference determine; the covariance is T P T^T.
ImuParamMatrix accelerometer_frame_map();
/// rho of the accelerometer installation `dC_accelerometer` [rad].
Vector3 accelerometer_frame_rotation(const Matrix3& dC_accelerometer);
/// The parameters in the accelerometer frame (T p).
ImuParameters to_accelerometer_frame(const ImuParameters& parameters);

/// The covariance of the SPEC parameters of a result, J P J^T over the triads' states
/// (J = StateLayout's J_param_state of each triad).
ImuParamMatrix parameter_covariance(const CalibrationResult& result);

/// A result's estimate and 1-sigma (from T P T^T) and a truth, each in its own accelerometer frame.
struct AccelerometerFrameComparison {
  ImuParameters estimate;
  ImuParameters sigma;
  std::optional<ImuParameters> truth;
};
AccelerometerFrameComparison in_accelerometer_frame(const CalibrationResult& result,
                                                    const std::optional<ImuParameters>& truth);

/// The samples of a source from time t_from on (the filter of a run without a reference starts
/// after the alignment interval).
class ImuSourceFrom : public ImuSource {
 public:
  ImuSourceFrom(ImuSource& source, double t_from) : source_(source), t_from_(t_from) {}
  bool next(ImuSample& sample) override;
  void rewind() override { source_.rewind(); }

 private:
  ImuSource& source_;
  double t_from_;
};

}  // namespace sinscal
