#include "geometry/files.h"

#include <fstream>
#include <system_error>
#include <unistd.h>

namespace sb {

namespace fs = std::filesystem;

FileError::FileError(const fs::path& path, const std::string& problem)
    : std::runtime_error(path.string() + ": " + problem), path_(path) {}

namespace {
fs::path sibling_temp(const fs::path& target, const char* tag) {
  fs::path t = target;
  t += std::string(".") + tag + "-" + std::to_string(::getpid());
  return t;
}
}  // namespace

void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write,
                           bool binary) {
  const fs::path tmp = sibling_temp(path, "partial");
  try {
    {
      std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
      if (!out) throw FileError(path, "cannot open for writing (does the directory exist?)");
      write(out);
      out.flush();
      if (!out) throw FileError(path, "write failed (disk full?)");
    }
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void write_directory_atomically(const fs::path& dir,
                                const std::function<void(const fs::path&)>& fill) {
  const fs::path tmp = sibling_temp(dir, "partial");
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    if (dir.has_parent_path()) fs::create_directories(dir.parent_path());
    fs::create_directories(tmp);
    fill(tmp);
    const fs::path old = sibling_temp(dir, "old");
    fs::remove_all(old, ec);
    if (fs::exists(dir)) fs::rename(dir, old);
    fs::rename(tmp, dir);
    fs::remove_all(old, ec);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace sb
