// The closest point on the template surface to a point in the template's frame, shared by the
// correspondence and ICP kernels; sb::CpuSurfaceCorrespondence::closest is the reference. The
// CORRESPONDENCE_NEAREST nearest vertices by brute force in float (shared-memory tiles, ties to
// the smaller index), the closest triangle of their one-rings in float, then the point on that
// triangle in double (sb::point_on_triangle); where float could not tell that triangle from
// another of the rings (CORRESPONDENCE_TIE_M), the rings again in double (sb::closest_on_rings).
//
// The includer declares, with these names, the buffers `vertices` (dvec4), `triangles` (uvec4),
// `ring_offsets` and `ring_triangles` (uint), and `double pose_value(uint)` reading the buffer
// that holds its poses. Doubles: the device's shaderFloat64.
#ifndef SB_SURFACE_SEARCH_GLSL
#define SB_SURFACE_SEARCH_GLSL
#include "surface_search.h"

shared vec3 search_tile[gl_WorkGroupSize.x];

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5), in the
// precision of VEC: one body for the float search and the double finish.
#define SB_CLOSEST_ON_TRIANGLE(NAME, REAL, VEC)                                                        \
  VEC NAME(VEC p, VEC a, VEC b, VEC c) {                                                               \
    const VEC ab = b - a, ac = c - a, ap = p - a;                                                      \
    const REAL d1 = dot(ab, ap), d2 = dot(ac, ap);                                                     \
    if (d1 <= 0.0 && d2 <= 0.0) return a;                                                              \
    const VEC bp = p - b;                                                                              \
    const REAL d3 = dot(ab, bp), d4 = dot(ac, bp);                                                     \
    if (d3 >= 0.0 && d4 <= d3) return b;                                                               \
    const REAL vc = d1 * d4 - d3 * d2;                                                                 \
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;                        \
    const VEC cp = p - c;                                                                              \
    const REAL d5 = dot(ab, cp), d6 = dot(ac, cp);                                                     \
    if (d6 >= 0.0 && d5 <= d6) return c;                                                               \
    const REAL vb = d5 * d2 - d1 * d6;                                                                 \
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;                        \
    const REAL va = d3 * d6 - d5 * d4;                                                                 \
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)                                            \
      return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);                                      \
    const REAL denom = 1.0 / (va + vb + vc);                                                           \
    return a + ab * (vb * denom) + ac * (vc * denom);                                                  \
  }
SB_CLOSEST_ON_TRIANGLE(closest_on_triangle_f, float, vec3)
SB_CLOSEST_ON_TRIANGLE(closest_on_triangle_d, double, dvec3)

// The nearest vertices to p, sorted. Every invocation of the workgroup must call it (barriers);
// those past the point count pass any p.
// Four scalars each, not arrays: dynamically indexed arrays spill on lavapipe.
uvec4 nearest_vertices(vec3 p, uint vertex_count) {
  const uint lane = gl_LocalInvocationID.x;
  uint n0 = 0xffffffffu, n1 = 0xffffffffu, n2 = 0xffffffffu, n3 = 0xffffffffu;
  float e0 = 1.0 / 0.0, e1 = 1.0 / 0.0, e2 = 1.0 / 0.0, e3 = 1.0 / 0.0;
  for (uint base = 0; base < vertex_count; base += gl_WorkGroupSize.x) {
    const uint v = base + lane;
    if (v < vertex_count) search_tile[lane] = vec3(vertices[v].xyz);
    barrier();
    const uint n = min(gl_WorkGroupSize.x, vertex_count - base);
    for (uint k = 0; k < n; ++k) {
      const vec3 d = p - search_tile[k];
      const float d2 = dot(d, d);
      if (d2 < e3) {
        const uint id = base + k;
        if (d2 < e2) {
          e3 = e2; n3 = n2;
          if (d2 < e1) {
            e2 = e1; n2 = n1;
            if (d2 < e0) {
              e1 = e0; n1 = n0;
              e0 = d2; n0 = id;
            } else {
              e1 = d2; n1 = id;
            }
          } else {
            e2 = d2; n2 = id;
          }
        } else {
          e3 = d2; n3 = id;
        }
      }
    }
    barrier();
  }
  return uvec4(n0, n1, n2, n3);
}

vec3 vertex_f(uint v) { return vec3(vertices[v].xyz); }
dvec3 vertex_d(uint v) { return vertices[v].xyz; }

// The closest triangle of the rings of `nearest` in float, ties to the first seen, flagged
// CORRESPONDENCE_NEAR_TIE where another triangle of the rings is within CORRESPONDENCE_TIE_M.
uint pick_triangle(vec3 p, uvec4 nearest) {
  float q_d2 = 1.0 / 0.0, runner_up_d2 = 1.0 / 0.0;
  uint q_triangle = CORRESPONDENCE_NO_TRIANGLE;
  for (uint m = 0u; m < CORRESPONDENCE_NEAREST; ++m) {
    const uint vertex = nearest[m];
    if (vertex == 0xffffffffu) break;
    for (uint k = ring_offsets[vertex]; k < ring_offsets[vertex + 1u]; ++k) {
      const uint tri = ring_triangles[k];
      if (tri == q_triangle) continue;  // rings overlap: a triangle seen again is no runner-up
      const uvec4 f = triangles[tri];
      const vec3 d = p - closest_on_triangle_f(p, vertex_f(f.x), vertex_f(f.y), vertex_f(f.z));
      const float d2 = dot(d, d);
      if (d2 < q_d2) {
        runner_up_d2 = q_d2;
        q_d2 = d2;
        q_triangle = tri;
      } else if (d2 < runner_up_d2) {
        runner_up_d2 = d2;
      }
    }
  }
  const bool near_tie = sqrt(runner_up_d2) - sqrt(q_d2) < CORRESPONDENCE_TIE_M;
  return q_triangle | (near_tie ? CORRESPONDENCE_NEAR_TIE : 0u);
}

