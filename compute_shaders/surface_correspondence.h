// The closest template-surface point for every cloud point (compute_shaders/surface_search.glsl;
// sb::CpuSurfaceCorrespondence is the reference): the search in float, the point on the
// triangle in double, one invocation a point writing only its own entry.
#ifndef SB_SURFACE_CORRESPONDENCE_H
#define SB_SURFACE_CORRESPONDENCE_H
#include "surface_search.h"

SB_CONSTANT(CORRESPONDENCE_BINDING_POINTS, 0)          // dvec4 per cloud point, camera frame
SB_CONSTANT(CORRESPONDENCE_BINDING_VERTICES, 1)        // dvec4 per template vertex
SB_CONSTANT(CORRESPONDENCE_BINDING_TRIANGLES, 2)       // uvec4 per triangle (w unused)
SB_CONSTANT(CORRESPONDENCE_BINDING_RING_OFFSETS, 3)    // uint[vertex_count + 1]
SB_CONSTANT(CORRESPONDENCE_BINDING_RING_TRIANGLES, 4)  // uint: triangles around each vertex
SB_CONSTANT(CORRESPONDENCE_BINDING_POSE, 5)            // double[POSE_DOUBLES]: template -> camera
SB_CONSTANT(CORRESPONDENCE_BINDING_CLOSEST, 6)         // 2 dvec4 per point: point, distance; normal, triangle

SB_PUSH_CONSTANTS_BEGIN(CorrespondencePush)
  uint point_count;
  uint vertex_count;
SB_PUSH_CONSTANTS_END(CorrespondencePush)

#endif
