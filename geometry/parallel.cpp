#include "geometry/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <mutex>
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

// One parallel_for's blocks, taken by its caller and by the helpers that join it.
struct Job {
  Job(const std::function<void(std::size_t, std::size_t)>& f, std::size_t count, std::size_t block_size,
      std::size_t most_helpers)
      : body(&f), n(count), block(block_size), helpers_allowed(most_helpers) {}
  const std::function<void(std::size_t, std::size_t)>* body;
  std::size_t n, block, helpers_allowed;
  std::atomic<std::size_t> next{0};
  std::size_t helpers = 0;  // joined and not yet done (under Pool::mutex)
  std::exception_ptr error;   // the first a body threw (under Pool::mutex)

  bool open() const { return next.load() < n; }
  // Runs blocks until none is left, past a block that throws (whichever threads have joined by
  // then, every other block runs); returns the first exception it caught, if any.
  std::exception_ptr run() {
    std::exception_ptr first;
    for (std::size_t begin = next.fetch_add(block); begin < n; begin = next.fetch_add(block)) {
      try {
        (*body)(begin, std::min(n, begin + block));
      } catch (...) {
        if (!first) first = std::current_exception();
      }
    }
    return first;
  }
};

// Helper threads made once and kept: a frame makes about 50 parallel loops, and starting two
// threads for each cost about 45 us apiece. Loops started at once from several threads (or
// from inside a body) each run on their caller, with whichever helpers are free, so none waits
// on another.
class Pool {
 public:
  ~Pool() {
    {
      const std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    work_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

  void run(Job& job) {
    {
      const std::lock_guard lock(mutex_);
      while (threads_.size() < job.helpers_allowed) threads_.emplace_back([this] { serve(); });
      jobs_.push_back(&job);
    }
    work_.notify_all();
    std::exception_ptr error = job.run();
    std::unique_lock lock(mutex_);
    jobs_.erase(std::find(jobs_.begin(), jobs_.end(), &job));
    done_.wait(lock, [&] { return job.helpers == 0; });
    if (!error) error = job.error;
    lock.unlock();
    if (error) std::rethrow_exception(error);
  }

 private:
  void serve() {
    std::unique_lock lock(mutex_);
    for (;;) {
      Job* job = nullptr;
      work_.wait(lock, [&] {
        for (Job* j : jobs_)
          if (j->open() && j->helpers < j->helpers_allowed) job = j;
        return stopping_ || job != nullptr;
      });
      if (stopping_) return;
      ++job->helpers;
      lock.unlock();
      std::exception_ptr error = job->run();
      lock.lock();
      if (error && !job->error) job->error = error;
      if (--job->helpers == 0) done_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable work_, done_;
  std::deque<Job*> jobs_;
  std::vector<std::thread> threads_;
  bool stopping_ = false;
};

Pool& pool() {
  static Pool p;
  return p;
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
  Job job(body, n, std::max<std::size_t>(1, n / (16 * threads)), threads - 1);
  pool().run(job);
}

}  // namespace sb
