// Uniform isotropic remeshing to a vertex count (CGAL). Even, near-equilateral triangles are
// what lets TetGen fill the surface without adding vertices.
#pragma once

#include "geometry/types.h"

namespace sb {

struct RemeshOptions {
  int target_vertices = 2200;
  double tolerance = 0.05;          // accept |vertices - target| <= tolerance * target
  int max_rounds = 8;               // edge-length corrections before giving up on the tolerance
  int iterations = 5;               // CGAL isotropic_remeshing iterations per round
  double sharp_angle_deg = 60.0;    // edges bent more than this keep their line (end caps)
  double jitter = 0.05;             // tangential random shift, as a fraction of the edge length
  unsigned seed = 1;
};

// Targets outside this range make no useful stick template.
inline constexpr int kMinTargetVertices = 200;
inline constexpr int kMaxTargetVertices = 200000;

// Throws TemplateError for a target outside [kMinTargetVertices, kMaxTargetVertices] or
// nonsensical options.
void validate(const RemeshOptions& options);

struct RemeshResult {
  TriangleMesh mesh;
  double edge_length = 0;  // target edge length of the accepted round (m)
  int rounds = 0;
  double seconds = 0;
};

// Remeshes a closed surface; the edge length starts from the area (a closed mesh of V
// near-equilateral vertices has area V * sqrt(3)/2 * e^2) and is corrected by
// sqrt(vertices / target) per round, then by interpolation once the target is bracketed. Throws TemplateError if the input is not closed or the
// count stays outside the tolerance.
RemeshResult remesh_to_vertex_count(const TriangleMesh& mesh, const RemeshOptions& options = {});

// True when two non-adjacent triangles intersect (CGAL), which TetGen would refuse.
bool self_intersects(const TriangleMesh& mesh);

}  // namespace sb
