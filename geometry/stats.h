// Small statistics every stage and command reports with: the median of a list of values, how
// far apart two shapes are, and the milliseconds since a time point.
#pragma once

#include <chrono>
#include <span>
#include <vector>

#include "geometry/types.h"

namespace sb {

// The middle value of `values`, the mean of the two middle ones for an even count; NaN for none
// (callers that report something else for no values check first). Takes a copy to reorder it.
double median(std::vector<double> values);

// The largest distance between corresponding points of two shapes of one mesh (their units);
// 0 for none. Throws std::invalid_argument where their sizes differ.
double largest_distance(std::span<const Vec3> a, std::span<const Vec3> b);

// Milliseconds of std::chrono::steady_clock elapsed since `start`.
inline double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace sb
