// File errors and atomic writes: an interrupted run never leaves a half-written file that
// looks complete.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>

namespace sb {

// An error about one file: what() reads "<path>: <what is wrong>".
class FileError : public std::runtime_error {
 public:
  FileError(const std::filesystem::path& path, const std::string& problem);
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Writes through `write` into "<path>.partial-<pid>" and renames it onto `path` only when
// `write` returned normally and the stream is good. On any failure the temp file is removed.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write, bool binary = true);

// Replaces directory `dir` by one that `fill` populates in a sibling temp directory, then
// renames it into place. On failure nothing is left at `dir` (an existing one is kept).
void write_directory_atomically(const std::filesystem::path& dir,
                                const std::function<void(const std::filesystem::path&)>& fill);

}  // namespace sb
