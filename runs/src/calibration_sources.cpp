#include "sinscal/runs/calibration_sources.hpp"

#include <algorithm>

namespace sinscal::runs {

bool CsvImuSource::next(ImuSample& s) {
  if (!file_.next(s)) return false;
  if (!file_.first_pass()) return true;  // the file's properties are those of the first pass
  const io::ImuCsvReader& reader = file_.reader();
  if (!nominal_ && reader.nominal_interval()) nominal_ = reader.nominal_interval();
  if (reader.has_temperature()) temperature_ = reader.temperature();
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

}  // namespace sinscal::runs
