// One pass of the fixed-order sum over several columns at once: column c's values sit at
// input[c * in_stride + i], i < count; workgroup (c, w) writes the tree sum of elements
// [w*WG, (w+1)*WG) of column c to partials[c * out_stride + w]. The tree is reduce_sum.comp's,
// so sb::CpuFixedOrderSum gives each column's sum bit for bit.
#ifndef SB_REDUCE_COLUMNS_H
#define SB_REDUCE_COLUMNS_H
#include "interface.h"

SB_CONSTANT(REDUCE_COLUMNS_BINDING_INPUT, 0)
SB_CONSTANT(REDUCE_COLUMNS_BINDING_PARTIALS, 1)

SB_PUSH_CONSTANTS_BEGIN(ReduceColumnsPush)
  uint count;       // elements per column in this pass
  uint columns;
  uint in_stride;   // elements between column starts in the input
  uint out_stride;  // ... in the partials
  uint groups;      // workgroups per column: ceil(count / WG)
SB_PUSH_CONSTANTS_END(ReduceColumnsPush)

#endif
