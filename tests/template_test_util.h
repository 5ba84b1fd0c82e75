// Shared by the template tests: small closed meshes and a fresh scratch directory.
#pragma once

#include "geometry/types.h"

#include <filesystem>
#include <string>

namespace sb::test {

// An octahedron, outward oriented: the smallest closed surface TetGen fills without adding
// vertices (four tets).
inline TriangleMesh octahedron() {
  TriangleMesh m;
  m.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1.3}, {0, 0, -1.2}};
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return m;
}

// An empty directory under STICKBEND_TEST_TMP named after the test.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(STICKBEND_TEST_TMP) / ("template-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace sb::test
