#version 450
#extension GL_GOOGLE_include_directive : require
// See bend_search.h: the cloud's points by bucket. Counts and slots by integer atomics; the
// scan in one workgroup, each lane a run of buckets, then the lanes' totals in lane order.
#include "grid.glsl"
#include "bend_cells.glsl"

layout(std430, binding = BEND_GRID_BINDING_CLOUD) readonly buffer Cloud { dvec4 cloud[]; };
layout(std430, binding = BEND_GRID_BINDING_PARAMETERS) readonly buffer Parameters { double parameters[]; };
layout(std430, binding = BEND_GRID_BINDING_CURSORS) buffer Cursors { uint cursors[]; };
layout(std430, binding = BEND_GRID_BINDING_STARTS) buffer Starts { uint starts[]; };
layout(std430, binding = BEND_GRID_BINDING_POINTS) writeonly buffer Points { uint points[]; };

shared uint lane_totals[BEND_WORKGROUP];

void main() {
  const uint i = sb_global_index();
  if (pc.mode == BEND_GRID_MODE_CLEAR) {
    if (i < BEND_GRID_CELLS) cursors[i] = 0u;
  } else if (pc.mode == BEND_GRID_MODE_SCAN) {
    const uint lane = gl_LocalInvocationID.x;
    const uint run = BEND_GRID_CELLS / BEND_WORKGROUP;
    uint total = 0u;
    for (uint b = lane * run; b < (lane + 1u) * run; ++b) total += cursors[b];
    lane_totals[lane] = total;
    barrier();
    uint start = 0u;
    for (uint l = 0u; l < lane; ++l) start += lane_totals[l];
    for (uint b = lane * run; b < (lane + 1u) * run; ++b) {
      const uint count = cursors[b];
      starts[b] = start;
      cursors[b] = start;
      start += count;
    }
    if (lane == BEND_WORKGROUP - 1u) starts[BEND_GRID_CELLS] = start;
  } else if (i < pc.point_count) {
    const dvec3 p = cloud[i].xyz;
    if (!bend_point_usable(p)) return;
    const uint bucket = bend_bucket(bend_cell(p, parameters[BEND_PARAMETER_CELL]));
    if (pc.mode == BEND_GRID_MODE_COUNT)
      atomicAdd(cursors[bucket], 1u);
    else
      points[atomicAdd(cursors[bucket], 1u)] = i;
  }
}
