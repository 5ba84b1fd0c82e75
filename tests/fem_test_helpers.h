// Shared by the fem_* tests: picking beam vertices by position, clamps, and a bent-beam frame.
#pragma once

#include "fem_gpu/box_mesh.h"
#include "fem_gpu/corotational.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace sb::fem::test {

inline std::vector<std::int32_t> vertices_where(const TetMesh& mesh,
                                                const std::function<bool(const Vec3&)>& keep) {
  std::vector<std::int32_t> out;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (keep(mesh.vertices[v])) out.push_back(static_cast<std::int32_t>(v));
  }
  return out;
}

inline bool near(double a, double b) { return std::abs(a - b) < 1e-9; }

// Holds the vertices at their rest positions in all directions.
inline std::vector<PositionConstraint> clamp(const TetMesh& mesh, const std::vector<std::int32_t>& vertices,
                                             double weight) {
  std::vector<PositionConstraint> out;
  for (std::int32_t v : vertices) out.push_back({v, mesh.vertices[v], weight, Vec3::Zero()});
  return out;
}

// A beam along x from 0 to `length`, bent toward +z into a circular arc through `angle`:
// cross-sections stay plane and perpendicular to the arc (pure bending of an inextensible axis).
struct ArcBend {
  double length = 1.5;
  double angle = 0.0;  // rad

  double phi(const Vec3& rest) const { return angle * rest.x() / length; }
  Vec3 axis_point(const Vec3& rest) const {
    if (angle == 0.0) return Vec3(rest.x(), 0.0, 0.0);
    const double rho = length / angle;
    return Vec3(rho * std::sin(phi(rest)), 0.0, rho * (1.0 - std::cos(phi(rest))));
  }
  Vec3 operator()(const Vec3& rest) const {
    return axis_point(rest) + Eigen::AngleAxisd(-phi(rest), Vec3::UnitY()) * Vec3(0.0, rest.y(), rest.z());
  }
};

}  // namespace sb::fem::test
