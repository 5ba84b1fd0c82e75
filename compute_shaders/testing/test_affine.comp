#version 450
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
#include "testing/test_affine.h"

layout(std430, binding = TEST_AFFINE_BINDING_SRC) readonly buffer Src { float src[]; };
layout(std430, binding = TEST_AFFINE_BINDING_DST) writeonly buffer Dst { float dst[]; };

void main() {
  const uint i = sb_global_index();
  if (i < pc.count) dst[i] = src[i] * pc.scale + pc.offset;
}
