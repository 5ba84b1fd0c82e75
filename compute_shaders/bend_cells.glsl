// Shared by the bend search's kernels (bend_search.h): the cloud's hashed grid, cells as wide
// as the widest reach, hashed into BEND_GRID_CELLS buckets (two cells that share a bucket only
// cost a search a few more distances); and a pose applied.
#ifndef SB_BEND_CELLS_GLSL
#define SB_BEND_CELLS_GLSL
#include "bend_search.h"

ivec3 bend_cell(dvec3 p, double width) { return ivec3(floor(p / width)); }

uint bend_bucket(ivec3 c) {
  return ((uint(c.x) * 73856093u) ^ (uint(c.y) * 19349663u) ^ (uint(c.z) * 83492791u)) & (BEND_GRID_CELLS - 1u);
}

bool bend_point_usable(dvec3 p) { return !any(isnan(p)) && !any(isinf(p)); }

// A pose's POSE_DOUBLES (R row-major, then t) applied to p.
dvec3 apply_pose(double values[POSE_DOUBLES], dvec3 p) {
  dvec3 out_p;
  for (uint r = 0u; r < 3u; ++r)
    out_p[r] = values[3u * r] * p.x + values[3u * r + 1u] * p.y + values[3u * r + 2u] * p.z + values[9u + r];
  return out_p;
}

#endif
