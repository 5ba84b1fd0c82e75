#include "synth/primitives.h"

#include <cmath>

namespace sb::synth {

void append(TriangleMesh& mesh, const TriangleMesh& part) {
  const auto offset = static_cast<std::int32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), part.vertices.begin(), part.vertices.end());
  for (const Triangle& t : part.triangles) mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
}

TriangleMesh make_box(const Vec3& size, const RigidPose& pose) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    const Vec3 corner(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
    m.vertices.push_back(pose.apply(corner.cwiseProduct(size)));
  }
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TriangleMesh make_cylinder(const Vec3& a, const Vec3& b, double radius, int segments) {
  const Vec3 axis = (b - a).normalized();
  const Vec3 u = axis.unitOrthogonal();
  const Vec3 v = axis.cross(u);
  TriangleMesh m;
  for (int end = 0; end < 2; ++end) {
    const Vec3& c = end == 0 ? a : b;
    for (int i = 0; i < segments; ++i) {
      const double phi = 2 * M_PI * i / segments;
      m.vertices.push_back(c + radius * (std::cos(phi) * u + std::sin(phi) * v));
    }
  }
  const auto n = static_cast<std::int32_t>(segments);
  m.vertices.push_back(a);
  m.vertices.push_back(b);
  const std::int32_t ca = 2 * n, cb = 2 * n + 1;
  for (std::int32_t i = 0; i < n; ++i) {
    const std::int32_t j = (i + 1) % n;
    m.triangles.push_back({i, j, n + j});
    m.triangles.push_back({i, n + j, n + i});
    m.triangles.push_back({ca, j, i});
    m.triangles.push_back({cb, n + i, n + j});
  }
  return m;
}

TriangleMesh make_panel(const Vec3& centre, const Vec3& u_dir, const Vec3& v_dir, double half_u,
                        double half_v, int n) {
  TriangleMesh m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      m.vertices.push_back(centre + (2.0 * i / n - 1) * half_u * u_dir + (2.0 * j / n - 1) * half_v * v_dir);
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const std::int32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  }
  return m;
}

}  // namespace sb::synth
