#version 450
#extension GL_GOOGLE_include_directive : require
// Fixed-order sum, one pass. Workgroup w loads input[w*WG + i] (0 past the end) into shared
// memory and adds pairs at halving strides: s[i] += s[i + stride] for stride = WG/2, ..., 1.
// The tree depends only on WG (a power of two), never on scheduling, so every run is bitwise
// equal; sb::CpuFixedOrderSum reproduces it in float.
#include "grid.glsl"
#include "reduce_sum.h"

layout(std430, binding = REDUCE_SUM_BINDING_INPUT) readonly buffer Input { float input_values[]; };
layout(std430, binding = REDUCE_SUM_BINDING_PARTIALS) writeonly buffer Partials { float partials[]; };

shared float s[gl_WorkGroupSize.x];

void main() {
  const uint i = gl_LocalInvocationID.x;
  const uint g = sb_global_index();
  s[i] = g < pc.count ? input_values[g] : 0.0;
  barrier();
  for (uint stride = gl_WorkGroupSize.x / 2; stride > 0; stride /= 2) {
    if (i < stride) s[i] += s[i + stride];
    barrier();
  }
  const uint w = sb_workgroup_index();
  if (i == 0 && w * gl_WorkGroupSize.x < pc.count) partials[w] = s[0];
}
