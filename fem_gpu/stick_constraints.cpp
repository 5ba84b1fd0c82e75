#include "fem_gpu/stick_constraints.h"

#include <algorithm>

namespace sb::fem {

std::vector<PositionConstraint> make_stick_constraints(const StickTargets& targets,
                                                       const StickConstraintWeights& weights) {
  if (targets.line_vertices.size() != targets.line_curve_points.size()) {
    throw FemError("fem: " + std::to_string(targets.line_vertices.size()) + " line vertices but " +
                   std::to_string(targets.line_curve_points.size()) + " curve points");
  }
  if (targets.blade_vertices.size() != targets.blade_targets.size()) {
    throw FemError("fem: " + std::to_string(targets.blade_vertices.size()) + " blade vertices but " +
                   std::to_string(targets.blade_targets.size()) + " blade targets");
  }
  std::vector<std::int32_t> line = targets.line_vertices;
  std::sort(line.begin(), line.end());
  for (std::int32_t v : targets.blade_vertices) {
    if (std::binary_search(line.begin(), line.end(), v)) {
      throw FemError("fem: blade vertex " + std::to_string(v) +
                     " is on the constraint line; blade constraints must lie off it");
    }
  }
  std::vector<PositionConstraint> constraints;
  constraints.reserve(line.size() + targets.blade_vertices.size());
  for (std::size_t i = 0; i < targets.line_vertices.size(); ++i) {
    constraints.push_back({targets.line_vertices[i], targets.line_curve_points[i] + targets.line_offset,
                           weights.line, Vec3::Zero()});
  }
  for (std::size_t i = 0; i < targets.blade_vertices.size(); ++i) {
    constraints.push_back({targets.blade_vertices[i], targets.blade_targets[i], weights.blade, Vec3::Zero()});
  }
  return constraints;
}

}  // namespace sb::fem
