// The workgroup's ICP_TERMS sums in a fixed tree order (icp.h): each lane puts its terms, then
// sum_lanes leaves the totals in icp_sums[term * ICP_WORKGROUP]. Every lane must call it.
#ifndef SB_ICP_REDUCE_GLSL
#define SB_ICP_REDUCE_GLSL
#include "icp.h"

shared double icp_sums[ICP_TERMS * ICP_WORKGROUP];

void put_term(uint term, double value) { icp_sums[term * ICP_WORKGROUP + gl_LocalInvocationID.x] = value; }

void sum_lanes() {
  const uint lane = gl_LocalInvocationID.x;
  barrier();
  for (uint stride = ICP_WORKGROUP / 2u; stride > 0u; stride >>= 1u) {
    if (lane < stride)
      for (uint term = 0u; term < ICP_TERMS; ++term)
        icp_sums[term * ICP_WORKGROUP + lane] += icp_sums[term * ICP_WORKGROUP + lane + stride];
    barrier();
  }
}

double lane_total(uint term) { return icp_sums[term * ICP_WORKGROUP]; }

#endif
