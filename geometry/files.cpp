#include "geometry/files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

namespace sb {

namespace fs = std::filesystem;

FileError::FileError(const fs::path& path, const std::string& problem)
    : std::runtime_error(path.string() + ": " + problem), path_(path) {}

std::ifstream open_for_reading(const fs::path& path, const std::string& missing) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, missing);
  if (fs::is_directory(path, ec)) throw FileError(path, "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot be opened for reading");
  return in;
}

void check_location_for_writing(const fs::path& path) {
  std::error_code ec;
  // The nearest part of the path that exists must be a directory for anything to be made
  // under it; a file there fails deep inside std::filesystem with "Not a directory".
  for (fs::path above = path.parent_path(); !above.empty(); above = above.parent_path()) {
    const fs::file_status status = fs::status(above, ec);
    if (fs::exists(status)) {
      if (!fs::is_directory(status))
        throw FileError(path, "cannot be made: " + above.string() + " is a file, not a directory (choose another path)");
      return;
    }
    if (above == above.parent_path()) return;
  }
}

void check_file_destination(const fs::path& path) {
  check_location_for_writing(path);
  if (std::error_code ec; fs::is_directory(path, ec)) throw FileError(path, "is a directory: give the name of a file to write");
}

void make_directories(const fs::path& dir) {
  check_location_for_writing(dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw FileError(dir, "exists and is not a directory: choose another --out");
  fs::create_directories(dir);
}

namespace {
fs::path sibling_temp(const fs::path& target, const char* tag) {
  fs::path t = target;
  t += std::string(".") + tag + "-" + std::to_string(::getpid());
  return t;
}
}  // namespace

void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write,
                           bool binary) {
  check_file_destination(path);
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

void check_product_directory(const fs::path& dir, const ProductKind& kind, bool force) {
  if (dir.empty() || dir.string().find_first_not_of(" \t\n") == std::string::npos)
    throw FileError(dir, "an empty path is no " + kind.name + " directory: give --out a directory");
  check_location_for_writing(dir);
  std::error_code ec;
  const fs::file_status status = fs::status(dir, ec);
  if (!fs::exists(status)) return;
  if (!fs::is_directory(status)) throw FileError(dir, "exists and is not a directory: choose another --out");
  if (fs::is_empty(dir, ec) || force || (kind.recognises && kind.recognises(dir))) return;
  throw FileError(dir, "is not empty and holds no " + kind.name + " (no " + kind.manifest +
                           "): refusing to replace it. Choose another --out, or pass --force to replace only the " +
                           kind.name + "'s own files in it");
}

void install_product_directory(const fs::path& staging, const fs::path& dir, const ProductKind& kind, bool force) {
  check_product_directory(dir, kind, force);
  if (!fs::exists(dir)) {
    if (dir.has_parent_path()) make_directories(dir.parent_path());
    fs::rename(staging, dir);
    return;
  }
  std::vector<fs::path> written;
  for (const auto& e : fs::directory_iterator(staging)) written.push_back(e.path().filename());
  fs::remove(dir / kind.manifest);
  for (const std::string& name : kind.entries) fs::remove_all(dir / name);
  for (const fs::path& name : written) fs::remove_all(dir / name);
  for (const fs::path& name : written)
    if (name != kind.manifest) fs::rename(staging / name, dir / name);
  if (fs::exists(staging / kind.manifest)) fs::rename(staging / kind.manifest, dir / kind.manifest);
  fs::remove_all(staging);
}

DirectoryLock::DirectoryLock(const fs::path& dir) {
  make_directories(dir);
  fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd_ < 0) throw FileError(dir, std::string("cannot be opened to lock it: ") + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    if (error == EWOULDBLOCK)
      throw FileError(dir, "is being written by another stickbend run right now: wait for it, or choose another --out");
    throw FileError(dir, std::string("cannot be locked: ") + std::strerror(error));
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the lock
}

void write_directory_atomically(const fs::path& dir, const ProductKind& kind, bool force,
                                const std::function<void(const fs::path&)>& fill) {
  check_product_directory(dir, kind, force);
  const fs::path tmp = sibling_temp(dir, "partial");
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    make_directories(tmp);
    fill(tmp);
    install_product_directory(tmp, dir, kind, force);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace sb
