// A structured tet mesh of a box, for tests and benchmarks that should not depend on TetGen.
#pragma once

#include "geometry/types.h"

#include <array>

namespace sb::fem {

// The box [0, size.x] x [-size.y/2, size.y/2] x [-size.z/2, size.z/2] (a beam along x with its
// axis on the x axis), cut into cells.x * cells.y * cells.z hexes, each split into the 6 tets of
// its Kuhn triangulation (all around the diagonal from the cell's lowest to its highest corner, so
// neighbouring cells share face diagonals and the mesh is conforming). Vertex (i, j, k) has index
// i + (cells.x + 1) * (j + (cells.y + 1) * k). Tets are positively oriented.
// DESIGN's 1.5 m x 30 mm x 20 mm beam at cells {183, 3, 2} has 2,208 vertices and 6,588 tets.
TetMesh make_box_tet_mesh(const Vec3& size, const std::array<int, 3>& cells);

}  // namespace sb::fem
