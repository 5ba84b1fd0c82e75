#version 450
#extension GL_GOOGLE_include_directive : require
// See curve_score.h: the winning hypothesis (most inliers, ties to the lowest index), one
// workgroup, each lane over a fixed stride of the scores, then a tree: the same winner as the
// host's scan in any order of execution.
#include "grid.glsl"
#include "curve_score.h"

layout(std430, binding = CURVE_BEST_BINDING_SCORES) readonly buffer Scores { uint scores[]; };
layout(std430, binding = CURVE_BEST_BINDING_BEST) writeonly buffer Best { uint best[]; };

shared uvec2 lane_best[CURVE_BEST_WORKGROUP];  // (index, inliers)

bool better(uvec2 a, uvec2 b) { return a.y > b.y || (a.y == b.y && a.x < b.x); }

void main() {
  const uint lane = gl_LocalInvocationID.x;
  uvec2 mine = uvec2(0xffffffffu, 0u);
  for (uint h = lane; h < pc.hypotheses; h += CURVE_BEST_WORKGROUP) {
    const uvec2 candidate = uvec2(h, scores[h]);
    if (mine.x == 0xffffffffu || better(candidate, mine)) mine = candidate;
  }
  lane_best[lane] = mine;
  barrier();
  for (uint stride = CURVE_BEST_WORKGROUP / 2u; stride > 0u; stride >>= 1u) {
    if (lane < stride) {
      const uvec2 other = lane_best[lane + stride];
      if (other.x != 0xffffffffu && (lane_best[lane].x == 0xffffffffu || better(other, lane_best[lane])))
        lane_best[lane] = other;
    }
    barrier();
  }
  if (lane == 0u) {
    best[0] = lane_best[0].x;
    best[1] = lane_best[0].y;
  }
}
