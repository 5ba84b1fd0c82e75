#version 450
#extension GL_GOOGLE_include_directive : require
// See surface_correspondence.h. Each invocation handles one cloud point and writes only its
// own entry; no atomics. sb::CpuSurfaceCorrespondence is the
// reference (the same algorithm in double).
#include "grid.glsl"
#include "surface_correspondence.h"

layout(std430, binding = CORRESPONDENCE_BINDING_POINTS) readonly buffer Points { vec4 points[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_VERTICES) readonly buffer Vertices { vec4 vertices[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_TRIANGLES) readonly buffer Triangles { uvec4 triangles[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_RING_OFFSETS) readonly buffer RingOffsets { uint ring_offsets[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_RING_TRIANGLES) readonly buffer RingTriangles { uint ring_triangles[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_TRIANGLE) writeonly buffer Picked { uint picked[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_NEAREST) writeonly buffer Nearest { uvec4 nearest_vertices[]; };

shared vec3 tile[gl_WorkGroupSize.x];

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
vec3 closest_on_triangle(vec3 p, vec3 a, vec3 b, vec3 c) {
  const vec3 ab = b - a, ac = c - a, ap = p - a;
  const float d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const vec3 bp = p - b;
  const float d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const vec3 cp = p - c;
  const float d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const float denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

void main() {
  const uint i = sb_global_index();
  const uint lane = gl_LocalInvocationID.x;
  const mat3 R = mat3(pc.r00, pc.r10, pc.r20, pc.r01, pc.r11, pc.r21, pc.r02, pc.r12, pc.r22);  // column-major
  const vec3 t = vec3(pc.t0, pc.t1, pc.t2);
  const vec3 p = i < pc.point_count ? R * points[i].xyz + t : vec3(0.0);

  // The CORRESPONDENCE_NEAREST nearest vertices, sorted (ties to the smaller index); out-of-range
  // invocations still load tiles (barrier needs everyone).
  // Four scalars each, not arrays: dynamically indexed arrays spill on lavapipe.
  uint n0 = 0xffffffffu, n1 = 0xffffffffu, n2 = 0xffffffffu, n3 = 0xffffffffu;
  float e0 = 1.0 / 0.0, e1 = 1.0 / 0.0, e2 = 1.0 / 0.0, e3 = 1.0 / 0.0;
  for (uint base = 0; base < pc.vertex_count; base += gl_WorkGroupSize.x) {
    const uint v = base + lane;
    if (v < pc.vertex_count) tile[lane] = vertices[v].xyz;
    barrier();
    const uint n = min(gl_WorkGroupSize.x, pc.vertex_count - base);
    for (uint k = 0; k < n; ++k) {
      const vec3 d = p - tile[k];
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
  if (i >= pc.point_count) return;

  // Closest point on the rings of those vertices, in order; ties to the first triangle seen.
  // The runner-up's distance (another triangle) says whether float can tell them apart.
  const uint nearest[CORRESPONDENCE_NEAREST] = uint[CORRESPONDENCE_NEAREST](n0, n1, n2, n3);
  float q_d2 = 1.0 / 0.0, runner_up_d2 = 1.0 / 0.0;
  uint q_triangle = CORRESPONDENCE_NO_TRIANGLE;
  for (uint m = 0u; m < CORRESPONDENCE_NEAREST; ++m) {
    const uint vertex = nearest[m];
    if (vertex == 0xffffffffu) break;
    for (uint k = ring_offsets[vertex]; k < ring_offsets[vertex + 1u]; ++k) {
      const uint tri = ring_triangles[k];
      if (tri == q_triangle) continue;  // rings overlap: a triangle seen again is no runner-up
      const uvec4 f = triangles[tri];
      const vec3 d = p - closest_on_triangle(p, vertices[f.x].xyz, vertices[f.y].xyz, vertices[f.z].xyz);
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
  picked[i] = q_triangle | (near_tie ? CORRESPONDENCE_NEAR_TIE : 0u);
  nearest_vertices[i] = uvec4(n0, n1, n2, n3);
}
