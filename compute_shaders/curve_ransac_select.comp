#version 450
#extension GL_GOOGLE_include_directive : require
// See curve_ransac.h: one workgroup keeps the best of curve_ransac.comp's per-workgroup bests
// (each lane a strided share, then a tree over the lanes), then writes it with its sample (as
// curve_ransac_draw.comp drew it).
#include "grid.glsl"
#include "curve_ransac.h"

layout(std430, binding = CURVE_BINDING_SAMPLES) readonly buffer Samples { uint samples[]; };
layout(std430, binding = CURVE_BINDING_PARTIALS) readonly buffer Partials { uvec2 partials[]; };
layout(std430, binding = CURVE_BINDING_RESULT) writeonly buffer Result { uint result[]; };

shared uvec2 best[CURVE_WORKGROUP];

// (inliers, hypothesis): most inliers, ties to the lowest hypothesis.
bool better(uvec2 a, uvec2 b) { return a.x > b.x || (a.x == b.x && a.y < b.y); }

void main() {
  const uint lane = gl_LocalInvocationID.x;
  uvec2 mine = uvec2(0u, 0xffffffffu);  // no hypothesis: loses to any
  for (uint g = lane; g < pc.group_count; g += CURVE_WORKGROUP)
    if (better(partials[g], mine)) mine = partials[g];
  best[lane] = mine;
  barrier();
  for (uint stride = CURVE_WORKGROUP / 2u; stride > 0u; stride >>= 1u) {
    if (lane < stride && better(best[lane + stride], best[lane])) best[lane] = best[lane + stride];
    barrier();
  }
  if (lane != 0u) return;
  const uint winner = best[0].y;
  result[CURVE_RESULT_HYPOTHESIS] = winner;
  result[CURVE_RESULT_INLIERS] = best[0].x;
  for (uint k = 0u; k < CURVE_SAMPLE_SIZE; ++k)
    result[CURVE_RESULT_SAMPLE + k] = samples[winner * CURVE_SAMPLE_SIZE + k];
}
