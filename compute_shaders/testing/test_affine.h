// test_affine: dst[i] = src[i] * scale + offset for i < count.
#ifndef SB_TEST_AFFINE_H
#define SB_TEST_AFFINE_H
#include "interface.h"

SB_CONSTANT(TEST_AFFINE_BINDING_SRC, 0)
SB_CONSTANT(TEST_AFFINE_BINDING_DST, 1)

SB_PUSH_CONSTANTS_BEGIN(TestAffinePush)
  uint count;
  float scale;
  float offset;
SB_PUSH_CONSTANTS_END(TestAffinePush)

#endif
