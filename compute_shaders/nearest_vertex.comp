#version 450
#extension GL_GOOGLE_include_directive : require
// Nearest template vertex per point. Vertices stream through shared memory one workgroup-sized
// tile at a time; each invocation scans them in index order and keeps the first strict minimum,
// so ties go to the smallest index. Each invocation writes only its own result.
#include "grid.glsl"
#include "nearest_vertex.h"

layout(std430, binding = NEAREST_VERTEX_BINDING_POINTS) readonly buffer Points { vec4 points[]; };
layout(std430, binding = NEAREST_VERTEX_BINDING_VERTICES) readonly buffer Vertices { vec4 vertices[]; };
struct Nearest {
  uint index;
  float squared_distance;
};
layout(std430, binding = NEAREST_VERTEX_BINDING_RESULT) writeonly buffer Result { Nearest result[]; };

shared vec3 tile[gl_WorkGroupSize.x];

void main() {
  const uint p = sb_global_index();
  const uint lane = gl_LocalInvocationID.x;
  // Out-of-range invocations still load tiles: barrier() needs the whole workgroup.
  const vec3 point = p < pc.point_count ? points[p].xyz : vec3(0.0);
  uint best_index = 0xffffffffu;
  float best = 1.0 / 0.0;
  for (uint base = 0; base < pc.vertex_count; base += gl_WorkGroupSize.x) {
    const uint v = base + lane;
    if (v < pc.vertex_count) tile[lane] = vertices[v].xyz;
    barrier();
    const uint n = min(gl_WorkGroupSize.x, pc.vertex_count - base);
    for (uint k = 0; k < n; ++k) {
      const vec3 d = point - tile[k];
      const float d2 = dot(d, d);
      if (d2 < best) {
        best = d2;
        best_index = base + k;
      }
    }
    barrier();
  }
  if (p < pc.point_count) result[p] = Nearest(best_index, best);
}
