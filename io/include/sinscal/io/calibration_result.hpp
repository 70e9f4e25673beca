// The calibration result file (RESULT.json) and the history CSV (--history).
//
// RESULT.json: the parameter file of docs/formats.md section 4 (gyro, accelerometer: the estimates) plus
//   "sigma":          the same shape, 1-sigma (0 for entries the model does not estimate),
//   "decomposition":  docs/formats.md section 5 shape for both estimated installation matrices,
//   "covariance":     {"states": [names], "matrix": [[...]]} final covariance, SI,
//   "state_estimate": {name: value} of the parameter states,
//   "settings":       the configuration actually used (observe, model, rates, noise, priors),
//   "passes":         per pass: samples, accepted/rejected updates, mean NIS per dof, change,
//   "pass_count", "converged", "rejected_innovations", "innovation_consistency",
//   "observability":  posterior/prior sigma of the common and differential misalignment and of every
//                     parameter state, the names of the unobservable and weak ones (observability_of_result),
//   "reference":      the reference kind; without a reference the rest intervals and the coarse alignment,
//   "run":            the manifest, time span and sample count, and with a temp_c column in the IMU
//                     file "temperature_c": {"mean", "min", "max", "samples"} [degC], without it but with
//                     run.json's "temperature_c": {"mean", "min", "max", "source": "run.json"},
//   "format": "sinscal-calibration", "format_version": 1.
// The history CSV: t, pass, then for every state `<name>` (estimate: parameters in state
// coordinates; navigation states the last correction) and `<name>.sigma` (1-sigma).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/no_reference.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/imu_csv.hpp"

namespace sinscal::io {

inline constexpr int kCalibrationFormatVersion = 1;

struct RunInfo {
  std::string manifest;       // path as given
  std::string imu_file;
  std::string reference_file;
  double imu_rate_hz = 0.0;   // nominal, from the time stamps
  std::optional<TemperatureStats> temperature;  // the IMU file's temp_c column [degC], if it has one
  std::optional<double> manifest_temperature_c; // run.json's "temperature_c" [degC] (used without the column)
  std::string reference_kind = "quaternion";    // the manifest's reference_kind
  std::optional<NoReferenceAlignment> alignment;  // runs without a reference: detection and coarse alignment
};

/// The verdict on a direction: its posterior/prior ratio against kWeakRatio and kUnobservableRatio.
enum class Verdict { observable, weak, unobservable };
/// "observable", "weak", "unobservable" (RESULT.json's observability.directions[].verdict).
const char* to_string(Verdict verdict);
/// What the verdict rests on: the ratio, or the null space of the observations (analytic).
enum class ObservabilityBasis { posterior_over_prior, analytic };
/// "posterior/prior", "analytic" (RESULT.json's observability.directions[].basis).
const char* to_string(ObservabilityBasis basis);

/// How much the data told about a direction of the state: posterior over prior 1-sigma (1: nothing,
/// the prior alone; the filter's own covariance, the observability analysis's numbers in the
/// linear-Gaussian case).
struct DirectionObservability {
  std::string name;            // e.g. "common misalignment z", "gyro.bias[0]"
  double prior_sigma = 0.0;    // SI
  double posterior_sigma = 0.0;
  double ratio = 0.0;          // posterior / prior
  Verdict verdict = Verdict::observable;  // weak: ratio > kWeakRatio, unobservable: > kUnobservableRatio
  ObservabilityBasis basis = ObservabilityBasis::posterior_over_prior;  // analytic: in the null space
};
inline constexpr double kUnobservableRatio = 0.5;  // the data halved the prior sigma at most
inline constexpr double kWeakRatio = 0.1;          // the data shrank it less than tenfold

/// The names a result's states are reported under: each row of the covariance and, per direction k
/// of the common and differential misalignment, the axis it is named after (calibrate_run: the
/// states of the layout in the IMU's axes, io::calibration_result_in_imu_axes).
struct ResultStateNames {
  std::vector<std::string> states;         // per covariance row; empty: the layout's names
  std::string misalignment_axes = "xyz";   // entry k: the axis of direction k
};

/// The common misalignment of both triads (zeta = (eta_g + eta_a)/2, x/y/z), their differential
/// misalignment (eta_g - eta_a) and every parameter state, against the prior the filter started from.
/// With velocity observations only, the common misalignment is unobservable whatever its ratio (it
/// is the null space of the zero-velocity observation, observability/coupling.hpp: what the ratio
/// shows is the prior's and the initial attitude's share, not the data's).
std::vector<DirectionObservability> observability_of_result(const CalibrationResult& result,
                                                            const CalibrationConfig& config,
                                                            const ResultStateNames& names = {});

nlohmann::json calibration_result_to_json(const CalibrationResult& result, const CalibrationConfig& config,
                                          const RunInfo& run, const ResultStateNames& names = {});

/// One observation channel ("velocity", "attitude") of a RESULT.json "passes" entry, read back as
/// calibration_result_to_json writes it ("<channel>_updates", "_rejected",
/// "_forced_after_rejections", "_nis_per_dof"); an absent member reads as 0.
ChannelStatistics pass_channel_from_json(const nlohmann::json& pass, const std::string& channel);

/// Streams history records into a CSV written atomically (commit() at the end). `state_names`: the
/// records' states in order (calibrate_run: the layout's in the IMU's axes, as the result's).
class HistoryWriter {
 public:
  HistoryWriter(const std::string& path, const std::vector<std::string>& state_names);
  void write(const HistoryRecord& record);
  void commit();

 private:
  AtomicFileWriter file_;
  std::string line_;
};

/// Streams the innovations of the history records into a CSV written atomically (commit() at the
/// end): docs/formats.md "calibrate: INNOVATIONS.csv", one row per history record.
class InnovationWriter {
 public:
  explicit InnovationWriter(const std::string& path);
  void write(const HistoryRecord& record);
  void commit();

 private:
  AtomicFileWriter file_;
  std::string line_;
};

}  // namespace sinscal::io
