// The cloud's hashed grid for the bend search (bend_search.h): cells as wide as the widest
// reach, hashed into BEND_GRID_CELLS buckets. Two cells that share a bucket only cost a search
// a few more distances.
#ifndef SB_BEND_CELLS_GLSL
#define SB_BEND_CELLS_GLSL
#include "bend_search.h"

ivec3 bend_cell(dvec3 p, double width) { return ivec3(floor(p / width)); }

uint bend_bucket(ivec3 c) {
  return ((uint(c.x) * 73856093u) ^ (uint(c.y) * 19349663u) ^ (uint(c.z) * 83492791u)) & (BEND_GRID_CELLS - 1u);
}

bool bend_point_usable(dvec3 p) { return !any(isnan(p)) && !any(isinf(p)); }

#endif
