#include "stick_template/surface.h"

#include "stick_template/template_error.h"

#include <algorithm>
#include <array>
#include <cstdio>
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
  const std::vector<std::int32_t> part = vertex_parts(mesh);
  topo.parts = part.empty() ? 0 : 1 + *std::max_element(part.begin(), part.end());
  return topo;
}

std::vector<std::int32_t> vertex_parts(const TriangleMesh& mesh) {
  const auto n = static_cast<std::int32_t>(mesh.vertices.size());
  // Union-find with path halving.
  std::vector<std::int32_t> root(mesh.vertices.size());
  for (std::int32_t i = 0; i < n; ++i) root[i] = i;
  const auto find = [&](std::int32_t v) {
    while (root[v] != v) v = root[v] = root[root[v]];
    return v;
  };
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const Triangle& t : mesh.triangles) {
    if (std::any_of(t.begin(), t.end(), [&](std::int32_t v) { return v < 0 || v >= n; })) continue;
    for (int k = 0; k < 3; ++k) {
      used[t[k]] = true;
      root[find(t[k])] = find(t[(k + 1) % 3]);
    }
  }
  std::vector<std::int32_t> part(mesh.vertices.size(), -1), number(mesh.vertices.size(), -1);
  std::int32_t parts = 0;
  for (std::int32_t i = 0; i < n; ++i) {
    if (!used[i]) continue;
    std::int32_t& p = number[find(i)];
    if (p < 0) p = parts++;
    part[i] = p;
  }
  return part;
}

std::vector<TriangleMesh> split_parts(const TriangleMesh& mesh) {
  const std::vector<std::int32_t> part = vertex_parts(mesh);
  const std::int32_t count = part.empty() ? 0 : 1 + *std::max_element(part.begin(), part.end());
  std::vector<TriangleMesh> parts(static_cast<std::size_t>(count));
  std::vector<std::int32_t> index(mesh.vertices.size(), -1);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (part[i] < 0) continue;
    TriangleMesh& p = parts[static_cast<std::size_t>(part[i])];
    index[i] = static_cast<std::int32_t>(p.vertices.size());
    p.vertices.push_back(mesh.vertices[i]);
  }
  const auto n = static_cast<std::int32_t>(mesh.vertices.size());
  for (const Triangle& t : mesh.triangles) {
    if (std::any_of(t.begin(), t.end(), [&](std::int32_t v) { return v < 0 || v >= n; })) continue;
    parts[static_cast<std::size_t>(part[t[0]])].triangles.push_back({index[t[0]], index[t[1]], index[t[2]]});
  }
  std::vector<double> area(parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) area[i] = surface_area(parts[i]);
  std::vector<std::size_t> order(parts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return area[a] > area[b]; });
  std::vector<TriangleMesh> sorted;
  sorted.reserve(parts.size());
  for (std::size_t i : order) sorted.push_back(std::move(parts[i]));
  return sorted;
}

namespace {

// Whether triangle t runs along the edge from a to b.
bool runs(const Triangle& t, std::int32_t a, std::int32_t b) {
  for (int k = 0; k < 3; ++k)
    if (t[k] == a && t[(k + 1) % 3] == b) return true;
  return false;
}

std::uint64_t edge_key(std::int32_t a, std::int32_t b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint64_t>(std::max(a, b));
}

}  // namespace

