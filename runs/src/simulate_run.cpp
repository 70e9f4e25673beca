#include "sinscal/runs/simulate_run.hpp"

#include <filesystem>
#include <memory>
#include <optional>

#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/imu_spec_json.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/reference_csv.hpp"
#include "sinscal/io/run_manifest.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/mechanization/imu_axes.hpp"
#include "sinscal/simulator/pulse_counter.hpp"
#include "sinscal/simulator/random.hpp"
#include "sinscal/simulator/turntable_simulator.hpp"

namespace sinscal::runs {

namespace {

// The layout of imu.csv from imu_axes, imu_units and the spec's quantisation (counts).
io::ImuLayout output_layout(const SimulateRequest& options, const ImuSpec& spec) {
  io::ImuLayout layout;
  if (!options.imu_axes.empty()) {
    layout.axes = io::parse_imu_axes_list(options.imu_axes);
    layout.C_b_imu = io::imu_axes_matrix(layout.axes);
    for (std::string& axis : layout.axes) {
      if (axis[0] == '+') axis = axis.substr(1);
    }
  }
  if (!options.imu_units.empty()) io::parse_imu_units_list(options.imu_units, layout);
  const auto pulses = [&](double weight, io::ImuChannelUnit& unit, const char* triad) {
    if (!(weight > 0.0)) return;
    if (!(unit.kind == io::ImuOutputKind::increment && unit.si_per_unit == 1.0)) {
      io::throw_input_error(options.imu_spec_path, std::string("quantisation.") + triad,
                        std::string("the spec quantises the ") + triad + " (pulse counts): expected no " + triad +
                            "= in --imu-units");
    }
    unit = io::imu_pulse_unit(weight);
  };
  pulses(spec.quantisation.gyro, layout.gyro, "gyro");
  pulses(spec.quantisation.accelerometer, layout.accelerometer, "accelerometer");
  if (!layout.is_default() && spec.temperature.any()) {
    io::throw_input_error(options.imu_spec_path, "temperature",
                          "a temperature profile is simulated in the default imu.csv layout only: expected no --imu-axes "
                          "or --imu-units");
  }
  if (!keeps_axis_order(layout.C_b_imu) && !spec.extra.accel_lever_arm.isZero(0.0)) {
    io::throw_input_error(options.imu_spec_path, "accelerometer.lever_arm",
                      "the size effect's lever arms are measured from the x accelerometer, which --imu-axes " +
                          options.imu_axes + " moves off b's x axis: expected --imu-axes that keep the axis order "
                          "(signs only) or no lever arms");
  }
  return layout;
}

// truth.json: the drawn parameters in the IMU's axes, the spec's real-data terms and table lever
// arm when present, and how the run was simulated.
nlohmann::json truth_to_json(const ImuParameters& truth, const ImuSpec& spec, const SimulateRequest& options, bool noise,
                             const TurntableTrajectory& trajectory, const io::ImuLayout& layout) {
  nlohmann::json truth_json = io::imu_parameters_to_json(truth);
  // The real-data terms of the spec, only when present (SPEC-model truth files unchanged).
  if (spec.extra.any()) truth_json["real_data_terms"] = io::imu_extra_to_json(spec.extra);
  // The mounting's table lever arm [m], only when not zero.
  if (!spec.table_lever_arm.isZero(0.0)) {
    truth_json["table_lever_arm"] = {spec.table_lever_arm.x(), spec.table_lever_arm.y(), spec.table_lever_arm.z()};
  }
  // The temperature profile's first-order coefficients (per degC, SI) about its reference temperature.
  if (spec.temperature.any()) {
    const TemperatureSpec& t = spec.temperature;
    const auto v = [](const Vector3& x) { return nlohmann::json{x.x(), x.y(), x.z()}; };
    truth_json["temperature_coefficients"] = {
        {"reference_temperature_c", t.reference_c},
        {"gyro", {{"bias_per_degc", v(t.gyro_bias_per_degc)}, {"scale_factor_error_per_degc", v(t.gyro_scale_factor_per_degc)}}},
        {"accelerometer",
         {{"bias_per_degc", v(t.accel_bias_per_degc)}, {"scale_factor_error_per_degc", v(t.accel_scale_factor_per_degc)}}}};
  }
  truth_json["simulation"] = {{"seed", options.seed},
                              {"noise", noise},
                              {"sequence", options.sequence_path},
                              {"imu_spec", options.imu_spec_path},
                              {"rate_hz", trajectory.rate_hz()},
                              {"samples", trajectory.sample_count()}};
  if (options.clock_jitter > 0.0) {
    truth_json["simulation"]["clock_jitter_s"] = options.clock_jitter;
    truth_json["simulation"]["clock_jitter_fraction"] = options.clock_jitter_fraction;
  }
  if (!layout.is_default()) {
    truth_json["simulation"]["parameter_axes"] = "imu";
    io::write_imu_layout(layout, truth_json["simulation"]);
  }
  return truth_json;
}

// run.json of the simulated run: the sequence's site and rate, the files written beside it.
io::RunManifest run_manifest(const TurntableTrajectory& trajectory, const SimulateRequest& options, bool gimbal_angles,
                             const io::ImuLayout& layout) {
  io::RunManifest manifest;
  manifest.site.position = trajectory.sequence().site;
  manifest.site.gravity = trajectory.sequence().gravity;
  manifest.imu = "imu.csv";
  manifest.reference = options.no_reference ? "" : "reference.csv";
  manifest.reference_kind = options.no_reference ? io::ReferenceKind::none
                            : gimbal_angles       ? io::ReferenceKind::gimbal_angles
                                                  : io::ReferenceKind::quaternion;
  manifest.rate_hz = trajectory.rate_hz();
  manifest.imu_layout = layout;
  return manifest;
}

// The turntable geometry the gimbal angles are written for (--gimbal-angles CAL.json), if asked.
std::optional<TurntableGeometry> gimbal_geometry(const SimulateRequest& options) {
  if (options.gimbal_config.empty()) return std::nullopt;
  CalibrationConfig config;
  io::load_calibration_config(options.gimbal_config, config);
  if (!config.turntable) {
    io::throw_input_error(options.gimbal_config, "turntable",
                          "missing member: expected the turntable geometry the gimbal angles are written for");
  }
  return config.turntable;
}

// A host clock's jitter stamps rates (both triads), by at most 0.4 sample intervals.
void check_clock_jitter(const SimulateRequest& options, const io::ImuLayout& layout, double nominal_interval) {
  if (!(options.clock_jitter > 0.0)) return;
  const bool rates = layout.gyro.kind == io::ImuOutputKind::rate && layout.accelerometer.kind == io::ImuOutputKind::rate;
  if (!rates) {
    throw io::UsageError("--clock-jitter: expected rates in imu.csv for both triads (--imu-units, e.g. "
                         "gyro=rad/s,accelerometer=m/s^2): a host clock stamps a sensor's rates");
  }
  if (!(options.clock_jitter <= 0.4 * nominal_interval) || !(options.clock_jitter_fraction >= 0.0) ||
      !(options.clock_jitter_fraction <= 1.0)) {
    throw io::UsageError("--clock-jitter: expected a jitter of at most 0.4 sample intervals (" +
                         io::format_double(0.4 * nominal_interval) + " s) on a fraction of the rows in [0, 1]");
  }
}

// imu.csv in the layout: increments or rates in the IMU's axes, or pulse counts with the residue
// carried (each row's interval is its own, t_k - t_{k-1}; t_0 = 0, the reader's 1 / rate_hz).
class ImuRowWriter {
 public:
  ImuRowWriter(std::ostream& out, const io::ImuLayout& layout, const ImuSpec& spec, const SimulateRequest& options,
               std::size_t total)
      : writer_(out, spec.temperature.any()), layout_(layout), options_(options), total_(total),
        clock_(options.seed, RandomStream::clock_jitter) {
    if (spec.quantisation.gyro > 0.0) gyro_counter_.emplace(spec.quantisation.gyro);
    if (spec.quantisation.accelerometer > 0.0) accelerometer_counter_.emplace(spec.quantisation.accelerometer);
  }
  void write(const ImuSample& s) {
    if (layout_.is_default()) {
      writer_.write(s);
      return;
    }
    const Matrix3& C_b_imu = layout_.C_b_imu;
    ImuSample row = io::layout_sample(layout_, s, s.t - previous_t_);
    ++row_index_;
    if (options_.clock_jitter > 0.0 && row_index_ > 1 && row_index_ < total_ &&
        clock_.uniform() < options_.clock_jitter_fraction) {
      // The host stamps this row early; the rate stays the sensor's over its own interval.
      row.t = s.t - options_.clock_jitter * clock_.uniform();
    }
    if (gyro_counter_) row.dtheta = gyro_counter_->count(C_b_imu.transpose() * s.dtheta);
    if (accelerometer_counter_) row.dv = accelerometer_counter_->count(C_b_imu.transpose() * s.dv);
    previous_t_ = s.t;
    writer_.write(row);
  }
  void flush() { writer_.flush(); }

