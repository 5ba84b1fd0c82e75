#include "capture/acquisition.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

namespace sb {

namespace {

using Clock = std::chrono::steady_clock;

// One pair of the ring: the frames both cameras delivered for pair `index`.
struct Slot {
  std::int64_t index = -1;
  bool have[2] = {false, false};
  bool complete[2] = {false, false};
  std::int64_t t_ns[2] = {0, 0};
  cv::Mat image[2];
};

// Everything the camera threads and the writer share, under `mutex`.
class Ring {
 public:
  Ring(FrameSource& source, const AcquisitionOptions& options)
      : source_(source), options_(options), pretrigger_(options.pretrigger_s > 0) {
    const int capacity = pretrigger_ ? std::max(1, static_cast<int>(std::ceil(options.pretrigger_s * source.fps())))
                                     : std::max(1, options.ring_pairs);
    const int type = source.pixel_format() == PixelFormat::mono8 ? CV_8UC1 : CV_8UC3;
    slots_.resize(static_cast<std::size_t>(capacity));
    for (Slot& s : slots_) {
      for (cv::Mat& m : s.image) m.create(source.height(), source.width(), type);
    }
    frame_bytes_ = slots_[0].image[0].total() * slots_[0].image[0].elemSize();
    period_ns_ = 1e9 / source.fps();
  }

  AcquisitionReport run(const PairWriter& write) {
    report_.ring_pairs = static_cast<int>(slots_.size());
    start_ = Clock::now();
    source_.start();
    std::thread cameras[2] = {std::thread([this] { camera_loop(0); }), std::thread([this] { camera_loop(1); })};
    write_loop(write, /*draining=*/false);
    for (std::thread& t : cameras) t.join();
    source_.stop();
    write_loop(write, /*draining=*/true);
    const double written_s = std::chrono::duration<double>(write_time_).count();
    report_.written_pairs_per_s = written_s > 0 ? report_.pairs / written_s : 0;
    report_.acquired_pairs_per_s = report_.seconds > 0 ? static_cast<double>(end_pair()) / report_.seconds : 0;
    return report_;
  }

 private:
  bool stop_requested() const {
    return done_ || (options_.stop && options_.stop->load()) ||
           (options_.seconds > 0 && std::chrono::duration<double>(Clock::now() - start_).count() >= options_.seconds);
  }

  std::int64_t ns_since_start(Clock::time_point t) const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(t - start_).count();
  }

  // Trigger periods between two host times, rounded up: the most pairs that can have passed.
  std::int64_t frames_since(std::int64_t from_ns, std::int64_t to_ns) const {
    return static_cast<std::int64_t>(std::ceil(static_cast<double>(std::max<std::int64_t>(0, to_ns - from_ns)) / period_ns_));
  }

  void note(std::int64_t pair, const std::string& what) {
    std::string& n = notes_[pair];
    if (n.find(what) == std::string::npos) n += (n.empty() ? "" : "; ") + what;
  }

  void fail(const std::string& error) {
    if (report_.error.empty()) report_.error = error;
    done_ = true;
  }

