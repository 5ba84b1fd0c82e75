// The closest template-surface triangle for every cloud point: the CORRESPONDENCE_NEAREST
// nearest template vertices by brute force (shared-memory tiles, ties to the smallest index),
// then the closest point on the triangles around those vertices (their one-rings: the nearest
// vertex's ring alone misses the closest triangle next to obtuse triangles). Written: the
// triangle, flagged where another triangle of those rings is within CORRESPONDENCE_TIE_M of
// as near (float cannot tell them apart), and the nearest vertices. The host finishes the point
// on the triangle in double (sb::point_on_triangle), and for a flagged point searches the
// rings again in double first: what the float search decides is which triangle, and only
// where the choice is clear.
#ifndef SB_SURFACE_CORRESPONDENCE_H
#define SB_SURFACE_CORRESPONDENCE_H
#include "interface.h"

SB_CONSTANT(CORRESPONDENCE_BINDING_POINTS, 0)          // vec4 per cloud point, camera frame
SB_CONSTANT(CORRESPONDENCE_BINDING_VERTICES, 1)        // vec4 per template vertex
SB_CONSTANT(CORRESPONDENCE_BINDING_TRIANGLES, 2)       // uvec4 per triangle (w unused)
SB_CONSTANT(CORRESPONDENCE_BINDING_RING_OFFSETS, 3)    // uint[vertex_count + 1]
SB_CONSTANT(CORRESPONDENCE_BINDING_RING_TRIANGLES, 4)  // uint: triangles around each vertex
SB_CONSTANT(CORRESPONDENCE_BINDING_TRIANGLE, 5)        // uint per point: its triangle | CORRESPONDENCE_NEAR_TIE
SB_CONSTANT(CORRESPONDENCE_BINDING_NEAREST, 6)         // uvec4 per point: its nearest vertices (0xffffffff: none)
SB_CONSTANT(CORRESPONDENCE_NEAREST, 4)
SB_CONSTANT(CORRESPONDENCE_NO_TRIANGLE, 0x7fffffffu)
SB_CONSTANT(CORRESPONDENCE_NEAR_TIE, 0x80000000u)
// Five times the float rounding of a distance to a point 3 m from the camera (2e-7 m), and far
// below anything the stages downstream resolve.
SB_CONSTANT_FLOAT(CORRESPONDENCE_TIE_M, 1e-6)

SB_PUSH_CONSTANTS_BEGIN(CorrespondencePush)
  float r00; float r01; float r02;  // camera -> template: p = R x + t
  float r10; float r11; float r12;
  float r20; float r21; float r22;
  float t0; float t1; float t2;
  uint point_count;
  uint vertex_count;
SB_PUSH_CONSTANTS_END(CorrespondencePush)

#endif
