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

  bool closed() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && misoriented_edges == 0 &&
           degenerate_triangles == 0 && bad_indices == 0;
  }
  // Empty when closed, else e.g. "mesh is not closed: 12 boundary edges".
  std::string problem() const;
  // Empty when closed and in one piece, as a stick is; else what is wrong.
  std::string stick_problem() const;
};

SurfaceTopology analyse_surface(const TriangleMesh& mesh);

// Throws TemplateError with SurfaceTopology::problem() unless the mesh is closed and
// consistently oriented.
void require_closed(const TriangleMesh& mesh);

// Volume enclosed by a closed surface: positive when its triangles face outward.
double enclosed_volume(const TriangleMesh& mesh);

double surface_area(const TriangleMesh& mesh);

// Merges vertices with identical coordinates (STL stores every triangle on its own) and
// drops vertices no triangle uses, so that closedness can be judged by indices.
TriangleMesh weld_coincident_vertices(const TriangleMesh& mesh);

// Area-weighted vertex normals, unit length (zero for unused vertices).
std::vector<Vec3> vertex_normals(const TriangleMesh& mesh);

}  // namespace sb
