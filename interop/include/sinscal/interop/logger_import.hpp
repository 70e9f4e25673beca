// `sinscal import` of what real IMU loggers write (docs/reference_formats.md "Real loggers"):
//
//   imu_tk ACC GYRO  imu_tk's ASCII pair (Tedaldi et al. 2014's test data, bin/test_data/xsens_*.mat):
//                    one row per sample `t x y z`, separated by spaces or tabs, the accelerometer and
//                    the gyro in separate files with the same time stamps (a host clock: jitter is
//                    accepted, docs/formats.md "Gaps and clock jitter"). Raw ADC counts: converted
//                    with the count weights and zeros, rate = (count - count_zero) * count_weight,
//                    integrated over each row's own interval (the first row: the nominal interval),
//                    or written as counts (keep_counts: the manifest says so, io/imu_layout.hpp).
//   imucal CSV       imucal's session CSV (mad-lab-fau/imucal, example_ferraris_session.csv): a header
//                    naming a sample-index column (n_samples or samples) and acc_x..acc_z [m/s^2],
//                    gyr_x..gyr_z [deg/s], in any order, other columns ignored; t = index / rate_hz.
//                    A jump of the index is a gap (allow_gaps: kept, the row integrated over it).
//   rosbag BAG       a ROS 1 bag (format 2.0; wiki.ros.org/Bags/Format/2.0): records of a header
//                    (name=value fields, each prefixed by its length) and data, both length-prefixed
//                    little-endian; connection records (op 0x07) name each topic's type, message data
//                    records (op 0x02) hold the serialised messages, chunks (op 0x05) hold both, only
//                    uncompressed ones are read ("none"; `rosbag decompress` makes any bag so).
//                    sensor_msgs/Imu serialised: Header (uint32 seq, uint32 sec, uint32 nsec, string
//                    frame_id), orientation (4 float64), 9 float64, angular_velocity (3 float64),
//                    9 float64, linear_acceleration (3 float64), 9 float64 (ROS message serialisation).
//   psins-imu FILE   PSINS's compact text SIMU file (PSINS imufile.m): `%` header lines, three lines
//                    [pitch roll yaw (deg) VE VN VU], [lat lon (deg) h (m) t0 (s) interval (ms) g],
//                    [gf_x gf_y gf_z (arcsec) af_x af_y af_z (ug*s, ug = 1e-6 g of the file)], then
//                    integer pulse counts of the six increments a row (a seventh column: the time
//                    dither in microseconds); t_k = t0 + k ts (+ the dither's running sum).
// Every rejection is an io::InputError naming the file and the line. Memory grows with the file
// (these files are minutes long); each import writes imu.csv rows (header first) to the stream.
#pragma once

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>

#include "sinscal/mechanization/imu_sample.hpp"

namespace sinscal::interop {

/// What an import wrote.
struct LoggerImportSummary {
  std::size_t rows = 0;
  double t_first = 0.0;           // [s]
  double t_last = 0.0;            // [s]
  double nominal_interval = 0.0;  // [s] the given rate's, else the median of the file's steps
  std::size_t jitter_steps = 0;   // steps off the nominal by more than kJitterReported (clock jitter)
  double shortest_step = 0.0;     // [s]
  double longest_step = 0.0;      // [s]
  std::size_t gaps = 0;           // steps beyond the gap rule (allow_gaps only)
};

/// Steps off the nominal by more than this fraction are counted as jitter in the summary [-]
/// (time stamps written with 5 or more digits: 1e-5 s of 1e-2 s rounding).
inline constexpr double kJitterReported = 1e-3;

/// Raw ADC counts to SI rates: rate = (count - zero) * weight.
struct CountConversion {
  double gyro_weight = 0.0;                      // [rad/s per count]; 0: not given
  double accel_weight = 0.0;                     // [m/s^2 per count]; 0: not given
  Vector3 gyro_zero = Vector3::Zero();           // [counts]
  Vector3 accel_zero = Vector3::Zero();          // [counts]
};

struct ImuTkImportOptions {
  std::optional<double> rate_hz;  // nominal rate; empty: the median step of the file
  CountConversion counts;         // the weights are required unless keep_counts
  bool keep_counts = false;       // write the counts themselves (the manifest carries the weights)
  bool allow_gaps = false;        // a step beyond the gap rule is kept (counted), not an error
};

/// imu_tk ACC GYRO into imu.csv rows: increments in rad and m/s, or the counts (keep_counts).
LoggerImportSummary import_imu_tk(const std::string& acc_path, const std::string& gyro_path,
                                  const ImuTkImportOptions& options, std::ostream& out);

struct ImucalImportOptions {
  double rate_hz = 0.0;     // required: imucal's CSV has a sample index, no time
  bool allow_gaps = false;  // an index jump is kept (counted), not an error
};

/// imucal's session CSV into imu.csv rows (rad, m/s increments).
LoggerImportSummary import_imucal(const std::string& path, const ImucalImportOptions& options, std::ostream& out);

/// The header of a PSINS .imu file.
struct PsinsImuHeader {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double height_m = 0.0;
  double t0 = 0.0;        // [s]
  double interval = 0.0;  // [s]
  double gravity = 0.0;   // [m/s^2] the g of the file's ug
  Vector3 gyro_weight = Vector3::Zero();   // [rad per count]
  Vector3 accel_weight = Vector3::Zero();  // [m/s per count]
};

/// PSINS's .imu text file into imu.csv rows (rad, m/s increments); `header` receives its header.
LoggerImportSummary import_psins_imu_file(const std::string& path, std::ostream& out, PsinsImuHeader& header);

struct RosbagImportOptions {
  std::string topic;              // the sensor_msgs/Imu topic (required)
  std::optional<double> rate_hz;  // nominal rate; empty: the median step of the stamps
  bool allow_gaps = false;
};

/// A ROS 1 bag (format 2.0, uncompressed chunks) of sensor_msgs/Imu on options.topic into imu.csv
/// rows: t the messages' header stamps, the angular velocity [rad/s] and linear acceleration
/// [m/s^2] integrated over each row's own interval. Errors name the bag and the record (its byte
/// offset); a compressed chunk, another message type or no message on the topic is an error.
LoggerImportSummary import_rosbag(const std::string& path, const RosbagImportOptions& options, std::ostream& out);

}  // namespace sinscal::interop
