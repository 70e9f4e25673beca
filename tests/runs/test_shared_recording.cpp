// SharedRecording (runs/shared_recording.hpp): readers at their own positions get the samples
// appended, bit for bit, while the writer is still appending (a writer thread, two readers); a
// recording beyond its bound is abandoned and its readers get RecordingAbandoned.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

#include "imu_test_sources.hpp"
#include "sinscal/runs/shared_recording.hpp"

using namespace sinscal;
using namespace sinscal::runs;
using namespace sinscal::test;

namespace {
// More than two reader blocks and not a multiple of the writer's chunk: partial blocks at the end.
constexpr std::size_t kSamples = 10000;
constexpr std::size_t kWriterChunk = 333;

// Appends `samples` in chunks of kWriterChunk, then finishes.
void write_all(SharedImuRecording& recording, const std::vector<ImuSample>& samples) {
  for (std::size_t k = 0; k < samples.size(); k += kWriterChunk) {
    const std::size_t count = std::min(kWriterChunk, samples.size() - k);
    if (!recording.append(samples.data() + k, count)) return;
  }
  recording.finish();
}

// Reads the pass; true if it gives `samples` in order and ends where they end.
bool reads_all(ImuSource& source, const std::vector<ImuSample>& samples) {
  ImuSample s;
  for (const ImuSample& expected : samples) {
    if (!source.next(s) || !same_sample(s, expected)) return false;
  }
  return !source.next(s);
}
}  // namespace

TEST_CASE("shared recording: two readers read the samples while the writer appends them", "[recording]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  SharedImuRecording recording(kSamples);
  SharedImuReader first(recording);
  SharedImuReader second(recording);
  bool first_ok = false;
  // The first reader starts before the writer: it waits for every block.
  std::thread reader([&] { first_ok = reads_all(first, samples); });
  std::thread writer([&] { write_all(recording, samples); });
  writer.join();
  reader.join();
  CHECK(first_ok);
  CHECK(reads_all(second, samples));
  // A rewind reads them again from the first.
  second.rewind();
  CHECK(reads_all(second, samples));
  first.rewind();
  ImuSample s;
  REQUIRE(first.next(s));
  CHECK(same_sample(s, samples[0]));
}

TEST_CASE("shared recording: beyond its bound the recording is abandoned and its readers are told", "[recording]") {
  const std::vector<ImuSample> samples = numbered_samples(kSamples);
  SharedImuRecording recording(kSamples - 1);
  SharedImuReader reader(recording);
  bool abandoned = false;
  std::thread consumer([&] {
    ImuSample s;
    try {
      while (reader.next(s)) {
      }
    } catch (const RecordingAbandoned&) {
      abandoned = true;
    }
  });
  write_all(recording, samples);
  consumer.join();
  CHECK(recording.abandoned());
  CHECK(abandoned);
  // Appends after that are refused.
  CHECK_FALSE(recording.append(samples.data(), 1));
}

TEST_CASE("shared recording: an empty recording ends at once", "[recording]") {
  SharedImuRecording recording(kSamples);
  recording.finish();
  SharedImuReader reader(recording);
  ImuSample s;
  CHECK_FALSE(reader.next(s));
  CHECK_FALSE(reader.next(s));
}
