#version 450
#extension GL_GOOGLE_include_directive : require
// SGM, step 3: the path costs of one direction, one workgroup a line of the region (a row, a
// column or a diagonal). Each invocation owns disparity pairs (a 32-bit word of the sums); the
// previous step's costs and minima are in shared memory, double-buffered, so a step needs one
// barrier.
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
  const int path = int(pc.path), rw = int(pc.rw), rh = int(pc.rh);
  const ivec2 d = ivec2(sgm_path_dx(path), sgm_path_dy(path));
  if (int(line) >= sgm_path_line_count(path, rw, rh)) return;  // the whole workgroup: no barrier is left waiting
  const ivec2 start = ivec2(sgm_line_start_x(path, rw, rh, int(line)), sgm_line_start_y(path, rh, int(line)));
  // Steps until the line leaves the region, along each axis it moves on.
  const int steps_x = d.x > 0 ? rw - start.x : d.x < 0 ? start.x + 1 : 1 << 30;
  const int steps_y = d.y > 0 ? rh - start.y : d.y < 0 ? start.y + 1 : 1 << 30;
  const uint steps = uint(min(steps_x, steps_y));
  uint previous_min = 0u;
  for (uint step = 0u; step < steps; ++step) {
    const uint lx = uint(start.x + int(step) * d.x), ly = uint(start.y + int(step) * d.y);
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
      // Each half stays below 2^16 (paths x (SGM_CENSUS_BITS + P2)), so the packed words add without carries.
      sums[idx] = pc.path == SGM_PATH_LEFT_TO_RIGHT ? word : sums[idx] + word;
    }
    path_min[now][lid] = minimum;
    memoryBarrierShared();
    barrier();
    previous_min = kFar;
    for (uint i = 0u; i < gl_WorkGroupSize.x; ++i) previous_min = min(previous_min, path_min[now][i]);
  }
}
