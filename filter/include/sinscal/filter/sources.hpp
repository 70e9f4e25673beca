// The data sources of a calibration: rewindable streams of IMU samples and of reference attitudes
// (runs/calibration_sources.hpp reads the CSV files into them; vector_sources.hpp holds them in memory).
#pragma once

#include "sinscal/mechanization/imu_sample.hpp"

namespace sinscal {

/// A rewindable stream of IMU samples (runs/calibration_sources.hpp reads CSV files into it).
class ImuSource {
 public:
  virtual ~ImuSource() = default;
  /// Next sample; false at the end of the data.
  virtual bool next(ImuSample& sample) = 0;
  /// Back to the first sample (for the next pass).
  virtual void rewind() = 0;
};

/// A rewindable stream of reference attitudes, in increasing time.
class ReferenceSource {
 public:
  virtual ~ReferenceSource() = default;
  virtual bool next(ReferenceSample& sample) = 0;
  virtual void rewind() = 0;
};

}  // namespace sinscal
