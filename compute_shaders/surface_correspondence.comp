#version 450
#extension GL_GOOGLE_include_directive : require
// See surface_correspondence.h. Each invocation handles one cloud point and writes only its
// own result and contribution entries; no atomics. sb::CpuSurfaceCorrespondence is the
// reference (the same algorithm in double).
#include "grid.glsl"
#include "surface_correspondence.h"

layout(std430, binding = CORRESPONDENCE_BINDING_POINTS) readonly buffer Points { vec4 points[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_VERTICES) readonly buffer Vertices { vec4 vertices[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_TRIANGLES) readonly buffer Triangles { uvec4 triangles[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_RING_OFFSETS) readonly buffer RingOffsets { uint ring_offsets[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_RING_TRIANGLES) readonly buffer RingTriangles { uint ring_triangles[]; };
struct Correspondence {
  vec4 closest_distance;
  vec4 normal_triangle;  // w: the triangle index, as uint bits
};
layout(std430, binding = CORRESPONDENCE_BINDING_RESULT) writeonly buffer Result { Correspondence result[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_CONTRIBUTIONS) writeonly buffer Contributions { float contributions[]; };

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
  const uint nearest[CORRESPONDENCE_NEAREST] = uint[CORRESPONDENCE_NEAREST](n0, n1, n2, n3);
  vec3 q = vertices[n0].xyz;
  float q_d2 = e0;
  uint q_triangle = 0xffffffffu;
  vec3 normal = vec3(0.0);
  for (uint m = 0u; m < CORRESPONDENCE_NEAREST; ++m) {
    const uint vertex = nearest[m];
    if (vertex == 0xffffffffu) break;
    for (uint k = ring_offsets[vertex]; k < ring_offsets[vertex + 1u]; ++k) {
      const uint tri = ring_triangles[k];
      const uvec4 f = triangles[tri];
      const vec3 a = vertices[f.x].xyz, b = vertices[f.y].xyz, c = vertices[f.z].xyz;
      const vec3 x = closest_on_triangle(p, a, b, c);
      const vec3 d = p - x;
      const float d2 = dot(d, d);
      if (q_triangle == 0xffffffffu || d2 < q_d2) {
        q = x;
        q_d2 = d2;
        q_triangle = tri;
        normal = normalize(cross(b - a, c - a));
      }
    }
  }
  const float distance = sqrt(q_d2);
  result[i] = Correspondence(vec4(q, distance), vec4(normal, uintBitsToFloat(q_triangle)));

  if (pc.write_contributions == 0u) return;
  const float cutoff = pc.max_distance;
  const float u = distance / cutoff;
  const float w = distance < cutoff ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
  const vec3 c = vec3(pc.c0, pc.c1, pc.c2);
  // The distance-to-surface gradient: along p - q (the face normal where q is inside a face,
  // the right direction where q is on an edge or a vertex), so r = distance.
  const vec3 g = distance > 1e-7 ? (p - q) / distance : normal;
  const float r = dot(g, p - q);
  const vec3 pxg = cross(p - c, g);
  const float j[6] = float[6](pxg.x, pxg.y, pxg.z, g.x, g.y, g.z);
  const uint N = pc.point_count;
  uint column = 0u;
  for (uint a = 0u; a < 6u; ++a) {
    for (uint b = a; b < 6u; ++b) {
      contributions[column * N + i] = w * j[a] * j[b];
      ++column;
    }
  }
  for (uint a = 0u; a < 6u; ++a) contributions[(21u + a) * N + i] = w * j[a] * r;
  const bool inlier = distance < cutoff;
  contributions[27u * N + i] = w;
  contributions[28u * N + i] = inlier ? 1.0 : 0.0;
  contributions[29u * N + i] = inlier ? q_d2 : 0.0;
}
