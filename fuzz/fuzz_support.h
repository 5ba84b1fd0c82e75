// Shared by the fuzz targets: each writes the fuzzer's bytes to a file where the reader expects
// it and calls the reader. A reader may throw (that is its way to say what is wrong with a file);
// a crash, a sanitizer report, a hang or an exception of another type is a bug.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace sb::fuzz {

// A directory of this process's own (fuzz jobs may run side by side).
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d = std::filesystem::temp_directory_path() / ("stickbend-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void write_bytes(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace sb::fuzz
