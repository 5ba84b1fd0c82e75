#version 450
#extension GL_GOOGLE_include_directive : require
// See surface_correspondence.h. No atomics: each invocation writes its own point's entry.
#include "grid.glsl"
#include "surface_correspondence.h"

layout(std430, binding = CORRESPONDENCE_BINDING_POINTS) readonly buffer Points { dvec4 points[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_VERTICES) readonly buffer Vertices { dvec4 vertices[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_TRIANGLES) readonly buffer Triangles { uvec4 triangles[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_RING_OFFSETS) readonly buffer RingOffsets { uint ring_offsets[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_RING_TRIANGLES) readonly buffer RingTriangles { uint ring_triangles[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_POSE) readonly buffer Pose { double pose[]; };
layout(std430, binding = CORRESPONDENCE_BINDING_CLOSEST) writeonly buffer Closest { dvec4 closest[]; };

double pose_value(uint i) { return pose[i]; }

#include "surface_search.glsl"

void main() {
  const uint i = sb_global_index();
  // Out-of-range invocations still search (the tiles' barriers need everyone).
  const dvec3 p = to_template(0u, i < pc.point_count ? points[i].xyz : dvec3(0.0lf));
  const SurfacePoint q = closest_surface_point(p, pc.vertex_count);
  if (i >= pc.point_count) return;
  closest[2u * i] = dvec4(q.point, q.distance);
  closest[2u * i + 1u] = dvec4(q.normal, double(q.triangle));
}
