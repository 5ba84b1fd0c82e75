#version 450
#extension GL_GOOGLE_include_directive : require
// See icp.h: each point's terms of the normal equations, summed per workgroup in a fixed order.
#include "grid.glsl"
#include "icp.h"

layout(std430, binding = ICP_BINDING_POINTS) readonly buffer Points { dvec4 points[]; };
layout(std430, binding = ICP_BINDING_VERTICES) readonly buffer Vertices { dvec4 vertices[]; };
layout(std430, binding = ICP_BINDING_TRIANGLES) readonly buffer Triangles { uvec4 triangles[]; };
layout(std430, binding = ICP_BINDING_RING_OFFSETS) readonly buffer RingOffsets { uint ring_offsets[]; };
layout(std430, binding = ICP_BINDING_RING_TRIANGLES) readonly buffer RingTriangles { uint ring_triangles[]; };
layout(std430, binding = ICP_BINDING_STATE) readonly buffer State { double state[]; };
layout(std430, binding = ICP_BINDING_PARTIALS) writeonly buffer Partials { double partials[]; };

double pose_value(uint i) { return state[ICP_STATE_POSE + i]; }

#define WORKGROUP_SUMS_TERMS ICP_TERMS
#define WORKGROUP_SUMS_LANES ICP_WORKGROUP
#include "workgroup_sums.glsl"
#include "surface_search.glsl"

void main() {
  // Uniform across the dispatch: a finished state leaves every later iteration out.
  const uint status = uint(state[ICP_STATE_STATUS]);
  if (status >= ICP_FAILED_FEW_INLIERS || (status == ICP_CONVERGED && pc.mode == ICP_MODE_ITERATE)) return;
  const uint i = sb_global_index();
  const bool in_range = i < pc.point_count;
  const dvec3 p = to_template(ICP_STATE_POSE, in_range ? points[i].xyz : dvec3(0.0lf));
  for (uint term = 0u; term < ICP_TERMS; ++term) put_term(term, 0.0lf);

  if (pc.mode == ICP_MODE_CENTRE) {
    if (in_range) {
      put_term(0u, p.x);
      put_term(1u, p.y);
      put_term(2u, p.z);
      put_term(3u, 1.0lf);
    }
  } else {
    const SurfacePoint q = closest_surface_point(p, pc.vertex_count);
    const double cutoff = state[ICP_STATE_MAX_DISTANCE];
    if (in_range && q.triangle >= 0 && q.distance < cutoff) {
      const double d = q.distance;
      const double u = d / cutoff;
      const double w = (1.0lf - u * u) * (1.0lf - u * u);
      // The distance-to-surface gradient: along p - q (the face normal where q is inside a
      // face; the right direction where q is on an edge or a vertex).
      const dvec3 n = d > 1e-7lf ? (p - q.point) / d : q.normal;
      const dvec3 centre = dvec3(state[ICP_STATE_CENTRE], state[ICP_STATE_CENTRE + 1u], state[ICP_STATE_CENTRE + 2u]);
      const dvec3 turn = cross(p - centre, n);
      const double J[6] = double[6](turn.x, turn.y, turn.z, n.x, n.y, n.z);
      const double r = dot(n, p - q.point);
      uint term = 0u;
      for (uint a = 0u; a < 6u; ++a)
        for (uint b = a; b < 6u; ++b) put_term(term++, w * J[a] * J[b]);
      for (uint a = 0u; a < 6u; ++a) put_term(ICP_TERM_JTR + a, w * r * J[a]);
      put_term(ICP_TERM_WEIGHT, w);
      put_term(ICP_TERM_INLIERS, 1.0lf);
      put_term(ICP_TERM_INLIER_SQUARED, d * d);
    }
  }
  sum_lanes();
  const uint lane = gl_LocalInvocationID.x;
  if (lane < ICP_TERMS) partials[sb_workgroup_index() * ICP_TERMS + lane] = lane_total(lane);
}
