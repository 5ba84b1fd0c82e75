// From the per-frame fit to solver input: the constraint line pulled onto the fitted axis curve
// (shifted by the line's offset from the axis) plus low-weight blade constraints against roll.
// Plain index vectors in, so this does not depend on how the template labels its regions.
#pragma once

#include "fem_gpu/corotational.h"

#include <cstdint>
#include <vector>

namespace sb::fem {

// Per-vertex stiffnesses in N/m. For scale: the whole 1.5 m flex-85 stick, clamped at one end,
// resists a tip load with 3 EI / L^3 = 275 N/m, so the line's weight makes it follow the curve
// closely, while the blade's only has to stop the roll about the line that nothing else resists.
struct StickConstraintWeights {
  double line = 1e6;
  double blade = 1e2;
};

struct StickTargets {
  std::vector<std::int32_t> line_vertices;
  // The fitted axis curve evaluated at each line vertex (same order and count).
  std::vector<Vec3> line_curve_points;
  // From the shaft axis to the line, in the frame of the fitted curve. One vector for the whole
  // line: exact when the line lies on a side face whose normal is perpendicular to the bending
  // plane, which is where the template puts it (in-plane bending does not turn the offset).
  Vec3 line_offset = Vec3::Zero();
  // Blade vertices off the constraint line (on it they add nothing against roll about it and
  // the system stays singular) and where they should be, e.g. from the previous frame.
  std::vector<std::int32_t> blade_vertices;
  std::vector<Vec3> blade_targets;
};

// Throws FemError when the counts do not match or a blade vertex is also a line vertex.
std::vector<PositionConstraint> make_stick_constraints(const StickTargets& targets,
                                                       const StickConstraintWeights& weights = {});

}  // namespace sb::fem
