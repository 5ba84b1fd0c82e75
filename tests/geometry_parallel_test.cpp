// parallel_for (geometry/parallel.h): every index once, whatever the thread count, and a body's
// exception reaches the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "geometry/parallel.h"

namespace sb {
namespace {

struct Threads {
  explicit Threads(std::size_t n) { set_worker_threads(n); }
  ~Threads() { set_worker_threads(0); }
};

TEST(ParallelFor, VisitsEveryIndexOnceInContiguousChunks) {
  for (const std::size_t threads : {1u, 2u, 3u, 7u}) {
    const Threads use(threads);
    EXPECT_EQ(worker_threads(), threads);
    for (const std::size_t n : {0u, 1u, 5u, 511u, 512u, 1025u, 10000u}) {
      std::vector<int> visits(n, 0);
      std::atomic<std::size_t> calls{0};
      parallel_for(
          n,
          [&](std::size_t begin, std::size_t end) {
            ASSERT_LT(begin, end);
            ++calls;
            for (std::size_t i = begin; i < end; ++i) ++visits[i];
          },
          100);
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(visits[i], 1) << "index " << i << " of " << n;
      EXPECT_LE(calls.load(), threads);
      EXPECT_LE(calls.load(), n / 100 + 1);
    }
  }
}

TEST(ParallelFor, AnExceptionInAChunkReachesTheCaller) {
  const Threads use(3);
  std::atomic<std::size_t> done{0};
  EXPECT_THROW(parallel_for(
                   3000,
                   [&](std::size_t begin, std::size_t end) {
                     if (begin <= 2500 && 2500 < end) throw std::runtime_error("chunk failed");
                     done += end - begin;
                   },
                   1000),
               std::runtime_error);
  EXPECT_EQ(done.load(), 2000u);  // the other chunks still ran to their end
}

}  // namespace
}  // namespace sb