  void camera_loop(int c) {
    const std::string who = "camera " + std::to_string(c);
    Clock::time_point last_frame = Clock::now();
    bool first = true;
    std::uint64_t base_sequence = 0;
    std::uint64_t last_sequence = 0;
    std::int64_t base_ts = 0;
    std::int64_t next_expected = 0;
    std::int64_t last_host_ns = 0;
    for (;;) {
      {
        std::lock_guard lock(mutex_);
        if (stop_requested()) break;
      }
      std::optional<CameraFrame> f;
      try {
        f = source_.next(c, std::chrono::milliseconds(50));
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex_);
        fail(who + " (" + source_.camera_name(c) + "): " + e.what());
        break;
      }
      const Clock::time_point now = Clock::now();
      std::lock_guard lock(mutex_);
      if (!f) {
        if (now - last_frame > options_.camera_timeout) {
          const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(options_.camera_timeout).count();
          fail(who + " (" + source_.camera_name(c) + ") delivered no frame for " + std::to_string(ms) + " ms " +
               (first ? std::string("after the start: check its trigger and connection")
                      : "after pair " + std::to_string(next_expected - 1) + ": it stopped"));
          break;
        }
        continue;
      }
      last_frame = now;
      report_.seconds = std::chrono::duration<double>(now - start_).count();
      CameraCounts& counts = report_.cameras[c];
      ++counts.received;
      if (first && !f->complete) {
        // Its counter and timestamp may be garbage; the pairs are counted from the first good
        // frame. Its host timestamp is the host's own, though: as the reference it keeps the
        // other camera's first frame at pair 0 even when this camera's next frame is handled
        // first (else that pulse would become pair 0 and the other camera's first frame would be dropped).
        if (!host_reference_ && f->host_timestamp_ns != 0) host_reference_ = f->host_timestamp_ns;
        ++counts.unplaced;
        continue;
      }
      if (first) {
        base_sequence = f->sequence;
        base_ts = f->timestamp_ns;
        // The cameras' clocks differ; the host's clock aligns their first frames.
        if (!host_reference_) {
          host_reference_ = f->host_timestamp_ns;
        } else if (f->host_timestamp_ns != 0 && *host_reference_ != 0) {
          const double pulses = std::round(static_cast<double>(f->host_timestamp_ns - *host_reference_) / period_ns_);
          base_ts -= std::llround(pulses * period_ns_);
        }
        first = false;
      }
      // Synchronized cameras: the pair is the trigger pulse, counted by time, so a trigger a
      // camera missed (no frame, no gap in its counter) does not shift the later pairs.
      // Free-running ones: the camera's frame counter.
      // A damaged buffer's timestamp is not trusted: its counter, from the last frame, places it.
      if (f->sequence < last_sequence) continue;
      std::int64_t p = 0;
      if (!source_.synchronized()) {
        p = static_cast<std::int64_t>(f->sequence - base_sequence);
      } else if (f->complete) {
        p = std::llround(static_cast<double>(f->timestamp_ns - base_ts) / period_ns_);
      } else {
        p = next_expected - 1 + static_cast<std::int64_t>(f->sequence - last_sequence);
      }
      if (p < next_expected) continue;  // a repeat: ignore
      const std::int64_t host_ns = f->host_timestamp_ns != 0 ? f->host_timestamp_ns : ns_since_start(now);
      if (!f->complete && p > next_expected + frames_since(last_host_ns, host_ns) + 1) {
        // A damaged buffer's counter can be garbage too (seen: a jump of 118 on Aravis's fake
        // camera): more pairs than the time since the last frame allows. Not placed; the pair
        // it belonged to is marked lost when the next good frame arrives.
        ++counts.unplaced;
        continue;
      }
      last_host_ns = host_ns;
      last_sequence = f->sequence;
      // A frame past the last pair still tells that the pairs before it were lost: the last
      // pair is then written with this camera's frame missing instead of not at all.
      const bool past_end = options_.frames > 0 && p >= options_.frames;
      for (std::int64_t gap = next_expected; gap < (past_end ? options_.frames : p); ++gap) {
        ++counts.lost;
        note(gap, who + ": frame lost");
      }
      if (past_end) {
        latest_[c] = options_.frames - 1;
        break;
      }
      next_expected = p + 1;
      latest_[c] = p;
      if (!f->complete) {
        ++counts.incomplete;
        note(p, who + ": " + (f->problem.empty() ? "incomplete buffer" : f->problem));
      }
      const bool full = p >= write_pos_ + static_cast<std::int64_t>(slots_.size());
      if (full && pretrigger_) {
        write_pos_ = p - static_cast<std::int64_t>(slots_.size()) + 1;  // the oldest pairs give way
        notes_.erase(notes_.begin(), notes_.lower_bound(write_pos_));
      }
      if (full && !pretrigger_) {
        ++counts.overflow;
        note(p, who + ": ring full");
      } else {
        Slot& s = slot(p);
        if (s.index != p) s = reset(s, p);
        s.have[c] = true;
        s.complete[c] = f->complete;
        s.t_ns[c] = f->timestamp_ns - base_ts;
        if (f->complete && f->data) std::memcpy(s.image[c].data, f->data, frame_bytes_);
        report_.ring_high_water = std::max(report_.ring_high_water, static_cast<int>(p - write_pos_ + 1));
      }
      ready_.notify_one();
      if (options_.frames > 0 && p + 1 >= options_.frames) break;
    }
    std::lock_guard lock(mutex_);
    camera_done_[c] = true;
    ready_.notify_one();
  }

  static Slot& reset(Slot& s, std::int64_t index) {
    s.index = index;
    s.have[0] = s.have[1] = false;
    s.complete[0] = s.complete[1] = false;
    return s;
  }

  Slot& slot(std::int64_t pair) { return slots_[static_cast<std::size_t>(pair) % slots_.size()]; }

  // Pairs worth writing once both cameras have ended: up to the last one both reached.
  std::int64_t end_pair() const { return std::min(latest_[0], latest_[1]) + 1; }

  // Neither camera can still deliver a frame for `pair`.
  bool resolved(std::int64_t pair) {
    const Slot& s = slot(pair);
    for (int c = 0; c < 2; ++c) {
      if (!(s.index == pair && s.have[c]) && latest_[c] <= pair && !camera_done_[c]) return false;
    }
    return true;
  }

