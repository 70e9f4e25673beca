#include "sinscal/io/compensate.hpp"

#include "sinscal/io/errors.hpp"

namespace sinscal::io {

namespace {
ImuSample compensated(const ImuParameters& parameters, const ImuSample& raw, double dt) {
  ImuSample out;
  out.t = raw.t;
  out.dtheta = compensate_increment(parameters.gyro, raw.dtheta, dt);
  out.dv = compensate_increment(parameters.accelerometer, raw.dv, dt);
  return out;
}
}  // namespace

CompensationSummary compensate_imu_csv(const std::string& imu_path, const ImuParameters& parameters,
                                       std::ostream& out, const CompensationOptions& options) {
  if (options.first_interval && !(*options.first_interval > 0.0)) {
    throw std::invalid_argument("compensate_imu_csv: the first interval must be positive");
  }
  ImuCsvReader reader(imu_path, options.time);
  ImuCsvWriter writer(out);
  CompensationSummary summary;
  ImuSample first;
  if (!reader.next(first)) {
    throw_input_error(imu_path, "", "no data rows after the header: nothing to compensate");
  }
  ImuSample sample;
  const bool second = reader.next(sample);
  if (options.first_interval) {
    summary.first_interval = *options.first_interval;
  } else if (second) {
    summary.first_interval = sample.t - first.t;  // the reader checked that it is positive
  } else {
    throw_input_error(imu_path, "line 2",
                      "a single data row and no sample rate (run.json \"rate_hz\"): the interval of the first "
                      "row is unknown");
  }
  writer.write(compensated(parameters, first, summary.first_interval));
  summary.samples = 1;
  summary.t_first = first.t;
  summary.t_last = first.t;
  if (second) {
    double t_previous = first.t;
    do {
      writer.write(compensated(parameters, sample, sample.t - t_previous));
      t_previous = sample.t;
      ++summary.samples;
    } while (reader.next(sample));
    summary.t_last = t_previous;
  }
  writer.flush();
  return summary;
}

CompensationSummary compensate_imu_csv(const std::string& imu_path, const ImuParameters& parameters,
                                       const ImuExtraErrors& extra, std::ostream& out,
                                       const CompensationOptions& options) {
  if (!extra.any()) return compensate_imu_csv(imu_path, parameters, out, options);
  if (options.first_interval && !(*options.first_interval > 0.0)) {
    throw std::invalid_argument("compensate_imu_csv: the first interval must be positive");
  }
  ImuCsvReader reader(imu_path, options.time);
  ImuCsvWriter writer(out);
  CompensationSummary summary;
  ImuSample current;
  if (!reader.next(current)) {
    throw_input_error(imu_path, "", "no data rows after the header: nothing to compensate");
  }
  ImuSample next;
  bool have_next = reader.next(next);
  if (options.first_interval) {
    summary.first_interval = *options.first_interval;
  } else if (have_next) {
    summary.first_interval = next.t - current.t;
  } else {
    throw_input_error(imu_path, "line 2",
                      "a single data row and no sample rate (run.json \"rate_hz\"): the interval of the first "
                      "row is unknown");
  }
  summary.t_first = current.t;
  ImuSample previous = current;
  bool have_previous = false;
  double dt = summary.first_interval;
  while (true) {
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
    const CompensatedSample c = compensate_sample(parameters.gyro, parameters.accelerometer, extra, window);
    writer.write(ImuSample{current.t, c.dtheta_b, c.dv_b});
    ++summary.samples;
    summary.t_last = current.t;
    if (!have_next) break;
    dt = next.t - current.t;
    previous = current;
    have_previous = true;
    current = next;
    have_next = reader.next(next);
  }
  writer.flush();
  return summary;
}

}  // namespace sinscal::io
