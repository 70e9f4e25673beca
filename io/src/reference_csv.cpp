#include "sinscal/io/reference_csv.hpp"

#include <cmath>
#include <sstream>

#include "sinscal/mechanization/units.hpp"

namespace sinscal::io {

ReferenceCsvReader::ReferenceCsvReader(const std::string& path, TimeSeriesOptions options)
    : reader_(path, kReferenceCsvHeader, {"t", "qw", "qx", "qy", "qz"}), checker_(options) {}

bool ReferenceCsvReader::next(ReferenceSample& sample) {
  double v[5];
  if (!reader_.next_row(v)) return false;
  checker_.check(reader_, v[0]);
  const Quaternion q(v[1], v[2], v[3], v[4]);
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > kReferenceQuaternionTolerance) {
    std::ostringstream what;
    what.precision(12);
    what << "expected a unit quaternion (|q| = 1 within " << kReferenceQuaternionTolerance << "), got |q| = " << norm;
    reader_.fail(what.str());
  }
  sample.t = v[0];
  sample.q_n_b = q.normalized();
  return true;
}

void ReferenceCsvWriter::write(const ReferenceSample& s) {
  const double v[5] = {s.t, s.q_n_b.w(), s.q_n_b.x(), s.q_n_b.y(), s.q_n_b.z()};
  writer_.write_row(v, 5);
}

GimbalReferenceCsvReader::GimbalReferenceCsvReader(const std::string& path, TimeSeriesOptions options,
                                                   const TurntableGeometry& geometry)
    : reader_(path, {CsvLayout{kGimbalCsvHeader, {"t", "outer", "middle", "inner"}},
                     CsvLayout{kGimbalDegCsvHeader, {"t", "outer_deg", "middle_deg", "inner_deg"}}}),
      checker_(options),
      geometry_(geometry) {}

bool GimbalReferenceCsvReader::next(ReferenceSample& sample) {
  double v[4];
  if (!reader_.next_row(v)) return false;
  checker_.check(reader_, v[0]);
  const bool degrees = reader_.layout() == 1;
  const double unit = degrees ? units::kDeg : 1.0;
  for (int axis = 0; axis < 3; ++axis) {
    // A multi-turn axis counts on, but an angle beyond kMaxGimbalAngleRad is no table's (1e200 rad
    // made the attitude NaN: found by fuzzing).
    if (!(std::abs(v[axis + 1] * unit) <= kMaxGimbalAngleRad)) {
      std::ostringstream what;
      what.precision(12);
      what << "column " << axis + 2 << " (" << reader_.column_name(axis + 1) << "): expected a gimbal angle within +-"
           << (degrees ? kMaxGimbalAngleRad / units::kDeg : kMaxGimbalAngleRad) << (degrees ? " deg" : " rad") << ", got "
           << v[axis + 1];
      reader_.fail(what.str());
    }
  }
  angles_ = GimbalAngles(v[1], v[2], v[3]) * unit;
  sample.t = v[0];
  sample.q_n_b = Quaternion(gimbal_to_C_n_b(geometry_, angles_)).normalized();
  if (sample.q_n_b.w() < 0.0) sample.q_n_b.coeffs() = -sample.q_n_b.coeffs();
  return true;
}

void GimbalReferenceCsvWriter::write(double t, const GimbalAngles& angles) {
  const double v[4] = {t, angles(0), angles(1), angles(2)};
  writer_.write_row(v, 4);
}

}  // namespace sinscal::io