struct SurfacePoint {
  dvec3 point;     // on the surface
  dvec3 normal;    // of its triangle, unit
  double distance;
  int triangle;    // -1: none
};

SurfacePoint on_one_triangle(uint t, dvec3 p) {
  const uvec4 f = triangles[t];
  const dvec3 a = vertex_d(f.x), b = vertex_d(f.y), c = vertex_d(f.z);
  SurfacePoint s;
  s.point = closest_on_triangle_d(p, a, b, c);
  s.normal = normalize(cross(b - a, c - a));
  s.distance = length(p - s.point);
  s.triangle = int(t);
  return s;
}

// Whether q, on triangle f, lies on its boundary: a barycentric coordinate (by sub-areas) near 0.
bool on_boundary(uvec4 f, dvec3 q) {
  const dvec3 a = vertex_d(f.x), b = vertex_d(f.y), c = vertex_d(f.z);
  const double limit = 1e-9lf * length(cross(b - a, c - a));
  return length(cross(b - q, c - q)) <= limit || length(cross(c - q, a - q)) <= limit ||
         length(cross(a - q, b - q)) <= limit;
}

// sb::point_on_triangle: on an edge or a vertex, the triangles around t's vertices too, the
// nearest winning, ties (1e-12 m) to the smallest index.
SurfacePoint point_on_triangle(uint t, dvec3 p) {
  SurfacePoint best = on_one_triangle(t, p);
  const uvec4 f = triangles[t];
  if (!on_boundary(f, best.point)) return best;
  const double tie = 1e-12lf;
  for (uint corner = 0u; corner < 3u; ++corner) {
    const uint v = f[corner];
    for (uint k = ring_offsets[v]; k < ring_offsets[v + 1u]; ++k) {
      const int other = int(ring_triangles[k]);
      if (other == best.triangle) continue;
      const SurfacePoint q = on_one_triangle(uint(other), p);
      if (q.distance < best.distance - tie || (q.distance <= best.distance + tie && other < best.triangle)) best = q;
    }
  }
  return best;
}

// sb::closest_on_rings: the rings of `nearest` searched in double, then point_on_triangle.
SurfacePoint closest_on_rings(uvec4 nearest, dvec3 p) {
  int triangle = -1;
  double best = 0.0lf;
  for (uint m = 0u; m < CORRESPONDENCE_NEAREST; ++m) {
    const uint vertex = nearest[m];
    if (vertex == 0xffffffffu) break;
    for (uint k = ring_offsets[vertex]; k < ring_offsets[vertex + 1u]; ++k) {
      const uint t = ring_triangles[k];
      const uvec4 f = triangles[t];
      const dvec3 d = p - closest_on_triangle_d(p, vertex_d(f.x), vertex_d(f.y), vertex_d(f.z));
      const double e = dot(d, d);
      if (triangle < 0 || e < best) {
        best = e;
        triangle = int(t);
      }
    }
  }
  if (triangle >= 0) return point_on_triangle(uint(triangle), p);
  SurfacePoint none;
  none.point = dvec3(0.0lf);
  none.normal = dvec3(0.0lf);
  none.distance = 1e300lf;  // no triangle (a degenerate surface): beyond every cut-off
  none.triangle = -1;
  return none;
}

// The whole search for p (template frame). Every invocation of the workgroup must call it.
SurfacePoint closest_surface_point(dvec3 p, uint vertex_count) {
  const vec3 pf = vec3(p);
  const uvec4 nearest = nearest_vertices(pf, vertex_count);
  const uint picked = pick_triangle(pf, nearest);
  const uint triangle = picked & ~CORRESPONDENCE_NEAR_TIE;
  if ((picked & CORRESPONDENCE_NEAR_TIE) != 0u || triangle == CORRESPONDENCE_NO_TRIANGLE)
    return closest_on_rings(nearest, p);
  return point_on_triangle(triangle, p);
}

// A rigid pose (template -> camera) as 12 doubles: R row-major, then t.
dmat3 pose_rotation(uint at) {
  // dmat3 takes columns.
  return dmat3(pose_value(at + 0u), pose_value(at + 3u), pose_value(at + 6u), pose_value(at + 1u), pose_value(at + 4u),
               pose_value(at + 7u), pose_value(at + 2u), pose_value(at + 5u), pose_value(at + 8u));
}
dvec3 pose_translation(uint at) { return dvec3(pose_value(at + 9u), pose_value(at + 10u), pose_value(at + 11u)); }

// A camera-frame point in the template's frame: the pose's inverse applied, as the CPU does.
dvec3 to_template(uint at, dvec3 x) {
  const dmat3 inverse = transpose(pose_rotation(at));
  return inverse * x - inverse * pose_translation(at);
}

#endif
