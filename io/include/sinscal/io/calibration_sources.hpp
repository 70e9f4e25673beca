// Streaming data sources of the calibrator from the SPEC CSV files.
//
// The first pass parses the CSV (ImuCsvReader / ReferenceCsvReader: every row checked) and spools
// the parsed samples into an anonymous temporary binary file; later passes read the spool, so the
// text is parsed once while memory stays independent of the run length.
#pragma once

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/reference_csv.hpp"

namespace sinscal::io {

/// Gaps bridged when the reader was told to accept them (TimeSeriesOptions::gap_tolerance = inf).
struct GapReport {
  std::size_t count = 0;        // intervals longer than 1.5 nominal intervals
  double first_gap_time = 0.0;  // [s] end of the first such interval
  double longest_gap = 0.0;     // [s]
};

/// A CSV file read once and replayed from a binary spool: Reader is ImuCsvReader or
/// ReferenceCsvReader, Sample its sample type, Record packs a sample into doubles and back.
template <class Reader, class Sample, class Record>
class SpooledCsv {
 public:
  SpooledCsv(std::string path, TimeSeriesOptions options);
  /// With a reader made by the caller (readers that need more than the time options).
  SpooledCsv(std::string path, std::unique_ptr<Reader> reader);
  ~SpooledCsv();
  SpooledCsv(const SpooledCsv&) = delete;
  SpooledCsv& operator=(const SpooledCsv&) = delete;

  /// Next sample (from the file on the first pass, from the spool afterwards).
  bool next(Sample& sample);
  /// Finishes the file if it was not read to the end (every row is still checked), then replays.
  void rewind();
  /// The CSV reader while the file is being read (null afterwards).
  const Reader* reader() const { return csv_.get(); }

 private:
  std::string path_;
  std::unique_ptr<Reader> csv_;
  std::FILE* spool_ = nullptr;
  bool spool_complete_ = false;
  bool reading_spool_ = false;
  bool started_ = false;
};

struct ImuRecord {
  static constexpr std::size_t size = 7;
  static void pack(const ImuSample& s, double* r);
  static void unpack(const double* r, ImuSample& s);
};
struct ReferenceRecord {
  static constexpr std::size_t size = 5;
  static void pack(const ReferenceSample& s, double* r);
  static void unpack(const double* r, ReferenceSample& s);
};

class CsvImuSource : public ImuSource {
 public:
  CsvImuSource(std::string path, TimeSeriesOptions options) : file_(std::move(path), options) {}
  bool next(ImuSample& sample) override;
  void rewind() override { file_.rewind(); }
  /// The nominal interval of the file (after the first two rows).
  std::optional<double> nominal_interval() const { return nominal_; }
  const GapReport& gaps() const { return gaps_; }
  /// The temperature column of the file (empty without one), complete after the first pass.
  const std::optional<TemperatureStats>& temperature() const { return temperature_; }

 private:
  SpooledCsv<ImuCsvReader, ImuSample, ImuRecord> file_;
  std::optional<TemperatureStats> temperature_;
  std::optional<double> nominal_;
  std::optional<double> previous_t_;
  GapReport gaps_;
};

class CsvReferenceSource : public ReferenceSource {
 public:
  CsvReferenceSource(std::string path, TimeSeriesOptions options) : file_(std::move(path), options) {}
  bool next(ReferenceSample& sample) override { return file_.next(sample); }
  void rewind() override { file_.rewind(); }

 private:
  SpooledCsv<ReferenceCsvReader, ReferenceSample, ReferenceRecord> file_;
};

/// The gimbal-angle reference (GimbalReferenceCsvReader), converted to q_n_b on the first pass.
class CsvGimbalReferenceSource : public ReferenceSource {
 public:
  CsvGimbalReferenceSource(std::string path, TimeSeriesOptions options, const TurntableGeometry& geometry)
      : file_(path, std::make_unique<GimbalReferenceCsvReader>(path, options, geometry)) {}
  bool next(ReferenceSample& sample) override { return file_.next(sample); }
  void rewind() override { file_.rewind(); }

 private:
  SpooledCsv<GimbalReferenceCsvReader, ReferenceSample, ReferenceRecord> file_;
};

}  // namespace sinscal::io
