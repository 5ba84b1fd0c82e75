#include "fem_gpu/box_mesh.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace sb::fem {

TetMesh make_box_tet_mesh(const Vec3& size, const std::array<int, 3>& cells) {
  if (std::any_of(cells.begin(), cells.end(), [](int c) { return c < 1; }) || !(size.array() > 0.0).all()) {
    throw std::invalid_argument("make_box_tet_mesh: need positive sizes and at least one cell per axis");
  }
  const int nx = cells[0] + 1, ny = cells[1] + 1, nz = cells[2] + 1;
  const auto index = [&](int i, int j, int k) { return i + nx * (j + ny * k); };
  TetMesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        mesh.vertices.emplace_back(size.x() * i / cells[0], size.y() * (double(j) / cells[1] - 0.5),
                                   size.z() * (double(k) / cells[2] - 0.5));
      }
    }
  }
  // Kuhn triangulation: one tet per axis order (p0, p1, p2), walking from corner 000 to 111.
  constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  mesh.tets.reserve(6 * static_cast<std::size_t>(cells[0]) * cells[1] * cells[2]);
  for (int k = 0; k < cells[2]; ++k) {
    for (int j = 0; j < cells[1]; ++j) {
      for (int i = 0; i < cells[0]; ++i) {
        for (const auto& order : kOrders) {
          std::array<int, 3> corner = {i, j, k};
          Tet tet;
          tet[0] = index(corner[0], corner[1], corner[2]);
          for (int s = 0; s < 3; ++s) {
            ++corner[order[s]];
            tet[s + 1] = index(corner[0], corner[1], corner[2]);
          }
          // Odd axis orders walk the other way round.
          if (tet_volume(mesh.vertices[tet[0]], mesh.vertices[tet[1]], mesh.vertices[tet[2]],
                         mesh.vertices[tet[3]]) < 0.0) {
            std::swap(tet[2], tet[3]);
          }
          mesh.tets.push_back(tet);
        }
      }
    }
  }
  return mesh;
}

}  // namespace sb::fem
