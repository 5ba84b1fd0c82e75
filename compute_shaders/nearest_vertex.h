// For every cloud point, its nearest template vertex by brute force.
#ifndef SB_NEAREST_VERTEX_H
#define SB_NEAREST_VERTEX_H
#include "interface.h"

SB_CONSTANT(NEAREST_VERTEX_BINDING_POINTS, 0)    // vec4 per point (xyz, w unused)
SB_CONSTANT(NEAREST_VERTEX_BINDING_VERTICES, 1)  // vec4 per template vertex
SB_CONSTANT(NEAREST_VERTEX_BINDING_RESULT, 2)    // {uint index; float squared_distance;} per point

SB_PUSH_CONSTANTS_BEGIN(NearestVertexPush)
  uint point_count;
  uint vertex_count;
SB_PUSH_CONSTANTS_END(NearestVertexPush)

#endif
