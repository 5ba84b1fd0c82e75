// Motion mask: a pixel moves when the largest |current - previous| grey difference in its
// (2r+1)^2 neighbourhood exceeds a threshold. Images travel as packed bytes (4 pixels a uint,
// row-major, little-endian); each invocation of motion_mask.comp writes one uint of the mask
// (4 pixels, 0 or 255), which stays on the device for the GPU stereo; motion_mask_bits.comp
// packs it to a bit a pixel (bit p % 32 of word p / 32), which is what the host reads back.
#ifndef SB_MOTION_MASK_H
#define SB_MOTION_MASK_H
#include "interface.h"

SB_CONSTANT(MOTION_MASK_BINDING_PREVIOUS, 0)  // uint words, width*height bytes (padded to 4)
SB_CONSTANT(MOTION_MASK_BINDING_CURRENT, 1)
SB_CONSTANT(MOTION_MASK_BINDING_MASK, 2)      // uint words, 0 or 255 per byte
SB_CONSTANT(MOTION_MASK_BINDING_BITS, 3)      // uint words, a bit a pixel

SB_PUSH_CONSTANTS_BEGIN(MotionMaskPush)
  uint width;
  uint height;
  uint radius;     // neighbourhood half-size in pixels
  uint threshold;  // grey levels: moving when the neighbourhood's max difference > threshold
  uint word_count; // ceil(width*height / 4)
  uint bit_word_count;  // ceil(width*height / 32)
SB_PUSH_CONSTANTS_END(MotionMaskPush)

#endif
