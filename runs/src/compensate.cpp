#include "sinscal/runs/compensate.hpp"

#include "sinscal/io/errors.hpp"

namespace sinscal::runs {

namespace {
ImuSample compensated(const ImuParameters& parameters, const ImuSample& raw, double dt) {
  ImuSample out;
  out.t = raw.t;
  out.dtheta = compensate_increment(parameters.gyro, raw.dtheta, dt);
  out.dv = compensate_increment(parameters.accelerometer, raw.dv, dt);
  return out;
}

// A parameter file's temperature coefficients need the default layout and the temp_c column.
void check_temperature_input(const CompensationOptions& options, const io::ImuLayout& layout,
                             const io::ImuCsvReader& reader, const std::string& imu_path) {
  if (!options.temperature) return;
  if (!layout.is_default()) {
    io::throw_input_error(imu_path, "", "temperature coefficients are applied in the default imu.csv layout only");
  }
  if (!reader.has_temperature()) {
    io::throw_input_error(imu_path, "line 1",
                          "the parameters' temperature_coefficients need the IMU temperature: expected the header " +
                              std::string(io::kImuCsvTemperatureHeader));
  }
}

// The parameters of a row: at its temperature with the coefficients (temperature_states.hpp).
ImuParameters parameters_at_row(const ImuParameters& parameters, const CompensationOptions& options, const ImuSample& row) {
  if (!options.temperature) return parameters;
  const double dT = row.temperature_c - options.temperature->reference_temperature_c;
  const TemperatureCoefficients& c = options.temperature->coefficients;
  return ImuParameters{at_temperature(parameters.gyro, c.gyro, dT), at_temperature(parameters.accelerometer, c.accelerometer, dT)};
}
}  // namespace

CompensationSummary compensate_imu_csv(const std::string& imu_path, const ImuParameters& parameters,
                                       std::ostream& out, const CompensationOptions& options) {
  return compensate_imu_csv(imu_path, parameters, ImuExtraErrors{}, out, options);
}

CompensationSummary compensate_imu_csv(const std::string& imu_path, const ImuParameters& parameters,
                                       const ImuExtraErrors& extra, std::ostream& out,
                                       const CompensationOptions& options) {
  return compensate_imu_csv(imu_path, io::ImuLayout{}, parameters, extra, out, options);
}

CompensationSummary compensate_imu_csv(const std::string& imu_path, const io::ImuLayout& layout,
                                       const ImuParameters& parameters_imu, const ImuExtraErrors& extra_imu,
                                       std::ostream& out, const CompensationOptions& options) {
  const ImuParameters parameters = imu_parameters_in_body_axes(parameters_imu, layout.C_b_imu);
  const ImuExtraErrors extra = imu_extra_in_body_axes(extra_imu, layout.C_b_imu);
  // A raw row as b-axis increments over its interval (the identity for the default layout).
  const auto to_body = [&layout](ImuSample& row, double dt) {
    if (!layout.is_default()) row = io::body_axes_sample(layout, row, dt);
  };
  if (options.first_interval && !(*options.first_interval > 0.0)) {
    throw std::invalid_argument("compensate_imu_csv: the first interval must be positive");
  }
  io::ImuCsvReader reader(imu_path, options.time);
  check_temperature_input(options, layout, reader, imu_path);
  const auto parameters_of = [&](const ImuSample& row) { return parameters_at_row(parameters, options, row); };
  io::ImuCsvWriter writer(out);
  CompensationSummary summary;
  // One row read ahead: the real-data terms need the neighbouring rows, and the first row's
  // interval comes from the second row's time stamp unless it is given.
  ImuSample current;
  if (!reader.next(current)) {
    io::throw_input_error(imu_path, "", "no data rows after the header: nothing to compensate");
  }
  ImuSample next;
  bool have_next = reader.next(next);
  if (options.first_interval) {
    summary.first_interval = *options.first_interval;
  } else if (have_next) {
    summary.first_interval = next.t - current.t;  // the reader checked that it is positive
  } else {
    io::throw_input_error(imu_path, "line 2",
                      "a single data row and no sample rate (run.json \"rate_hz\"): the interval of the first "
                      "row is unknown");
  }
  summary.t_first = current.t;
  to_body(current, summary.first_interval);
  if (have_next) to_body(next, next.t - current.t);
  const bool with_extra = extra.any();
  ImuSample previous = current;
  bool have_previous = false;
  double dt = summary.first_interval;
  while (true) {
    if (with_extra) {
      // Central differences about this row (one-sided at the ends), as in the calibrator.
      SampleWindow window;
      window.dtheta = current.dtheta;
      window.dv = current.dv;
      window.dtheta_prev = have_previous ? previous.dtheta : current.dtheta;
      window.dv_prev = have_previous ? previous.dv : current.dv;
      window.dtheta_next = have_next ? next.dtheta : current.dtheta;
      window.dv_next = have_next ? next.dv : current.dv;
      window.dt = dt;
      window.span = (have_previous ? dt : 0.0) + (have_next ? next.t - current.t : 0.0);
      if (!(window.span > 0.0)) window.span = dt;  // a single row: both differences are zero
      const ImuParameters p = parameters_of(current);
      const CompensatedSample c = compensate_sample(p.gyro, p.accelerometer, extra, window);
      writer.write(ImuSample{current.t, c.dtheta_b, c.dv_b});
    } else {
      writer.write(compensated(parameters_of(current), current, dt));
    }
    ++summary.samples;
    summary.t_last = current.t;
    if (!have_next) break;
    dt = next.t - current.t;
    previous = current;
    have_previous = true;
    current = next;
    have_next = reader.next(next);
    if (have_next) to_body(next, next.t - current.t);
  }
  writer.flush();
  return summary;
}

}  // namespace sinscal::runs
