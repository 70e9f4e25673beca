#include "sinscal/io/calibration_sources.hpp"

#include <array>
#include <cmath>

#include "sinscal/io/errors.hpp"

namespace sinscal::io {

// Spool records: plain doubles in native byte order (the spool never leaves this process).
void ImuRecord::pack(const ImuSample& s, double* r) {
  const std::array<double, size> v{s.t, s.dtheta.x(), s.dtheta.y(), s.dtheta.z(), s.dv.x(), s.dv.y(), s.dv.z()};
  std::copy(v.begin(), v.end(), r);
}
void ImuRecord::unpack(const double* r, ImuSample& s) {
  s.t = r[0];
  s.dtheta = Vector3(r[1], r[2], r[3]);
  s.dv = Vector3(r[4], r[5], r[6]);
}
void ReferenceRecord::pack(const ReferenceSample& s, double* r) {
  const std::array<double, size> v{s.t, s.q_n_b.w(), s.q_n_b.x(), s.q_n_b.y(), s.q_n_b.z()};
  std::copy(v.begin(), v.end(), r);
}
void ReferenceRecord::unpack(const double* r, ReferenceSample& s) {
  s.t = r[0];
  s.q_n_b = Quaternion(r[1], r[2], r[3], r[4]);
}

template <class Reader, class Sample, class Record>
SpooledCsv<Reader, Sample, Record>::SpooledCsv(std::string path, TimeSeriesOptions options)
    : path_(std::move(path)), csv_(std::make_unique<Reader>(path_, options)) {
  spool_ = std::tmpfile();
  if (spool_ == nullptr) throw_input_error(path_, "", "cannot create a temporary spool file for the passes");
  std::setvbuf(spool_, nullptr, _IOFBF, 1 << 20);
}

template <class Reader, class Sample, class Record>
SpooledCsv<Reader, Sample, Record>::SpooledCsv(std::string path, std::unique_ptr<Reader> reader)
    : path_(std::move(path)), csv_(std::move(reader)) {
  spool_ = std::tmpfile();
  if (spool_ == nullptr) throw_input_error(path_, "", "cannot create a temporary spool file for the passes");
  std::setvbuf(spool_, nullptr, _IOFBF, 1 << 20);
}

template <class Reader, class Sample, class Record>
SpooledCsv<Reader, Sample, Record>::~SpooledCsv() {
  if (spool_ != nullptr) std::fclose(spool_);
}

template <class Reader, class Sample, class Record>
bool SpooledCsv<Reader, Sample, Record>::next(Sample& s) {
  std::array<double, Record::size> r{};
  if (reading_spool_) {
    if (std::fread(r.data(), sizeof(double), Record::size, spool_) != Record::size) return false;
    Record::unpack(r.data(), s);
    return true;
  }
  if (!csv_) return false;
  if (!csv_->next(s)) {
    spool_complete_ = true;
    csv_.reset();
    return false;
  }
  started_ = true;
  Record::pack(s, r.data());
  if (std::fwrite(r.data(), sizeof(double), Record::size, spool_) != Record::size) {
    throw_input_error(path_, "", "cannot write the temporary spool file (disk full?)");
  }
  return true;
}

template <class Reader, class Sample, class Record>
void SpooledCsv<Reader, Sample, Record>::rewind() {
  if (!reading_spool_ && !started_) return;  // nothing read yet
  Sample s;
  while (!spool_complete_ && next(s)) {
  }
  std::fflush(spool_);
  std::rewind(spool_);
  reading_spool_ = true;
}

template class SpooledCsv<ImuCsvReader, ImuSample, ImuRecord>;
template class SpooledCsv<ReferenceCsvReader, ReferenceSample, ReferenceRecord>;
// The gimbal reader needs its geometry: only the members that take a made reader.
// (Spelt out as template-ids: explicit instantiation through a typedef is not standard C++.)
template SpooledCsv<GimbalReferenceCsvReader, ReferenceSample, ReferenceRecord>::SpooledCsv(
    std::string, std::unique_ptr<GimbalReferenceCsvReader>);
template SpooledCsv<GimbalReferenceCsvReader, ReferenceSample, ReferenceRecord>::~SpooledCsv();
template bool SpooledCsv<GimbalReferenceCsvReader, ReferenceSample, ReferenceRecord>::next(ReferenceSample&);
template void SpooledCsv<GimbalReferenceCsvReader, ReferenceSample, ReferenceRecord>::rewind();

bool CsvImuSource::next(ImuSample& s) {
  const bool reading_file = file_.reader() != nullptr;
  if (!file_.next(s)) return false;
  if (!reading_file) return true;  // replay from the spool: already checked
  if (!nominal_ && file_.reader() && file_.reader()->nominal_interval()) nominal_ = file_.reader()->nominal_interval();
  if (file_.reader() && file_.reader()->has_temperature()) temperature_ = file_.reader()->temperature();
  if (previous_t_ && nominal_) {
    const double dt = s.t - *previous_t_;
    if (dt > 1.5 * *nominal_) {
      if (gaps_.count == 0) gaps_.first_gap_time = s.t;
      ++gaps_.count;
      gaps_.longest_gap = std::max(gaps_.longest_gap, dt);
    }
  }
  previous_t_ = s.t;
  return true;
}

}  // namespace sinscal::io
