// Reader and writer of the turntable reference attitude (docs/formats.md section 4, reference.csv), header
// exactly `t,qw,qx,qy,qz`: q_n_b at time t, Hamilton, scalar first, at the IMU rate or slower.
// Same engine and the same checks as imu_csv.hpp, plus: |q| must be 1 within
// kReferenceQuaternionTolerance (the quaternion is normalised on reading).
#pragma once

#include <ostream>
#include <string>

#include "sinscal/io/imu_csv.hpp"
#include "sinscal/mechanization/imu_sample.hpp"
#include "sinscal/mechanization/turntable_geometry.hpp"

namespace sinscal::io {

inline constexpr const char* kReferenceCsvHeader = "t,qw,qx,qy,qz";
/// Allowed | |q| - 1 | of a reference row (7 significant digits typed by a turntable controller).
inline constexpr double kReferenceQuaternionTolerance = 1e-6;

class ReferenceCsvReader {
 public:
  explicit ReferenceCsvReader(const std::string& path, TimeSeriesOptions options = {});
  bool next(ReferenceSample& sample);
  std::size_t line() const { return reader_.line(); }
  const std::string& path() const { return reader_.path(); }
  std::optional<double> nominal_interval() const { return checker_.nominal_interval(); }

 private:
  NumericCsvReader reader_;
  TimeSeriesChecker checker_;
};

class ReferenceCsvWriter {
 public:
  explicit ReferenceCsvWriter(std::ostream& out) : writer_(out, kReferenceCsvHeader) {}
  void write(const ReferenceSample& sample);
  void flush() { writer_.flush(); }
  std::size_t rows() const { return writer_.rows(); }

 private:
  NumericCsvWriter writer_;
};

// Gimbal-angle reference (docs/reference_formats.md): the angles of the turntable's outer,
// middle and inner axes as the table reports them, header exactly one of
//   t,outer,middle,inner                    [s, rad, rad, rad]
//   t,outer_deg,middle_deg,inner_deg        [s, deg, deg, deg]
// converted on reading to q_n_b with the turntable geometry (turntable_geometry.hpp; qw >= 0).
inline constexpr const char* kGimbalCsvHeader = "t,outer,middle,inner";
inline constexpr const char* kGimbalDegCsvHeader = "t,outer_deg,middle_deg,inner_deg";
/// Accepted |gimbal angle| [rad]: ~160,000 turns of a continuously counting axis; sin/cos keep
/// 1e-10 rad there. Larger values are rejected (InputError naming the column).
inline constexpr double kMaxGimbalAngleRad = 1e6;

class GimbalReferenceCsvReader {
 public:
  GimbalReferenceCsvReader(const std::string& path, TimeSeriesOptions options, const TurntableGeometry& geometry);
  bool next(ReferenceSample& sample);
  std::size_t line() const { return reader_.line(); }
  const std::string& path() const { return reader_.path(); }
  std::optional<double> nominal_interval() const { return checker_.nominal_interval(); }
  /// The angles of the last row read, in rad.
  const GimbalAngles& angles() const { return angles_; }

 private:
  NumericCsvReader reader_;
  TimeSeriesChecker checker_;
  TurntableGeometry geometry_;
  GimbalAngles angles_ = GimbalAngles::Zero();
};

/// Writes t,outer,middle,inner [rad] rows.
class GimbalReferenceCsvWriter {
 public:
  explicit GimbalReferenceCsvWriter(std::ostream& out) : writer_(out, kGimbalCsvHeader) {}
  void write(double t, const GimbalAngles& angles);
  void flush() { writer_.flush(); }
  std::size_t rows() const { return writer_.rows(); }

 private:
  NumericCsvWriter writer_;
};

}  // namespace sinscal::io
