// Streaming data sources of the calibrator from the SPEC CSV files (ImuCsvReader /
// ReferenceCsvReader / GimbalReferenceCsvReader: every row checked). Each pass reads the file again (calibrate
// wraps them in a MemoizedSource, runs/memoized_source.hpp: a file within its bound is parsed once).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/imu_csv.hpp"
#include "sinscal/io/reference_csv.hpp"

namespace sinscal::runs {

/// Gaps bridged when the reader was told to accept them (TimeSeriesOptions::gap_tolerance = inf).
struct GapReport {
  std::size_t count = 0;        // intervals longer than 1.5 nominal intervals
  double first_gap_time = 0.0;  // [s] end of the first such interval
  double longest_gap = 0.0;     // [s]
};

/// A CSV file as a data source of the passes: Reader is ImuCsvReader, ReferenceCsvReader or
/// GimbalReferenceCsvReader, made by `open`. rewind() reads the rest of the file (every row is
/// checked in the first pass, whatever the calibrator reads) and opens it again: each pass parses
/// the text, and memory stays independent of the run length (the run manifest admits regular files
/// only, which read the same every time).
template <class Reader, class Sample>
class CsvPasses {
 public:
  explicit CsvPasses(std::function<std::unique_ptr<Reader>()> open) : open_(std::move(open)), reader_(open_()) {}
  /// The next sample of this pass; false at the end of the file.
  bool next(Sample& sample) {
    started_ = true;
    return reader_->next(sample);
  }
  void rewind() {
    if (!started_) return;  // nothing read yet
    Sample rest;
    while (reader_->next(rest)) {
    }
    reader_ = open_();
    started_ = false;
    first_pass_ = false;
  }
  const Reader& reader() const { return *reader_; }
  /// True until the first rewind() after reading.
  bool first_pass() const { return first_pass_; }

 private:
  std::function<std::unique_ptr<Reader>()> open_;
  std::unique_ptr<Reader> reader_;
  bool started_ = false;
  bool first_pass_ = true;
};

class CsvImuSource : public ImuSource {
 public:
  CsvImuSource(const std::string& path, io::TimeSeriesOptions options)
      : file_([path, options] { return std::make_unique<io::ImuCsvReader>(path, options); }) {}
  bool next(ImuSample& sample) override;
  void rewind() override { file_.rewind(); }
  /// The nominal interval of the file (after the first two rows).
  std::optional<double> nominal_interval() const { return nominal_; }
  const GapReport& gaps() const { return gaps_; }
  /// True if the file has the temp_c column (its header says so before any row is read).
  bool has_temperature_column() const { return file_.reader().has_temperature(); }
  /// The temperature column of the file (empty without one), complete after the first pass.
  const std::optional<io::TemperatureStats>& temperature() const { return temperature_; }

 private:
  CsvPasses<io::ImuCsvReader, ImuSample> file_;
  std::optional<io::TemperatureStats> temperature_;
  std::optional<double> nominal_;
  std::optional<double> previous_t_;
  GapReport gaps_;
};

class CsvReferenceSource : public ReferenceSource {
 public:
  CsvReferenceSource(const std::string& path, io::TimeSeriesOptions options)
      : file_([path, options] { return std::make_unique<io::ReferenceCsvReader>(path, options); }) {}
  bool next(ReferenceSample& sample) override { return file_.next(sample); }
  void rewind() override { file_.rewind(); }

 private:
  CsvPasses<io::ReferenceCsvReader, ReferenceSample> file_;
};

/// The gimbal-angle reference (GimbalReferenceCsvReader), converted to q_n_b.
class CsvGimbalReferenceSource : public ReferenceSource {
 public:
  CsvGimbalReferenceSource(const std::string& path, io::TimeSeriesOptions options, const TurntableGeometry& geometry)
      : file_([path, options, geometry] { return std::make_unique<io::GimbalReferenceCsvReader>(path, options, geometry); }) {}
  bool next(ReferenceSample& sample) override { return file_.next(sample); }
  void rewind() override { file_.rewind(); }

 private:
  CsvPasses<io::GimbalReferenceCsvReader, ReferenceSample> file_;
};

}  // namespace sinscal::runs
