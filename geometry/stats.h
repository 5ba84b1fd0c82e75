// Small statistics every stage and command reports with: the median of a list of values and the
// milliseconds since a time point.
#pragma once

#include <chrono>
#include <vector>

namespace sb {

// The middle value of `values`, the mean of the two middle ones for an even count; NaN for none
// (callers that report something else for no values check first). Takes a copy to reorder it.
double median(std::vector<double> values);

// Milliseconds of std::chrono::steady_clock elapsed since `start`.
inline double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace sb
