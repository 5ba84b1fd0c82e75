// File errors and atomic writes: an interrupted run never leaves a half-written file that
// looks complete.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace sb {

// An error about one file: what() reads "<path>: <what is wrong>".
class FileError : public std::runtime_error {
 public:
  FileError(const std::filesystem::path& path, const std::string& problem);
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// `path` opened for binary reading: FileError(path, missing) where it does not exist, and a
// clear error where it is a directory (std::ifstream opens one and fails on the first read
// with "basic_filebuf::underflow error") or cannot be opened.
std::ifstream open_for_reading(const std::filesystem::path& path, const std::string& missing = "no such file");

// Throws FileError naming the culprit where `path` cannot be made because a part of the path
// above it is a file (std::filesystem would say only "Not a directory").
void check_location_for_writing(const std::filesystem::path& path);

// check_location_for_writing, and a directory at `path` refused: for a file a command writes
// at the end of its work, checked before the work.
void check_file_destination(const std::filesystem::path& path);

// std::filesystem::create_directories with the culprit named where a part of the path, or the
// path itself, is a file.
void make_directories(const std::filesystem::path& dir);

// Writes through `write` into "<path>.partial-<pid>" and renames it onto `path` only when
// `write` returned normally and the stream is good. On any failure the temp file is removed.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write, bool binary = true);

// A kind of directory that a command writes as a whole (a shot, a template bundle), and the rule
// for writing one where a directory already is: absent, empty, or a product of the same kind
// (`recognises` it by its manifest) is replaced. Anything else is refused, unless `force`; even
// then only the entries this kind of product holds are replaced, the rest kept. So `--out ~`
// never empties a home directory.
struct ProductKind {
  std::string name;                 // for messages: "shot", "template"
  std::string manifest;             // the file that makes a directory this product; installed last
  std::vector<std::string> entries; // every entry this kind of product may hold, manifest included
  std::function<bool(const std::filesystem::path& dir)> recognises;
};

// Throws FileError saying what to do when `dir` may not be written as `kind`. Commands call it
// before their work starts; installing checks again.
void check_product_directory(const std::filesystem::path& dir, const ProductKind& kind, bool force);

// Moves the finished directory `staging` onto `dir` under that rule: the old product's entries
// go first, the manifest last, so an interrupted install leaves no manifest that looks complete.
void install_product_directory(const std::filesystem::path& staging, const std::filesystem::path& dir,
                               const ProductKind& kind, bool force);

// An exclusive lock on a directory (flock on the directory itself, so no lock file is left
// behind), held while the object lives: two runs writing one output directory at once would
// both report success with mixed files. Creates `dir`; throws FileError when another process
// (or another lock in this one) holds it.
class DirectoryLock {
 public:
  explicit DirectoryLock(const std::filesystem::path& dir);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// Writes `kind` at `dir`: `fill` populates a sibling temp directory, which is then installed.
// On failure nothing is changed at `dir`.
void write_directory_atomically(const std::filesystem::path& dir, const ProductKind& kind, bool force,
                                const std::function<void(const std::filesystem::path&)>& fill);

}  // namespace sb
