#version 450
#extension GL_GOOGLE_include_directive : require
// Motion mask, one uint (4 pixels) per invocation: integer arithmetic only, so the CPU
// reference (sb::CpuMotionMask) matches it bit for bit.
#include "grid.glsl"
#include "motion_mask.h"

layout(std430, binding = MOTION_MASK_BINDING_PREVIOUS) readonly buffer Previous { uint previous_words[]; };
layout(std430, binding = MOTION_MASK_BINDING_CURRENT) readonly buffer Current { uint current_words[]; };
layout(std430, binding = MOTION_MASK_BINDING_MASK) writeonly buffer Mask { uint mask_words[]; };

uint pixel(uint word, uint byte_index) { return (word >> (8u * byte_index)) & 0xffu; }

uint abs_difference(uint idx) {
  const uint a = pixel(previous_words[idx >> 2], idx & 3u);
  const uint b = pixel(current_words[idx >> 2], idx & 3u);
  return a > b ? a - b : b - a;
}

void main() {
  const uint w = sb_global_index();
  if (w >= pc.word_count) return;
  const uint pixel_count = pc.width * pc.height;
  const int r = int(pc.radius);
  uint out_word = 0u;
  for (uint k = 0u; k < 4u; ++k) {
    const uint idx = 4u * w + k;
    if (idx >= pixel_count) break;
    const int x = int(idx % pc.width), y = int(idx / pc.width);
    uint largest = 0u;
    for (int dy = -r; dy <= r; ++dy) {
      const int yy = y + dy;
      if (yy < 0 || yy >= int(pc.height)) continue;
      for (int dx = -r; dx <= r; ++dx) {
        const int xx = x + dx;
        if (xx < 0 || xx >= int(pc.width)) continue;
        largest = max(largest, abs_difference(uint(yy) * pc.width + uint(xx)));
      }
    }
    if (largest > pc.threshold) out_word |= 0xffu << (8u * k);
  }
  mask_words[w] = out_word;
}
