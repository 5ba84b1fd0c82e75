// Shared by the template tests: small closed meshes and a fresh scratch directory.
#pragma once

#include "geometry/types.h"

#include <algorithm>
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

// `mesh` (a make_procedural_stick) with its two end caps wound against the tube: the caps
// are the fans around its last two vertices, the butt's and the toe's centres.
inline TriangleMesh with_caps_flipped(TriangleMesh mesh) {
  const auto butt = static_cast<std::int32_t>(mesh.vertices.size()) - 2;
  for (Triangle& t : mesh.triangles)
    if (std::find_if(t.begin(), t.end(), [&](std::int32_t v) { return v >= butt; }) != t.end()) std::swap(t[1], t[2]);
  return mesh;
}

// A small octahedron 2 m off (a stray speck of a scan) in front of `mesh`, whose indices move.
inline TriangleMesh with_stray_part_first(const TriangleMesh& mesh) {
  TriangleMesh out = octahedron();
  for (Vec3& p : out.vertices) p = 0.01 * p + Vec3(0, 2, 0);
  const auto offset = static_cast<std::int32_t>(out.vertices.size());
  out.vertices.insert(out.vertices.end(), mesh.vertices.begin(), mesh.vertices.end());
  for (Triangle t : mesh.triangles) {
    for (auto& corner : t) corner += offset;
    out.triangles.push_back(t);
  }
  return out;
}

// An empty directory under STICKBEND_TEST_TMP named after the test.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(STICKBEND_TEST_TMP) / ("template-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace sb::test