  // Streaming: writes pairs as they resolve while the cameras run (never in pretrigger mode).
  // Draining (the cameras have ended): writes what is left, up to end_pair().
  void write_loop(const PairWriter& write, bool draining) {
    if (!draining && pretrigger_) return;
    for (;;) {
      std::unique_lock lock(mutex_);
      const std::int64_t w = write_pos_;
      if (write_failed_) break;
      if (draining) {
        if (w >= end_pair()) break;
      } else {
        const auto writable = [&] { return resolved(w) && w < end_pair(); };
        const auto cameras_done = [&] { return camera_done_[0] && camera_done_[1]; };
        ready_.wait_for(lock, std::chrono::milliseconds(50), [&] { return writable() || cameras_done(); });
        if (cameras_done()) break;
        if (!writable()) continue;
      }
      if (first_written_ < 0) first_written_ = w;
      const int row = static_cast<int>(w - first_written_);
      Slot& s = slot(w);
      bool present[2], ok[2];
      for (int c = 0; c < 2; ++c) {
        present[c] = s.index == w && s.have[c];
        ok[c] = present[c] && s.complete[c];
      }
      // A missing frame gets its partner's time, or the nominal one: the column stays monotonic.
      const auto nominal = static_cast<std::int64_t>(static_cast<double>(w) * period_ns_);
      std::int64_t t[2];
      for (int c = 0; c < 2; ++c) t[c] = present[c] ? s.t_ns[c] : present[1 - c] ? s.t_ns[1 - c] : nominal;
      std::string reason;
      if (auto n = notes_.find(w); n != notes_.end()) reason = n->second;
      bool unpaired = ok[0] != ok[1];
      const double tolerance_ns = options_.pair_tolerance_periods * period_ns_;
      if (ok[0] && ok[1] && source_.synchronized() && tolerance_ns > 0 &&
          static_cast<double>(std::abs(t[0] - t[1])) > tolerance_ns) {
        unpaired = true;
        reason = "timestamps differ by " + std::to_string((t[0] - t[1]) / 1000) + " us";
      }
      for (int c = 0; c < 2; ++c) {
        if (!present[c] && reason.empty()) reason = "camera " + std::to_string(c) + ": no frame";
      }
      const bool dropped = !(ok[0] && ok[1]) || unpaired;
      const StereoPair pair{ok[0] ? s.image[0] : cv::Mat(), ok[1] ? s.image[1] : cv::Mat()};
      lock.unlock();
      // The slot is not touched by the cameras now: both are past this pair, or done.
      const Clock::time_point t_write = Clock::now();
      try {
        write(pair, t[0], t[1], dropped);
      } catch (const std::exception& e) {
        lock.lock();
        write_failed_ = true;
        fail("writing pair " + std::to_string(row) + ": " + e.what());
        break;
      }
      write_time_ += Clock::now() - t_write;
      lock.lock();
      ++report_.pairs;
      if (dropped) {
        ++report_.pairs_dropped;
        if (unpaired) ++report_.unpaired;
        report_.dropped.push_back({row, reason});
      } else {
        ++report_.pairs_complete;
      }
      notes_.erase(w);
      s.index = -1;
      write_pos_ = w + 1;
    }
  }

  FrameSource& source_;
  const AcquisitionOptions& options_;
  const bool pretrigger_;
  std::vector<Slot> slots_;
  std::size_t frame_bytes_ = 0;
  double period_ns_ = 0;
  Clock::time_point start_;
  Clock::duration write_time_{};

  std::mutex mutex_;
  std::condition_variable ready_;
  bool done_ = false;
  bool write_failed_ = false;
  bool camera_done_[2] = {false, false};
  std::int64_t latest_[2] = {-1, -1};
  std::int64_t write_pos_ = 0;  // next pair to write; in pretrigger mode the oldest one kept
  std::int64_t first_written_ = -1;
  std::optional<std::int64_t> host_reference_;  // host time of the first frame of either camera
  std::map<std::int64_t, std::string> notes_;   // what went wrong with a pair, by pair
  AcquisitionReport report_;
};

}  // namespace

AcquisitionReport acquire_pairs(FrameSource& source, const AcquisitionOptions& options, const PairWriter& write) {
  Ring ring(source, options);
  AcquisitionReport report = ring.run(write);
  if (report.stopped_because.empty()) {
    if (!report.error.empty()) {
      report.stopped_because = "error";
    } else if (options.stop && options.stop->load()) {
      report.stopped_because = "stop requested";
    } else if (options.frames > 0 && report.pairs >= options.frames) {
      report.stopped_because = "frame count reached";
    } else {
      report.stopped_because = "time reached";
    }
  }
  return report;
}

}  // namespace sb
