// Data-parallel loops over the host's cores for the CPU stages. Each index is handed to exactly
// one call of the body, in contiguous chunks; bodies write only their own entries and any sum
// is taken afterwards in index order, so results never depend on the thread count (the CPU
// backend must give the same numbers on a laptop and on a 2-core CI runner).
#pragma once

#include <cstddef>
#include <functional>

namespace sb {

// Threads the loops use: STICKBEND_THREADS where set (1 runs everything on the calling thread;
// `batch` sets it so that its parallel shots do not oversubscribe), else the hardware's.
std::size_t worker_threads();
// Overrides that from now on (0: back to it); the tests' way to run a stage on 1 and on 3 threads.
void set_worker_threads(std::size_t threads);

// body(begin, end) over [0, n) in contiguous blocks, on at most worker_threads() threads, the
// calling thread one of them, and at most one thread per min_chunk indices (fewer than
// 2 min_chunk: one call, body(0, n)). Blocks go to whichever thread is free, so uneven work
// (points near the stick and far from it) keeps every thread busy. A block whose body throws
// does not stop the loop: every other block still runs, then the first exception is rethrown
// here. The helper threads are made once and kept for the next loops; a loop started inside a
// body, or from several threads at once, runs on its caller with whichever helpers are free.
void parallel_for(std::size_t n, const std::function<void(std::size_t begin, std::size_t end)>& body,
                  std::size_t min_chunk = 512);

}  // namespace sb
