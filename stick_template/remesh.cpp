// The only CGAL translation unit (CGAL headers are slow to compile).
#include "stick_template/remesh.h"

#include "stick_template/surface.h"
#include "stick_template/template_error.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/detect_features.h>
#include <CGAL/Polygon_mesh_processing/random_perturbation.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <string>

namespace sb {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

Mesh to_cgal(const TriangleMesh& in) {
  Mesh out;
  std::vector<Mesh::Vertex_index> v;
  v.reserve(in.vertices.size());
  for (const Vec3& p : in.vertices) v.push_back(out.add_vertex({p.x(), p.y(), p.z()}));
  for (const Triangle& t : in.triangles)
    if (out.add_face(v[t[0]], v[t[1]], v[t[2]]) == Mesh::null_face())
      throw TemplateError("mesh is not manifold: CGAL cannot add one of its triangles");
  return out;
}

TriangleMesh from_cgal(Mesh m) {
  m.collect_garbage();  // indices become 0..n-1
  TriangleMesh out;
  out.vertices.reserve(m.number_of_vertices());
  for (Mesh::Vertex_index v : m.vertices()) {
    const auto& p = m.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (Mesh::Face_index f : m.faces()) {
    Triangle t{};
    int k = 0;
    for (Mesh::Vertex_index v : CGAL::vertices_around_face(m.halfedge(f), m))
      t[k++] = static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
    out.triangles.push_back(t);
  }
  return out;
}

Mesh remesh_once(const Mesh& input, double edge, const RemeshOptions& options) {
  Mesh m = input;
  auto sharp = m.add_property_map<Mesh::Edge_index, bool>("e:sharp", false).first;
  PMP::detect_sharp_edges(m, options.sharp_angle_deg, sharp);
  // Sharp edges may be split and collapsed but their vertices stay on the feature lines.
  PMP::isotropic_remeshing(faces(m), edge, m,
                           CGAL::parameters::number_of_iterations(static_cast<unsigned>(options.iterations))
                               .edge_is_constrained_map(sharp)
                               .protect_constraints(false)
                               .relax_constraints(true));
  // A swept surface remeshes into rings of identical cross-sections; their co-spherical
  // vertices can force TetGen to add Steiner points. A small tangential jitter (repeatable:
  // fixed seed) breaks the symmetry; vertices on sharp edges stay put.
  if (options.jitter > 0) {
    auto fixed = m.add_property_map<Mesh::Vertex_index, bool>("v:fixed", false).first;
    for (Mesh::Edge_index e : m.edges())
      if (sharp[e]) {
        fixed[m.vertex(e, 0)] = true;
        fixed[m.vertex(e, 1)] = true;
      }
    PMP::random_perturbation(m, options.jitter * edge,
                             CGAL::parameters::vertex_is_constrained_map(fixed).do_project(true).random_seed(
                                 options.seed));
  }
  return m;
}

}  // namespace

void validate(const RemeshOptions& o) {
  if (o.target_vertices < kMinTargetVertices || o.target_vertices > kMaxTargetVertices)
    throw TemplateError("target of " + std::to_string(o.target_vertices) + " vertices is out of range: use " +
                        std::to_string(kMinTargetVertices) + " to " + std::to_string(kMaxTargetVertices) +
                        " (fewer cannot resolve the stick's cross-section)");
  if (!(o.tolerance > 0 && o.tolerance < 1)) throw TemplateError("remesh tolerance must lie between 0 and 1");
  if (o.max_rounds < 1 || o.iterations < 1) throw TemplateError("remesh rounds and iterations must be at least 1");
  if (!(o.jitter >= 0 && o.jitter < 0.3)) throw TemplateError("remesh jitter must lie between 0 and 0.3");
  if (!(o.sharp_angle_deg > 0 && o.sharp_angle_deg < 180))
    throw TemplateError("sharp edge angle must lie between 0 and 180 degrees");
}

RemeshResult remesh_to_vertex_count(const TriangleMesh& mesh, const RemeshOptions& options) {
  validate(options);
  require_closed(mesh);
  const auto start = std::chrono::steady_clock::now();
  const Mesh input = to_cgal(mesh);
  const double target = options.target_vertices;
  RemeshResult result;
  double edge = std::sqrt(2 * surface_area(mesh) / (std::sqrt(3.0) * target));
  double best_miss = -1;
  // The closest rounds so far above and below the target (edge, count): the count moves in
  // steps with the edge length, so once the target is bracketed, interpolate inside the
  // bracket (in log-log, where count ~ edge^-2) rather than step past the target once more.
  double fine_edge = 0, fine_count = 0, coarse_edge = 0, coarse_count = 0;
  for (int round = 1; round <= options.max_rounds; ++round) {
    // Always from the input, so that the result approximates the input and not a remesh of it.
    TriangleMesh candidate = from_cgal(remesh_once(input, edge, options));
    const auto count = static_cast<double>(candidate.vertices.size());
    const double miss = std::abs(count - target);
    if (best_miss < 0 || miss < best_miss) {
      best_miss = miss;
      result.mesh = std::move(candidate);
      result.edge_length = edge;
    }
    result.rounds = round;
    if (miss <= options.tolerance * target) break;
    if (count > target && (fine_edge == 0 || edge > fine_edge)) fine_edge = edge, fine_count = count;
    if (count < target && (coarse_edge == 0 || edge < coarse_edge)) coarse_edge = edge, coarse_count = count;
    if (fine_edge > 0 && coarse_edge > 0) {
      const double t = std::log(fine_count / target) / std::log(fine_count / coarse_count);
      edge = fine_edge * std::pow(coarse_edge / fine_edge, std::clamp(t, 0.2, 0.8));
    } else {
      edge *= std::sqrt(count / target);
    }
  }
  if (best_miss > options.tolerance * target)
    throw TemplateError("remeshing reached " + std::to_string(result.mesh.vertices.size()) + " vertices, not within " +
                        std::to_string(static_cast<int>(options.tolerance * 100)) + "% of the target " +
                        std::to_string(options.target_vertices) + " after " + std::to_string(options.max_rounds) +
                        " rounds");
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

bool self_intersects(const TriangleMesh& mesh) { return PMP::does_self_intersect(to_cgal(mesh)); }

}  // namespace sb
