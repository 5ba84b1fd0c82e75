// A workgroup's WORKGROUP_SUMS_TERMS sums over its WORKGROUP_SUMS_LANES lanes in a fixed tree
// order (the includer defines both): each lane puts its terms, then sum_lanes leaves the
// totals for lane_total. Every lane must call it.
#ifndef SB_WORKGROUP_SUMS_GLSL
#define SB_WORKGROUP_SUMS_GLSL

shared double lane_sums[WORKGROUP_SUMS_TERMS * WORKGROUP_SUMS_LANES];

void put_term(uint term, double value) { lane_sums[term * WORKGROUP_SUMS_LANES + gl_LocalInvocationID.x] = value; }

void sum_lanes() {
  const uint lane = gl_LocalInvocationID.x;
  barrier();
  for (uint stride = WORKGROUP_SUMS_LANES / 2u; stride > 0u; stride >>= 1u) {
    if (lane < stride)
      for (uint term = 0u; term < WORKGROUP_SUMS_TERMS; ++term)
        lane_sums[term * WORKGROUP_SUMS_LANES + lane] += lane_sums[term * WORKGROUP_SUMS_LANES + lane + stride];
    barrier();
  }
}

double lane_total(uint term) { return lane_sums[term * WORKGROUP_SUMS_LANES]; }

#endif
