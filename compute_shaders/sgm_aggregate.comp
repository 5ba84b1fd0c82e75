#version 450
#extension GL_GOOGLE_include_directive : require
// SGM, step 3: the path costs of one direction, one workgroup a line of the region. Each
// invocation owns disparity pairs (a 32-bit word of the sums); the previous step's costs and
// minima are in shared memory, double-buffered, so a step needs one barrier.
#include "grid.glsl"
#include "sgm.h"

layout(std430, binding = SGM_AGGREGATE_BINDING_CENSUS) readonly buffer Census { uint census[]; };
layout(std430, binding = SGM_AGGREGATE_BINDING_SUMS) buffer Sums { uint sums[]; };

shared uint path_cost[2][SGM_MAX_DISPARITIES];
shared uint path_min[2][gl_WorkGroupSize.x];

const uint kFar = 0x7fffffffu;

uint cost(int x, int y, uint k) {
  const int xr = x - (pc.dmin + int(k));
  if (xr < 0 || xr >= int(pc.width)) return SGM_CENSUS_BITS;
  const uint row = uint(y) * pc.width;
  return bitCount(census[row + uint(x)] ^ census[pc.width * pc.height + row + uint(xr)]);
}

void main() {
  const uint line = sb_workgroup_index();
  const uint lid = gl_LocalInvocationID.x;
  const bool horizontal = pc.path == SGM_PATH_LEFT_TO_RIGHT || pc.path == SGM_PATH_RIGHT_TO_LEFT;
  const bool forward = pc.path == SGM_PATH_LEFT_TO_RIGHT || pc.path == SGM_PATH_TOP_TO_BOTTOM;
  const uint lines = horizontal ? pc.rh : pc.rw, steps = horizontal ? pc.rw : pc.rh;
  if (line >= lines) return;  // the whole workgroup: no barrier is left waiting
  uint previous_min = 0u;
  for (uint step = 0u; step < steps; ++step) {
    const uint along = forward ? step : steps - 1u - step;
    const uint lx = horizontal ? along : line, ly = horizontal ? line : along;
    const int x = int(pc.x0 + lx), y = int(pc.y0 + ly);
    const uint now = step & 1u, before = now ^ 1u;
    uint minimum = kFar;
    for (uint p = lid; p < pc.pairs; p += gl_WorkGroupSize.x) {
      uint word = 0u;
      for (uint half_index = 0u; half_index < 2u; ++half_index) {
        const uint k = 2u * p + half_index;
        if (k >= pc.disparities) break;
        uint l = cost(x, y, k);
        if (step > 0u) {
          const uint below = k > 0u ? path_cost[before][k - 1u] + pc.p1 : kFar;
          const uint above = k + 1u < pc.disparities ? path_cost[before][k + 1u] + pc.p1 : kFar;
          l += min(min(path_cost[before][k], min(below, above)), previous_min + pc.p2) - previous_min;
        }
        path_cost[now][k] = l;
        minimum = min(minimum, l);
        word |= l << (16u * half_index);
      }
      const uint idx = (ly * pc.rw + lx) * pc.pairs + p;
      // Each half stays below 2^16 (4 (SGM_CENSUS_BITS + P2)), so the packed words add without carries.
      sums[idx] = pc.path == SGM_PATH_LEFT_TO_RIGHT ? word : sums[idx] + word;
    }
    path_min[now][lid] = minimum;
    memoryBarrierShared();
    barrier();
    previous_min = kFar;
    for (uint i = 0u; i < gl_WorkGroupSize.x; ++i) previous_min = min(previous_min, path_min[now][i]);
  }
}
