// parallel_for (geometry/parallel.h): every index once, on no more threads than allowed,
// whatever the thread count, and a body's exception reaches the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "geometry/parallel.h"

namespace sb {
namespace {

struct Threads {
  explicit Threads(std::size_t n) { set_worker_threads(n); }
  ~Threads() { set_worker_threads(0); }
};

TEST(ParallelFor, VisitsEveryIndexOnceOnAtMostTheThreadsAllowed) {
  for (const std::size_t threads : {1u, 2u, 3u, 7u}) {
    const Threads use(threads);
    EXPECT_EQ(worker_threads(), threads);
    for (const std::size_t n : {0u, 1u, 5u, 199u, 512u, 1025u, 10000u}) {
      std::vector<int> visits(n, 0);
      std::atomic<std::size_t> calls{0};
      std::mutex mutex;
      std::set<std::thread::id> ran_on;
      parallel_for(
          n,
          [&](std::size_t begin, std::size_t end) {
            ASSERT_LT(begin, end);
            ++calls;
            {
              const std::lock_guard lock(mutex);
              ran_on.insert(std::this_thread::get_id());
            }
            for (std::size_t i = begin; i < end; ++i) ++visits[i];
          },
          100);
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(visits[i], 1) << "index " << i << " of " << n;
      EXPECT_LE(ran_on.size(), std::max<std::size_t>(1, std::min(threads, n / 100))) << n << " indices";
      if (n > 0 && n < 200) {
        EXPECT_EQ(calls.load(), 1u) << "fewer than 2 min_chunk: one call";
      }
    }
  }
}

// The work of the second half only (as a cloud's points near the stick, which the image's order
// keeps together): both threads share it, where halves split once would leave it to one.
TEST(ParallelFor, UnevenWorkIsShared) {
  const Threads use(2);
  std::mutex mutex;
  std::set<std::thread::id> heavy_on;
  parallel_for(
      1000,
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
          if (i < 500) continue;
          {
            const std::lock_guard lock(mutex);
            heavy_on.insert(std::this_thread::get_id());
          }
          std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
      },
      1);
  EXPECT_EQ(heavy_on.size(), 2u);
}

// A block that throws: the exception reaches the caller, and every other block still ran,
// whichever thread threw and however late the helpers joined (the caller's own first block
// throwing, before any helper has woken, left the rest undone).
TEST(ParallelFor, AnExceptionInAChunkReachesTheCaller) {
  const Threads use(3);
  for (const std::size_t throwing : {0u, 2500u}) {
    for (int round = 0; round < 20; ++round) {
      std::atomic<std::size_t> done{0}, failed{0};
      EXPECT_THROW(parallel_for(
                       3000,
                       [&](std::size_t begin, std::size_t end) {
                         if (begin <= throwing && throwing < end) {
                           failed = end - begin;
                           throw std::runtime_error("block failed");
                         }
                         done += end - begin;
                       },
                       1000),
                   std::runtime_error);
      EXPECT_GT(failed.load(), 0u);
      EXPECT_EQ(done.load() + failed.load(), 3000u) << "block at " << throwing << ", round " << round;
    }
  }
}

// The helper threads are kept between loops: a loop started inside a body, or from several
// threads at once, runs on its caller with whichever helpers are free, and none waits for
// another to finish (a pool that made a loop wait for busy helpers would hang here).
TEST(ParallelFor, LoopsInsideBodiesAndFromSeveralThreadsAtOnceEachFinish) {
  const Threads use(3);
  std::vector<std::atomic<int>> visits(64 * 300);
  parallel_for(
      64,
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t outer = begin; outer < end; ++outer)
          parallel_for(
              300, [&](std::size_t b, std::size_t e) { for (std::size_t i = b; i < e; ++i) ++visits[outer * 300 + i]; },
              10);
      },
      1);
  for (std::size_t i = 0; i < visits.size(); ++i) ASSERT_EQ(visits[i].load(), 1) << "index " << i;

  std::vector<std::vector<int>> counts(4, std::vector<int>(20000, 0));
  std::vector<std::thread> callers;
  for (std::size_t c = 0; c < counts.size(); ++c)
    callers.emplace_back([&, c] {
      for (int round = 0; round < 20; ++round)
        parallel_for(counts[c].size(), [&](std::size_t b, std::size_t e) { for (std::size_t i = b; i < e; ++i) ++counts[c][i]; }, 100);
    });
  for (std::thread& t : callers) t.join();
  for (const std::vector<int>& c : counts)
    for (std::size_t i = 0; i < c.size(); ++i) ASSERT_EQ(c[i], 20) << "index " << i;
}

}  // namespace
}  // namespace sb
