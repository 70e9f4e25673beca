// `sinscal compensate`: an imu.csv passed through the exact inverse of the docs/formats.md section 2 model,
//   dtheta_b = compensate_increment(gyro, dtheta_meas, dt),  dv_b = compensate_increment(accel, dv_meas, dt)
// with dt from the time stamps, streamed row by row (memory independent of the run length). With
// real-data terms (a result's "real_data_terms") compensate_sample instead, with the
// neighbouring rows (one row read ahead; one-sided differences at the first and the last row).
// A file written in the IMU's own axes and units (the overload with a layout: run.json's imu_axes /
// imu_units) is converted row by row into b-axis increments first (imu_layout.hpp), the parameters
// (in the IMU's axes, as results are) mapped into b, and the output is b-axis rad and m/s
// increments: the default layout.
#pragma once

#include <optional>
#include <ostream>
#include <string>

#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/imu_layout.hpp"
#include "sinscal/io/temperature_coefficients_json.hpp"
#include "sinscal/mechanization/imu_extra_errors.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal::runs {

struct CompensationOptions {
  io::TimeSeriesOptions time;                  // checks of the input time column
  std::optional<double> first_interval;    // dt of the first row [s]; empty: the file's first interval
  // A result's first-order temperature coefficients (calibrate --terms temperature; the parameters
  // are then the values at its reference temperature): each row is compensated with the parameters
  // at its own temp_c (the file must have the column; default imu.csv layout only).
  std::optional<io::LinearTemperatureModel> temperature;
};

struct CompensationSummary {
  std::size_t samples = 0;
  double t_first = 0.0;          // [s]
  double t_last = 0.0;           // [s]
  double first_interval = 0.0;   // the dt used for the first row [s]
};

/// Reads imu_path (ImuCsvReader: every row checked), writes the compensated rows as imu.csv to
/// `out`. The first row's interval starts before the file does: it is options.first_interval, or
/// else the interval between the first two rows (a one-row file then is an InputError).
CompensationSummary compensate_imu_csv(const std::string& imu_path, const ImuParameters& parameters,
                                       std::ostream& out, const CompensationOptions& options = {});
/// The same with the real-data terms (identical to the above when extra.any() is false).
CompensationSummary compensate_imu_csv(const std::string& imu_path, const ImuParameters& parameters,
                                       const ImuExtraErrors& extra, std::ostream& out,
                                       const CompensationOptions& options = {});
/// The same for a file written in `layout` (parameters and extra terms in the IMU's own axes).
CompensationSummary compensate_imu_csv(const std::string& imu_path, const io::ImuLayout& layout,
                                       const ImuParameters& parameters, const ImuExtraErrors& extra,
                                       std::ostream& out, const CompensationOptions& options = {});

}  // namespace sinscal::runs
