// The loop behind `stickbend live`: pairs from the armed cameras go through a ShotRecorder; each
// shot it hands over is queued, written to SESSION/NNNN/shot by a thread of its own and, at the
// same time, processed from memory into SESSION/NNNN/result, frame by frame, the bend peak
// reported as soon as the stick springs back. Events (armed, triggered, saved, frame, peak,
// done, error) go to a callback as JSON objects; the window reads snapshot().
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "analysis/bend_peak.h"
#include "capture/shot_trigger.h"
#include "pipeline/process_shot.h"
#include "viewer/live_window.h"

namespace sb::app {

struct LiveSessionOptions {
  std::filesystem::path out;  // SESSION: NNNN/shot and NNNN/result per shot, session.csv
  ShotInfo info;              // the cameras' size, format and rate; labels and settings for shot.json
  StereoCalibration calibration;
  StickTemplate stick;
  std::optional<std::filesystem::path> template_dir;  // named in shot.json, so process finds it
  ShotTriggerOptions trigger;
  BendPeakOptions peak;
  ProcessOptions process;  // backend, pipeline; frame_done and cancel are the session's
  int shots = 0;           // finished() after this many shots are done; 0: no limit
  std::function<void(const nlohmann::json&)> event;  // from any of the session's threads, one at a time
};

class LiveSession {
 public:
  // Throws FileError for a SESSION that holds something other than a session.
  explicit LiveSession(LiveSessionOptions options);
  ~LiveSession();  // cancels a shot in processing (it stays resumable) and waits for its writer
  LiveSession(const LiveSession&) = delete;
  LiveSession& operator=(const LiveSession&) = delete;

  void armed();  // the cameras run: says so (the first `armed` event)
  // The acquisition's PairWriter.
  void add_pair(const StereoPair& pair, std::int64_t t0_ns, std::int64_t t1_ns, bool dropped);
  void trigger(const std::string& why) { recorder_.trigger(why); }
  // The cameras stopped (the replay ended, or an error): a shot in recording is kept as it is.
  void stream_ended(const std::string& error);
  // The shots asked for are done, or the stream ended and every queued shot is done.
  bool finished() const;
  int shots_done() const;
  int shots_failed() const;  // not processed (no frame reconstructed, or refused), or not written
  std::string stream_error() const;  // why the cameras stopped, if they failed
  // Waits until finished(), or until `stop` is set (then the shot in processing is cancelled
  // after its current frame, and every shot already captured is still written).
  void wait(const std::atomic<bool>& stop);

  viewer::LiveSnapshot snapshot() const;

 private:
  void worker();
  void run_shot(RecordedShot& recorded, int number);
  void emit(nlohmann::json event);
  void write_session_table();

  LiveSessionOptions options_;
  ShotRecorder recorder_;
  std::atomic<bool> cancel_{false};
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::pair<int, RecordedShot>> queue_;
  int next_number_ = 1;
  int done_shots_ = 0;
  int failed_shots_ = 0;
  std::string earlier_rows_;  // session.csv's rows from an earlier run into the same SESSION
  bool stream_ended_ = false;
  std::string stream_error_;
  bool busy_ = false;
  viewer::LiveSnapshot view_;
  std::mutex emit_mutex_;
  std::thread worker_;
};

}  // namespace sb::app
