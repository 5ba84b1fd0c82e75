// Strain of a deformed tet mesh, per tet, in its co-rotated frame (rotation removed), for
// colouring and analysis.
#pragma once

#include <vector>

#include "geometry/types.h"

namespace sb {

// Per tet: the von Mises equivalent strain sqrt(2/3 e':e') of e = sym(R^T F) - I (e' its
// deviator), R the polar rotation of the deformation gradient F from `rest` to `positions`.
std::vector<double> equivalent_strain(const TetMesh& rest, const std::vector<Vec3>& positions);

}  // namespace sb
