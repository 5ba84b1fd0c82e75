// The armed cameras' side of `stickbend live`: every pair the acquisition delivers passes
// through a ShotRecorder, which keeps the last few in a pre-trigger ring and watches for the
// stick to move. A trigger (motion, a key, a signal) starts a shot: the ring's pairs and those
// of the post-trigger window, held in memory and handed over whole, so processing can start on
// them at once while they are written to disk. Then it is armed again.
#pragma once

#include "capture/shot.h"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace sb {

struct ShotTriggerOptions {
  double pretrigger_s = 0.02;   // kept from before the trigger (the still frames the motion mask compares with)
  double posttrigger_s = 0.3;   // kept from the trigger on; a stream that ends sooner ends the shot there
  bool motion = true;           // trigger when the images change, after the pre-trigger time still
  // A pair moves when more than this fraction of camera 0's pixels (at a quarter of the size,
  // which averages the sensor noise away) changed by more than `motion_level` grey levels
  // since the pair before.
  double motion_fraction = 0.002;
  int motion_level = 16;
};

// The fraction of pixels of `a` and `b` (camera images of one size) that differ by more than
// `level` grey levels, at a quarter of the size. 0 where either is empty.
double changed_fraction(const cv::Mat& a, const cv::Mat& b, int level);

struct RecordedShot {
  std::vector<StereoPair> pairs;     // images owned here (copies of the ring's)
  std::vector<FrameRecord> frames;   // one per pair: times relative to the shot's first pair
  int trigger_frame = 0;             // index of the pair that triggered
  std::string trigger;               // "motion", "key", "signal", "replay"
  std::chrono::system_clock::time_point triggered_at;
  std::chrono::steady_clock::time_point last_frame_at;  // when the shot's last pair arrived
};

class ShotRecorder {
 public:
  // on_trigger(why, pairs kept from before the trigger) as a shot starts; on_shot(shot) once
  // its window is complete. Both run on the thread that calls add() (or finish()).
  ShotRecorder(double fps, ShotTriggerOptions options, std::function<void(const std::string&, int)> on_trigger,
               std::function<void(RecordedShot&&)> on_shot);

  // One pair, in order (the acquisition's PairWriter): the images are copied.
  void add(const StereoPair& pair, std::int64_t t0_ns, std::int64_t t1_ns, bool dropped);
  // Asks for a shot from the next pair on; from any thread (a key, SIGUSR1's watcher).
  void trigger(const std::string& why);
  // The stream ended: a shot being recorded is handed over with what it has.
  void finish();

  bool recording() const { return recording_.load(); }
  // The latest pair (shared images, not copies), for the display; empty before the first.
  StereoPair latest() const;

 private:
  void start_shot(const std::string& why, const FrameRecord& trigger_pair);
  void hand_over();

  ShotTriggerOptions options_;
  std::function<void(const std::string&, int)> on_trigger_;
  std::function<void(RecordedShot&&)> on_shot_;
  std::size_t pre_pairs_, post_pairs_;
  struct Kept {
    StereoPair pair;
    FrameRecord record;
  };
  std::deque<Kept> ring_;  // the last pre_pairs_ pairs while armed
  cv::Mat previous_small_;
  std::size_t still_pairs_ = 0;  // pairs in a row that did not move
  RecordedShot shot_;
  std::size_t recorded_since_trigger_ = 0;
  std::int64_t shot_t0_[2] = {0, 0};
  std::atomic<bool> recording_{false};
  mutable std::mutex mutex_;  // the requested trigger and the latest pair, shared with other threads
  std::string requested_;
  StereoPair latest_;
};

}  // namespace sb
