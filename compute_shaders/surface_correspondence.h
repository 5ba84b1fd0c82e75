// Closest template-surface point for every cloud point: the CORRESPONDENCE_NEAREST nearest
// template vertices by brute force (shared-memory tiles, ties to the smallest index), then the
// closest point on the triangles around those vertices (their one-rings: the nearest vertex's
// ring alone misses the closest triangle next to obtuse triangles). Optionally also each point's contribution to
// the point-to-plane ICP normal equations, ICP_COLUMNS floats in column-major (SoA) layout.
#ifndef SB_SURFACE_CORRESPONDENCE_H
#define SB_SURFACE_CORRESPONDENCE_H
#include "interface.h"

SB_CONSTANT(CORRESPONDENCE_BINDING_POINTS, 0)          // vec4 per cloud point, camera frame
SB_CONSTANT(CORRESPONDENCE_BINDING_VERTICES, 1)        // vec4 per template vertex
SB_CONSTANT(CORRESPONDENCE_BINDING_TRIANGLES, 2)       // uvec4 per triangle (w unused)
SB_CONSTANT(CORRESPONDENCE_BINDING_RING_OFFSETS, 3)    // uint[vertex_count + 1]
SB_CONSTANT(CORRESPONDENCE_BINDING_RING_TRIANGLES, 4)  // uint: triangles around each vertex
SB_CONSTANT(CORRESPONDENCE_BINDING_RESULT, 5)          // {vec4 closest_distance; vec4 normal_triangle} per point
SB_CONSTANT(CORRESPONDENCE_BINDING_CONTRIBUTIONS, 6)   // float[ICP_COLUMNS * point_count]

// Columns: 0..20 upper triangle (row-major) of w J J^T, 21..26 w J r, 27 w, 28 inlier (0/1),
// 29 inlier squared distance; J = [(p - c) x g, g], r = g . (p - q) = |p - q| with
// g = (p - q) / |p - q| (the distance gradient; the face normal where p is on the surface),
// w = Tukey(|p - q|) (Gauss-Newton on the robust point-to-surface distance).
SB_CONSTANT(ICP_COLUMNS, 30)
SB_CONSTANT(CORRESPONDENCE_NEAREST, 4)

SB_PUSH_CONSTANTS_BEGIN(CorrespondencePush)
  float r00; float r01; float r02;  // camera -> template: p = R x + t
  float r10; float r11; float r12;
  float r20; float r21; float r22;
  float t0; float t1; float t2;
  float c0; float c1; float c2;     // linearisation centre (template frame)
  uint point_count;
  uint vertex_count;
  float max_distance;               // Tukey cut-off and inlier distance (m)
  uint write_contributions;         // 0: correspondences only
SB_PUSH_CONSTANTS_END(CorrespondencePush)

#endif
