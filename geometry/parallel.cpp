#include "geometry/parallel.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>
#include <vector>

namespace sb {

namespace {

std::atomic<std::size_t> threads_set{0};

std::size_t default_threads() {
  static const std::size_t threads = [] {
    const auto hardware = static_cast<std::size_t>(std::max(1u, std::thread::hardware_concurrency()));
    if (const char* set = std::getenv("STICKBEND_THREADS")) {
      try {
        const long n = std::stol(set);
        if (n >= 1) return static_cast<std::size_t>(n);
      } catch (const std::exception&) {
      }
      std::fprintf(stderr, "stickbend: STICKBEND_THREADS='%s' is not a count of 1 or more; using %zu threads\n", set,
                   hardware);
    }
    return hardware;
  }();
  return threads;
}

}  // namespace

std::size_t worker_threads() {
  const std::size_t set = threads_set.load();
  return set > 0 ? set : default_threads();
}

void set_worker_threads(std::size_t threads) { threads_set.store(threads); }

void parallel_for(std::size_t n, const std::function<void(std::size_t, std::size_t)>& body, std::size_t min_chunk) {
  if (n == 0) return;
  const std::size_t threads = std::clamp<std::size_t>(n / std::max<std::size_t>(min_chunk, 1), 1, worker_threads());
  if (threads == 1) {
    body(0, n);
    return;
  }
  // Blocks handed out as threads come free, not one half each: a cloud's points near the stick
  // cost far more than the player's, and the image's order keeps each kind together.
  const std::size_t block = std::max<std::size_t>(1, n / (16 * threads));
  std::atomic<std::size_t> next{0};
  std::vector<std::exception_ptr> errors(threads);
  std::vector<std::thread> helpers;
  helpers.reserve(threads - 1);
  const auto run = [&](std::size_t t) {
    try {
      for (std::size_t begin = next.fetch_add(block); begin < n; begin = next.fetch_add(block))
        body(begin, std::min(n, begin + block));
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  for (std::size_t t = 1; t < threads; ++t) helpers.emplace_back(run, t);
  run(0);
  for (std::thread& t : helpers) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace sb
