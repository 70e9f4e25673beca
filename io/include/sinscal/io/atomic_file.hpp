// Outputs are written atomically: to a temporary file in the same folder, flushed, then renamed over
// the target, so a reader never sees a half-written file and a failure leaves nothing behind.
#pragma once

#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace sinscal::io {

/// Makes the output folder `dir` (and its parents) if missing; true if it was made (a caller that
/// fails later removes it). Throws InputError naming `dir` if it exists and is not a folder, or
/// cannot be made.
bool prepare_output_folder(const std::string& dir);

/// Writes `content` to `path` atomically (throws InputError naming the path on failure).
void write_file_atomically(const std::string& path, const std::string& content);

/// Writes each (path, content) atomically, every file opened and written before the first is
/// renamed into place: an unwritable path or a full disk leaves none of them behind.
void write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files);

/// A file being written: stream into it, then commit() renames it into place. Destroyed without
/// commit() (an exception on the way), the temporary file is removed.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::string path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  std::ofstream& stream() { return stream_; }
  /// Flushes, checks for write errors, renames to the final path.
  void commit();
  const std::string& path() const { return path_; }
  const std::string& temporary_path() const { return temporary_path_; }

 private:
  std::string path_;
  std::string temporary_path_;
  std::ofstream stream_;
  bool committed_ = false;
};

}  // namespace sinscal::io
