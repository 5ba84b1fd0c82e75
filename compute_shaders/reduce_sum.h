// One pass of the fixed-order sum: workgroup w writes the tree sum of input[w*WG, (w+1)*WG).
#ifndef SB_REDUCE_SUM_H
#define SB_REDUCE_SUM_H
#include "interface.h"

SB_CONSTANT(REDUCE_SUM_BINDING_INPUT, 0)
SB_CONSTANT(REDUCE_SUM_BINDING_PARTIALS, 1)

SB_PUSH_CONSTANTS_BEGIN(ReduceSumPush)
  uint count;  // input elements of this pass
SB_PUSH_CONSTANTS_END(ReduceSumPush)

#endif
