#include "sinscal/io/atomic_file.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "sinscal/io/errors.hpp"

namespace sinscal::io {

namespace {
std::string make_temporary_path(const std::string& path) {
  const std::filesystem::path target(path);
  const std::string name = "." + target.filename().string() + ".tmp." + std::to_string(::getpid());
  return (target.parent_path() / name).string();
}
}  // namespace

AtomicFileWriter::AtomicFileWriter(std::string path)
    : path_(std::move(path)), temporary_path_(make_temporary_path(path_)) {
  std::error_code ec;
  if (std::filesystem::is_directory(path_, ec)) {
    throw_input_error(path_, "", "cannot write output: it is a directory");
  }
  stream_.open(temporary_path_, std::ios::binary | std::ios::trunc);
  if (!stream_) {
    throw_input_error(path_, "", "cannot open output for writing (does the folder exist and is it writable?)");
  }
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!committed_) {
    stream_.close();
    std::remove(temporary_path_.c_str());
  }
}

void AtomicFileWriter::commit() {
  stream_.flush();
  if (!stream_) {
    throw_input_error(path_, "", "write error (disk full?)");
  }
  stream_.close();
  if (std::rename(temporary_path_.c_str(), path_.c_str()) != 0) {
    throw_input_error(path_, "", "cannot rename temporary output into place");
  }
  committed_ = true;
}

void write_file_atomically(const std::string& path, const std::string& content) {
  AtomicFileWriter writer(path);
  writer.stream() << content;
  writer.commit();
}

void write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::unique_ptr<AtomicFileWriter>> writers;
  for (const auto& file : files) writers.push_back(std::make_unique<AtomicFileWriter>(file.first));
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::ofstream& stream = writers[i]->stream();
    stream << files[i].second;
    stream.flush();
    if (!stream) throw_input_error(files[i].first, "", "write error (disk full?)");
  }
  for (const auto& writer : writers) writer->commit();
}

bool prepare_output_folder(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(dir, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) {
      throw_input_error(dir, "", "cannot write the output folder: it exists and is not a folder");
    }
    return false;
  }
  fs::create_directories(dir, ec);
  if (ec) {
    throw_input_error(dir, "", "cannot create the output folder (" + ec.message() + ")");
  }
  return true;
}

}  // namespace sinscal::io
