// PLY, OBJ and STL through read_triangle_mesh, and PLY clouds through read_point_cloud. Built
// three times, with STICKBEND_FUZZ_EXTENSION ".ply", ".obj" or ".stl".
#include "fuzz_support.h"
#include "geometry/files.h"
#include "geometry/mesh_io.h"

#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path path = sb::fuzz::scratch() / ("input" STICKBEND_FUZZ_EXTENSION);
  sb::fuzz::write_bytes(path, data, size);
  try {
    sb::read_triangle_mesh(path);
  } catch (const sb::FileError&) {
  }
  if (std::string(STICKBEND_FUZZ_EXTENSION) == ".ply") {
    try {
      sb::read_point_cloud(path);
    } catch (const sb::FileError&) {
    }
  }
  return 0;
}
