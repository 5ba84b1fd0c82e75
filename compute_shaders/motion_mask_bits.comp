#version 450
#extension GL_GOOGLE_include_directive : require
// See motion_mask.h: one word of bits (32 pixels) per invocation, from 8 words of the mask.
#include "grid.glsl"
#include "motion_mask.h"

layout(std430, binding = MOTION_MASK_BINDING_MASK) readonly buffer Mask { uint mask_words[]; };
layout(std430, binding = MOTION_MASK_BINDING_BITS) writeonly buffer Bits { uint bits[]; };

void main() {
  const uint b = sb_global_index();
  if (b >= pc.bit_word_count) return;
  uint out_word = 0u;
  for (uint k = 0u; k < 8u; ++k) {
    const uint w = 8u * b + k;
    if (w >= pc.word_count) break;
    const uint word = mask_words[w];
    for (uint byte_index = 0u; byte_index < 4u; ++byte_index)
      if (((word >> (8u * byte_index)) & 0xffu) != 0u) out_word |= 1u << (4u * k + byte_index);
  }
  bits[b] = out_word;
}
