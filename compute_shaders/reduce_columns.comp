#version 450
#extension GL_GOOGLE_include_directive : require
// Fixed-order sum of many columns, one pass (see reduce_columns.h and reduce_sum.comp).
#include "grid.glsl"
#include "reduce_columns.h"

layout(std430, binding = REDUCE_COLUMNS_BINDING_INPUT) readonly buffer Input { float input_values[]; };
layout(std430, binding = REDUCE_COLUMNS_BINDING_PARTIALS) writeonly buffer Partials { float partials[]; };

shared float s[gl_WorkGroupSize.x];

void main() {
  const uint i = gl_LocalInvocationID.x;
  const uint g = sb_workgroup_index();
  const bool in_range = g < pc.columns * pc.groups;
  const uint column = in_range ? g / pc.groups : 0u;
  const uint w = in_range ? g % pc.groups : 0u;
  const uint e = w * gl_WorkGroupSize.x + i;
  s[i] = in_range && e < pc.count ? input_values[column * pc.in_stride + e] : 0.0;
  barrier();
  for (uint stride = gl_WorkGroupSize.x / 2; stride > 0; stride /= 2) {
    if (i < stride) s[i] += s[i + stride];
    barrier();
  }
  if (i == 0 && in_range) partials[column * pc.out_stride + w] = s[0];
}
