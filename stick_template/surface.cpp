#include "stick_template/surface.h"

#include "stick_template/template_error.h"

#include <algorithm>
#include <map>
#include <tuple>
#include <unordered_map>

namespace sb {

std::string SurfaceTopology::problem() const {
  if (bad_indices > 0) return "mesh has " + std::to_string(bad_indices) + " triangle corners outside its vertex list";
  if (boundary_edges > 0) return "mesh is not closed: " + std::to_string(boundary_edges) + " boundary edges";
  if (non_manifold_edges > 0)
    return "mesh is not manifold: " + std::to_string(non_manifold_edges) + " edges shared by more than two triangles";
  if (degenerate_triangles > 0)
    return "mesh has " + std::to_string(degenerate_triangles) + " degenerate triangles (a repeated corner)";
  if (misoriented_edges > 0)
    return "mesh is not consistently oriented: " + std::to_string(misoriented_edges) +
           " edges whose two triangles run the same way";
  return {};
}

std::string SurfaceTopology::stick_problem() const {
  if (!closed()) return problem();
  if (parts != 1) return "mesh has " + std::to_string(parts) + " separate parts; a stick is one closed surface";
  return {};
}

SurfaceTopology analyse_surface(const TriangleMesh& mesh) {
  SurfaceTopology topo;
  const auto n = static_cast<std::int64_t>(mesh.vertices.size());
  // Per undirected edge: how often it is used from its lower to its higher index, and back.
  struct Uses {
    int forward = 0;
    int backward = 0;
  };
  std::unordered_map<std::uint64_t, Uses> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (const Triangle& t : mesh.triangles) {
    if (t[0] < 0 || t[1] < 0 || t[2] < 0 || t[0] >= n || t[1] >= n || t[2] >= n) {
      ++topo.bad_indices;
      continue;
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++topo.degenerate_triangles;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = t[k], b = t[(k + 1) % 3];
      const auto lo = static_cast<std::uint64_t>(std::min(a, b));
      const auto hi = static_cast<std::uint64_t>(std::max(a, b));
      Uses& u = edges[(lo << 32) | hi];
      (a < b ? u.forward : u.backward) += 1;
    }
  }
  for (const auto& [key, u] : edges) {
    const int total = u.forward + u.backward;
    if (total == 1) ++topo.boundary_edges;
    else if (total > 2) ++topo.non_manifold_edges;
    else if (u.forward != 1) ++topo.misoriented_edges;
  }
  // Parts: vertices joined by edges (union-find with path halving).
  std::vector<std::int64_t> root(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) root[static_cast<std::size_t>(i)] = i;
  const auto find = [&](std::int64_t v) {
    while (root[static_cast<std::size_t>(v)] != v)
      v = root[static_cast<std::size_t>(v)] = root[static_cast<std::size_t>(root[static_cast<std::size_t>(v)])];
    return v;
  };
  std::vector<bool> used(static_cast<std::size_t>(n), false);
  for (const auto& [key, u] : edges) {
    const auto a = static_cast<std::int64_t>(key >> 32), b = static_cast<std::int64_t>(key & 0xffffffffu);
    used[static_cast<std::size_t>(a)] = used[static_cast<std::size_t>(b)] = true;
    root[static_cast<std::size_t>(find(a))] = find(b);
  }
  for (std::int64_t i = 0; i < n; ++i) topo.parts += used[static_cast<std::size_t>(i)] && find(i) == i;
  return topo;
}

void require_closed(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) throw TemplateError("mesh has no triangles");
  const SurfaceTopology topo = analyse_surface(mesh);
  if (!topo.closed()) throw TemplateError(topo.problem());
}

double enclosed_volume(const TriangleMesh& mesh) {
  double v = 0;
  for (const Triangle& t : mesh.triangles)
    v += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  return v / 6.0;
}

double surface_area(const TriangleMesh& mesh) {
  double a = 0;
  for (const Triangle& t : mesh.triangles) {
    const Vec3& p = mesh.vertices[t[0]];
    a += (mesh.vertices[t[1]] - p).cross(mesh.vertices[t[2]] - p).norm();
  }
  return a / 2.0;
}

TriangleMesh weld_coincident_vertices(const TriangleMesh& mesh) {
  const auto less = [](const Vec3& a, const Vec3& b) {
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  };
  std::map<Vec3, std::int32_t, decltype(less)> index_of(less);
  std::vector<std::int32_t> remap(mesh.vertices.size(), -1);
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const Triangle& t : mesh.triangles)
    for (std::int32_t v : t)
      if (v >= 0 && static_cast<std::size_t>(v) < used.size()) used[v] = true;
  TriangleMesh out;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!used[i]) continue;
    const auto [it, inserted] =
        index_of.try_emplace(mesh.vertices[i], static_cast<std::int32_t>(out.vertices.size()));
    if (inserted) out.vertices.push_back(mesh.vertices[i]);
    remap[i] = it->second;
  }
  out.triangles.reserve(mesh.triangles.size());
  for (const Triangle& t : mesh.triangles) {
    Triangle r = t;
    // Out-of-range corners stay invalid so that analyse_surface reports them.
    for (std::int32_t& v : r)
      v = (v >= 0 && static_cast<std::size_t>(v) < remap.size()) ? remap[v] : -1;
    out.triangles.push_back(r);
  }
  return out;
}

std::vector<Vec3> vertex_normals(const TriangleMesh& mesh) {
  std::vector<Vec3> normals(mesh.vertices.size(), Vec3::Zero());
  for (const Triangle& t : mesh.triangles) {
    const Vec3& p = mesh.vertices[t[0]];
    // The cross product's length is twice the area: this weights by area.
    const Vec3 n = (mesh.vertices[t[1]] - p).cross(mesh.vertices[t[2]] - p);
    for (std::int32_t v : t) normals[v] += n;
  }
  for (Vec3& n : normals)
    if (n.squaredNorm() > 0) n.normalize();
  return normals;
}

}  // namespace sb
