#version 450
#extension GL_GOOGLE_include_directive : require
// Counts how often each element is visited, so a test can check the grid covers each exactly once.
#include "grid.glsl"
#include "testing/test_count_writes.h"

layout(std430, binding = TEST_COUNT_BINDING_WRITES) buffer Writes { uint writes[]; };

void main() {
  const uint i = sb_global_index();
  if (i < pc.count) atomicAdd(writes[i], 1u);
}