 private:
  io::ImuCsvWriter writer_;
  const io::ImuLayout& layout_;
  const SimulateRequest& options_;
  std::size_t total_;
  NormalSampler clock_;
  std::optional<PulseCounter> gyro_counter_;
  std::optional<PulseCounter> accelerometer_counter_;
  double previous_t_ = 0.0;
  std::size_t row_index_ = 0;
};

}  // namespace

SimulateOutcome simulate_run(const SimulateRequest& options) {
  // Read and validate every input before touching the output folder.
  const TurntableTrajectory trajectory = io::load_trajectory(options.sequence_path);
  const ImuSpec spec = io::load_imu_spec(options.imu_spec_path);
  const io::ImuLayout layout = output_layout(options, spec);
  const Matrix3& C_b_imu = layout.C_b_imu;
  // The spec and the truth are the IMU's, in its own axes; the simulation runs in b.
  const ImuParameters truth = draw_parameters(spec, options.seed);
  ImuSpec spec_b = spec;
  spec_b.extra = imu_extra_in_body_axes(spec.extra, C_b_imu);
  SimulationOptions simulation;
  simulation.noise = !options.no_noise;
  simulation.seed = options.seed;
  const TurntableSimulator simulator(trajectory, imu_parameters_in_body_axes(truth, C_b_imu), spec_b, simulation);
  const std::optional<TurntableGeometry> geometry = gimbal_geometry(options);
  const double nominal_interval = 1.0 / trajectory.rate_hz();
  check_clock_jitter(options, layout, nominal_interval);

  (void)io::prepare_output_folder(options.out_dir);
  const std::filesystem::path dir(options.out_dir);
  io::AtomicFileWriter imu_file((dir / "imu.csv").string());
  std::unique_ptr<io::AtomicFileWriter> reference_file;
  if (!options.no_reference) reference_file = std::make_unique<io::AtomicFileWriter>((dir / "reference.csv").string());
  io::AtomicFileWriter truth_file((dir / "truth.json").string());
  io::AtomicFileWriter manifest_file((dir / "run.json").string());

  std::unique_ptr<io::ReferenceCsvWriter> reference_writer;
  std::unique_ptr<io::GimbalReferenceCsvWriter> gimbal_writer;
  if (reference_file && geometry) {
    gimbal_writer = std::make_unique<io::GimbalReferenceCsvWriter>(reference_file->stream());
  } else if (reference_file) {
    reference_writer = std::make_unique<io::ReferenceCsvWriter>(reference_file->stream());
  }
  std::optional<GimbalAngles> previous_angles;  // continuity of the written angles
  const std::size_t total = trajectory.sample_count();
  ImuRowWriter imu_writer(imu_file.stream(), layout, spec, options, total);
  simulator.run([&](const ImuSample& s) { imu_writer.write(s); },
                [&](const ReferenceSample& s) {
                  if (reference_writer) reference_writer->write(s);
                  if (gimbal_writer) {
                    const GimbalSolution angles = C_n_b_to_gimbal(*geometry, s.q_n_b.toRotationMatrix(), previous_angles);
                    gimbal_writer->write(s.t, angles.angles);
                    previous_angles = angles.angles;
                  }
                },
                [&](std::size_t done, std::size_t all) {
                  if (options.on_progress) options.on_progress(done, all);
                },
                options.progress_steps > 0 ? total / options.progress_steps : 0);
  imu_writer.flush();
  if (reference_writer) reference_writer->flush();
  if (gimbal_writer) gimbal_writer->flush();

  truth_file.stream() << io::dump_json(truth_to_json(truth, spec, options, simulation.noise, trajectory, layout));

  const io::RunManifest manifest = run_manifest(trajectory, options, geometry.has_value(), layout);
  manifest_file.stream() << io::dump_json(io::run_manifest_to_json(manifest));

  imu_file.commit();
  if (reference_file) reference_file->commit();
  truth_file.commit();
  manifest_file.commit();

  SimulateOutcome outcome;
  outcome.samples = total;
  outcome.duration = trajectory.duration();
  outcome.rate_hz = trajectory.rate_hz();
  outcome.steps = trajectory.segments().size();
  outcome.noise = simulation.noise;
  outcome.imu = imu_file.path();
  outcome.reference = reference_file ? reference_file->path() : std::string();
  outcome.truth = truth_file.path();
  outcome.manifest = manifest_file.path();
  return outcome;
}

}  // namespace sinscal::runs
