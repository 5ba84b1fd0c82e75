#version 450
#extension GL_GOOGLE_include_directive : require
// See curve_ransac.h: hypothesis h's sample, drawn from (seed, h) alone; sb::draw_curve_sample
// is the reference.
#include "grid.glsl"
#include "curve_ransac.h"
#include "philox.glsl"

layout(std430, binding = CURVE_BINDING_COUNT) readonly buffer Count { uint point_count; };
layout(std430, binding = CURVE_BINDING_SAMPLES) writeonly buffer Samples { uint samples[]; };

void main() {
  const uint h = sb_global_index();
  if (h >= pc.hypotheses) return;
  if (point_count < CURVE_SAMPLE_SIZE) {  // too few made on the device: nothing to draw, scores 0
    for (uint j = 0u; j < CURVE_SAMPLE_SIZE; ++j) samples[h * CURVE_SAMPLE_SIZE + j] = 0u;
    return;
  }
  uint drawn[CURVE_SAMPLE_SIZE];
  uint k = 0u;
  uvec4 block = uvec4(0u);
  for (uint draw = 0u; draw < CURVE_MAX_DRAWS && k < CURVE_SAMPLE_SIZE; ++draw) {
    if (draw % 4u == 0u) block = philox4x32_10(uvec4(h, draw / 4u, 0u, 0u), uvec2(pc.seed_low, pc.seed_high));
    uint index, low;
    umulExtended(block[draw % 4u], point_count, index, low);
    bool fresh = true;
    for (uint j = 0u; j < k; ++j) fresh = fresh && drawn[j] != index;
    if (fresh) drawn[k++] = index;
  }
  for (uint index = 0u; k < CURVE_SAMPLE_SIZE; ++index) {
    bool fresh = true;
    for (uint j = 0u; j < k; ++j) fresh = fresh && drawn[j] != index;
    if (fresh) drawn[k++] = index;
  }
  for (uint j = 0u; j < CURVE_SAMPLE_SIZE; ++j) samples[h * CURVE_SAMPLE_SIZE + j] = drawn[j];
}
