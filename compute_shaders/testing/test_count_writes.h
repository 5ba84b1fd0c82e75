// test_count_writes: writes[i] += 1 for i < count.
#ifndef SB_TEST_COUNT_WRITES_H
#define SB_TEST_COUNT_WRITES_H
#include "interface.h"

SB_CONSTANT(TEST_COUNT_BINDING_WRITES, 0)

SB_PUSH_CONSTANTS_BEGIN(TestCountPush)
  uint count;
SB_PUSH_CONSTANTS_END(TestCountPush)

#endif
