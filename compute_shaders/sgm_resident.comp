#version 450
#extension GL_GOOGLE_include_directive : require
// SGM's written points, as the GPU point stages read a DeviceCloud (dvec4): the float point
// widened exactly, so ICP and the second pruning see what the host's copy of the cloud holds.
#include "grid.glsl"
#include "sgm.h"

layout(std430, binding = SGM_RESIDENT_BINDING_ROWS) readonly buffer Rows { uint rows[]; };
layout(std430, binding = SGM_RESIDENT_BINDING_CLOUD) readonly buffer Cloud { uvec4 cloud[]; };
layout(std430, binding = SGM_RESIDENT_BINDING_POINTS) writeonly buffer Points { dvec4 points[]; };

void main() {
  const uint item = sb_global_index();
  if (item >= pc.item_count || item >= rows[SGM_ROWS_TOTAL(pc.rh)]) return;
  points[item] = dvec4(dvec3(uintBitsToFloat(cloud[item].xyz)), 0.0lf);
}
