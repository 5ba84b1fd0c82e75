// Checks and small repairs of closed triangle surfaces, shared by the remesher, the
// tetrahedralizer and the template check.
#pragma once

#include "geometry/types.h"

#include <string>
#include <vector>

namespace sb {

// Edge counts that decide whether a surface bounds a solid.
struct SurfaceTopology {
  int boundary_edges = 0;       // used by one triangle: the surface has a hole
  int non_manifold_edges = 0;   // used by three or more triangles
  int misoriented_edges = 0;    // used twice in the same direction: neighbours disagree on "out"
  int degenerate_triangles = 0; // a corner repeated
  int bad_indices = 0;          // a corner outside the vertex list
  int parts = 0;                // connected pieces: a stick is one (a stray copy is closed too)

  // Closed as a set of faces, whichever way each faces: orient_outward can mend the rest.
  bool closed_unoriented() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && degenerate_triangles == 0 && bad_indices == 0;
  }
  bool closed() const { return closed_unoriented() && misoriented_edges == 0; }
  // Empty when closed, else e.g. "mesh is not closed: 12 boundary edges" (orientation last).
  std::string problem() const;
  // Empty when closed and in one piece, as a stick is; else what is wrong.
  std::string stick_problem() const;
};

SurfaceTopology analyse_surface(const TriangleMesh& mesh);

// Throws TemplateError with SurfaceTopology::problem() unless the mesh is closed and
// consistently oriented.
void require_closed(const TriangleMesh& mesh);

// Which part each vertex belongs to (0 to parts - 1, numbered by first vertex; -1 when no
// triangle uses it): vertices joined by triangle edges. Corners outside the list are ignored.
std::vector<std::int32_t> vertex_parts(const TriangleMesh& mesh);

// The connected parts, largest surface area first, each with its vertices in their original
// order (so a part that is the whole mesh comes back unchanged).
std::vector<TriangleMesh> split_parts(const TriangleMesh& mesh);

// Turns triangles so that every part of a closed surface (closed_unoriented) faces outward
// consistently, and returns how many were turned. Throws TemplateError for a surface that
// has no consistent orientation.
int orient_outward(TriangleMesh& mesh);

// An imported stick surface made fit to build a template from: welded, oriented outward,
// and only its largest part kept when the others are small strays; `warnings` say what was
// mended. Throws TemplateError when it is not closed or its parts are of similar size.
struct StickSurface {
  TriangleMesh mesh;
  bool flipped = false;  // the whole input faced inward (a convention of some tools: no warning)
  std::vector<std::string> warnings;
};
StickSurface prepare_stick_surface(const TriangleMesh& input);

// Volume enclosed by a closed surface: positive when its triangles face outward.
double enclosed_volume(const TriangleMesh& mesh);

double surface_area(const TriangleMesh& mesh);

// Merges vertices with identical coordinates (STL stores every triangle on its own) and
// drops vertices no triangle uses, so that closedness can be judged by indices.
TriangleMesh weld_coincident_vertices(const TriangleMesh& mesh);

// Area-weighted vertex normals, unit length (zero for unused vertices).
std::vector<Vec3> vertex_normals(const TriangleMesh& mesh);

}  // namespace sb