int orient_outward(TriangleMesh& mesh) {
  auto& tris = mesh.triangles;
  // Each edge's two triangles (a closed surface has exactly two).
  std::unordered_map<std::uint64_t, std::array<std::int32_t, 2>> edge_triangles;
  edge_triangles.reserve(tris.size() * 2);
  for (std::size_t i = 0; i < tris.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const auto [it, inserted] = edge_triangles.try_emplace(edge_key(tris[i][k], tris[i][(k + 1) % 3]),
                                                             std::array<std::int32_t, 2>{static_cast<std::int32_t>(i), -1});
      if (!inserted) it->second[1] = static_cast<std::int32_t>(i);
    }
  // A walk over shared edges from each part's first triangle: a neighbour must run the shared
  // edge the other way, so it is turned when it runs it the same way. Meeting a triangle
  // again with the other answer means the surface has no consistent side.
  std::vector<std::int8_t> turn(tris.size(), -1);
  std::vector<std::int32_t> part(tris.size(), -1);
  std::vector<double> volume;  // signed, per part, with the turns applied
  std::vector<std::int32_t> stack;
  for (std::size_t seed = 0; seed < tris.size(); ++seed) {
    if (turn[seed] >= 0) continue;
    const auto p = static_cast<std::int32_t>(volume.size());
    volume.push_back(0);
    turn[seed] = 0;
    part[seed] = p;
    stack.push_back(static_cast<std::int32_t>(seed));
    while (!stack.empty()) {
      const std::int32_t i = stack.back();
      stack.pop_back();
      const Triangle& t = tris[i];
      for (int k = 0; k < 3; ++k) {
        const std::int32_t a = t[k], b = t[(k + 1) % 3];
        const auto& pair = edge_triangles.at(edge_key(a, b));
        const std::int32_t j = pair[0] == i ? pair[1] : pair[0];
        if (j < 0) continue;  // an open edge: nothing to agree with
        const auto want = static_cast<std::int8_t>(turn[i] ^ static_cast<int>(runs(tris[j], a, b)));
        if (turn[j] < 0) {
          turn[j] = want;
          part[j] = p;
          stack.push_back(j);
        } else if (turn[j] != want) {
          throw TemplateError(
              "mesh cannot be oriented: no choice of sides makes its triangles agree (a Klein bottle, not a solid)");
        }
      }
    }
  }
  const auto& x = mesh.vertices;
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const double v = x[tris[i][0]].dot(x[tris[i][1]].cross(x[tris[i][2]])) / 6.0;
    volume[part[i]] += turn[i] ? -v : v;
  }
  int turned = 0;
  for (std::size_t i = 0; i < tris.size(); ++i)
    if (turn[i] != (volume[part[i]] < 0)) {
      std::swap(tris[i][1], tris[i][2]);
      ++turned;
    }
  return turned;
}

namespace {

std::string percent(double share) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f%%", 100 * share);
  return buf;
}

// Parts first to last - 1 as "61.2% of the area, 4608 triangles; 38.8%, 2920 triangles", the
// first five of them.
std::string describe_parts(const std::vector<TriangleMesh>& parts, const std::vector<double>& area, std::size_t first,
                           std::size_t last, double total) {
  constexpr std::size_t kMost = 5;
  std::string text;
  for (std::size_t i = first; i < last && i < first + kMost; ++i) {
    if (i > first) text += "; ";
    text += percent(area[i] / total) + (i == first ? " of the area, " : ", ") +
            std::to_string(parts[i].triangles.size()) + " triangles";
  }
  if (last > first + kMost) text += "; and " + std::to_string(last - first - kMost) + " more";
  return text;
}

}  // namespace

StickSurface prepare_stick_surface(const TriangleMesh& input) {
  StickSurface out;
  TriangleMesh mesh = weld_coincident_vertices(input);
  if (mesh.triangles.empty()) throw TemplateError("mesh has no triangles");
  if (const SurfaceTopology topo = analyse_surface(mesh); !topo.closed_unoriented()) throw TemplateError(topo.problem());

  std::vector<TriangleMesh> parts = split_parts(mesh);
  if (parts.size() > 1) {
    // Strays (a scan's specks, a CAD file's logo or screw) hold little of the area; parts
    // beyond that (a shaft and a blade as separate bodies, two sticks) need the user to say.
    constexpr double kStrayShare = 0.1;
    std::vector<double> area(parts.size());
    double total = 0;
    for (std::size_t i = 0; i < parts.size(); ++i) total += area[i] = surface_area(parts[i]);
    const std::string n = std::to_string(parts.size());
    if (total - area[0] >= kStrayShare * total)
      throw TemplateError("mesh has " + n + " separate parts (" + describe_parts(parts, area, 0, parts.size(), total) +
                          "): a stick is one closed surface; join the parts or delete all but the stick");
    out.warnings.push_back("mesh has " + n + " separate parts: kept the largest (" +
                           describe_parts(parts, area, 0, 1, total) + ") and dropped " +
                           std::to_string(parts.size() - 1) + " (" +
                           describe_parts(parts, area, 1, parts.size(), total) + ")");
  }
  out.mesh = std::move(parts.front());
  const std::size_t triangles = out.mesh.triangles.size();
  const auto turned = static_cast<std::size_t>(orient_outward(out.mesh));
  if (turned == triangles)
    out.flipped = true;
  else if (turned > 0)
    out.warnings.push_back("mesh is not consistently oriented: turned " + std::to_string(turned) + " of " +
                           std::to_string(triangles) + " triangles so that all face outward");
  return out;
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
