// Statistics the benchmarks report beside geometry/stats.h's median: the p90 of their tables,
// the median time of a repeated measurement, and the process's peak memory.
#pragma once

#include <vector>

#include "geometry/stats.h"

namespace sb::bench {

// Nearest-rank percentile of `v` (q in [0, 1]); 0 for none.
double percentile(std::vector<double> v, double q);

// Peak resident memory of this process so far, MiB (getrusage's ru_maxrss).
double peak_memory_mib();

// Time of `f` over `repeats` runs: the median.
template <typename F>
double timed_median(int repeats, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    f();
    t.push_back(ms_since(start));
  }
  return median(t);
}

}  // namespace sb::bench
