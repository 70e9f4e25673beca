#include "shipped_files.hpp"

#include <dlfcn.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace sinscal::cli {

namespace fs = std::filesystem;

namespace {

// The file this function's code was loaded from: the executable, or the Python module's shared object.
fs::path own_binary() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&own_binary), &info) == 0 || info.dli_fname == nullptr) return {};
  std::error_code ec;
#ifdef __linux__
  // dladdr names the executable by its argv[0] (glibc: the main program's link map has no name), a
  // bare "sinscal" when the shell found it on PATH: the kernel's link to the running executable is
  // exact (proc(5), /proc/self/exe). A shared object (the Python module) has its path.
  if (std::strcmp(info.dli_fname, program_invocation_name) == 0 || std::strchr(info.dli_fname, '/') == nullptr) {
    const fs::path executable = fs::canonical(fs::path("/proc/self/exe"), ec);
    if (!ec) return executable;
  }
#endif
  const fs::path path = fs::canonical(fs::path(info.dli_fname), ec);
  return ec ? fs::path() : path;
}

}  // namespace

std::vector<std::string> shipped_data_folders() {
  // Up to four levels: bin/sinscal -> PREFIX, lib/python3/dist-packages/sinscal/_sinscal.so -> PREFIX.
  constexpr int kMaxLevelsUp = 4;
  std::vector<std::string> folders;
  const fs::path binary = own_binary();
  if (binary.empty()) return folders;
  std::error_code ec;
  fs::path prefix = binary.parent_path();
  for (int level = 0; level < kMaxLevelsUp && !prefix.empty(); ++level) {
    prefix = prefix.parent_path();
    const fs::path share = prefix / "share" / "sinscal";
    if (fs::is_directory(share, ec)) {
      folders.push_back(share.string());
      break;
    }
  }
  // The binary where the build put it (not an installed copy, wherever that is).
  const fs::path build_folder = fs::weakly_canonical(fs::path(SINSCAL_BUILD_BINARY_DIR), ec);
  if (!ec && binary.parent_path() == build_folder) folders.push_back(SINSCAL_SOURCE_DATA_DIR);
  return folders;
}

std::string resolve_shipped_file(const std::string& name, const std::string& kind) {
  std::error_code ec;
  // An existing file wins; a folder of that name (e.g. a run simulated with --out short) does not.
  if (name.empty() || (fs::exists(fs::path(name), ec) && !fs::is_directory(fs::path(name), ec))) return name;
  if (fs::path(name).has_parent_path()) return name;  // a path, not a short name
  for (const std::string& folder : shipped_data_folders()) {
    for (const std::string& file : {name + ".json", name}) {
      const fs::path candidate = fs::path(folder) / kind / file;
      if (fs::is_regular_file(candidate, ec)) return candidate.string();
    }
  }
  return name;
}

}  // namespace sinscal::cli
