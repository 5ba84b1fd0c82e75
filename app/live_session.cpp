#include "app/live_session.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>

#include "geometry/files.h"

namespace sb::app {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

std::string shot_name(int number) {
  char name[16];
  std::snprintf(name, sizeof name, "%04d", number);
  return name;
}

// The first free shot number: one past the highest NNNN already in SESSION.
int first_free_number(const fs::path& session) {
  int highest = 0;
  if (!fs::is_directory(session)) return 1;
  for (const auto& e : fs::directory_iterator(session)) {
    const std::string name = e.path().filename().string();
    int n = 0;
    const auto [rest, error] = std::from_chars(name.data(), name.data() + name.size(), n);
    if (error == std::errc() && rest == name.data() + name.size() && name.size() == 4) highest = std::max(highest, n);
  }
  return highest + 1;
}

// SESSION may be new, empty, or an earlier session's (shots are appended).
void check_session_directory(const fs::path& session) {
  if (session.empty()) throw FileError(session, "an empty path is no session directory: give --out a directory");
  if (!fs::exists(session)) return;
  if (!fs::is_directory(session)) throw FileError(session, "exists and is not a directory: choose another --out");
  for (const auto& e : fs::directory_iterator(session)) {
    const std::string name = e.path().filename().string();
    const bool numbered = name.size() == 4 && std::all_of(name.begin(), name.end(), ::isdigit);
    if (!numbered && name != "session.csv" && name.find(".partial-") == std::string::npos)
      throw FileError(session, "holds " + name + ", which is no part of a live session: choose a new or empty --out");
  }
}

std::string clock_time(std::chrono::system_clock::time_point t) {
  const std::time_t c = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  localtime_r(&c, &tm);
  char text[16];
  std::strftime(text, sizeof text, "%H:%M:%S", &tm);
  return text;
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

LiveSession::LiveSession(LiveSessionOptions options)
    : options_(std::move(options)),
      recorder_(options_.info.fps, options_.trigger,
                [this](const std::string& why, int pairs_before) {
                  int number = 0;
                  {
                    std::lock_guard lock(mutex_);
                    number = next_number_;
                    view_.status = "recording shot " + std::to_string(number) + " (" + why + ")";
                    ++view_.version;
                  }
                  emit({{"event", "triggered"}, {"shot", number}, {"trigger", why}, {"frame", pairs_before}});
                },
                [this](RecordedShot&& shot) {
                  int number = 0;
                  {
                    std::lock_guard lock(mutex_);
                    number = next_number_++;
                    queue_.emplace_back(number, std::move(shot));
                    view_.session.push_back({.number = number,
                                             .time = clock_time(queue_.back().second.triggered_at),
                                             .state = "queued",
                                             .frames = static_cast<int>(queue_.back().second.pairs.size())});
                    view_.status = "armed: waiting for motion (shot " + std::to_string(number) + " queued)";
                    ++view_.version;
                  }
                  changed_.notify_all();
                  write_session_table();
                  emit({{"event", "armed"}, {"shot", number + 1}});
                }) {
  check_session_directory(options_.out);
  make_directories(options_.out);
  next_number_ = first_free_number(options_.out);
  // An earlier session's rows stay in session.csv, before this run's.
  std::ifstream earlier(options_.out / "session.csv");
  std::string line;
  for (bool header = true; std::getline(earlier, line); header = false)
    if (!header && !line.empty()) earlier_rows_ += line + "\n";
  view_.triangles = options_.stick.surface.triangles;
  view_.rest_positions = options_.stick.surface.vertices;
  view_.armed = true;
  view_.status = "starting the cameras";
  worker_ = std::thread([this] { worker(); });
}

LiveSession::~LiveSession() {
  cancel_ = true;
  {
    std::lock_guard lock(mutex_);
    stream_ended_ = true;
  }
  changed_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void LiveSession::emit(json event) {
  std::lock_guard lock(emit_mutex_);
  if (options_.event) options_.event(event);
}

void LiveSession::armed() {
  int number = 0;
  {
    std::lock_guard lock(mutex_);
    number = next_number_;
    view_.status = "armed: waiting for motion (T or SIGUSR1 to trigger)";
    ++view_.version;
  }
  emit({{"event", "armed"}, {"shot", number}});
}

void LiveSession::add_pair(const StereoPair& pair, std::int64_t t0_ns, std::int64_t t1_ns, bool dropped) {
  recorder_.add(pair, t0_ns, t1_ns, dropped);
  if (dropped) return;
  const StereoPair latest = recorder_.latest();
  std::lock_guard lock(mutex_);
  view_.left = latest.left;
  view_.right = latest.right;
  ++view_.version;
}

void LiveSession::stream_ended(const std::string& error) {
  recorder_.finish();
  if (!error.empty()) emit({{"event", "error"}, {"error", error}});
  {
    std::lock_guard lock(mutex_);
    stream_ended_ = true;
    stream_error_ = error;
    view_.status = error.empty() ? "the cameras stopped" : "the cameras stopped: " + error;
    ++view_.version;
  }
  changed_.notify_all();
}

bool LiveSession::finished() const {
  std::lock_guard lock(mutex_);
  if (options_.shots > 0 && done_shots_ >= options_.shots) return true;
  return stream_ended_ && queue_.empty() && !busy_;
}

std::string LiveSession::stream_error() const {
  std::lock_guard lock(mutex_);
  return stream_error_;
}

int LiveSession::shots_failed() const {
  std::lock_guard lock(mutex_);
  return failed_shots_;
}

int LiveSession::shots_done() const {
  std::lock_guard lock(mutex_);
  return done_shots_;
}

void LiveSession::wait(const std::atomic<bool>& stop) {
  while (!finished()) {
    if (stop) {
      cancel_ = true;
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [this] { return !busy_; });
      return;
    }
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, std::chrono::milliseconds(50));
  }
}

viewer::LiveSnapshot LiveSession::snapshot() const {
  std::lock_guard lock(mutex_);
  return view_;
}

void LiveSession::worker() {
  for (;;) {
    std::pair<int, RecordedShot> next;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [this] { return !queue_.empty() || stream_ended_; });
      // Cancelled, the queued shots are still written, though not processed.
      if (queue_.empty()) return;
      next = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    run_shot(next.second, next.first);
    {
      std::lock_guard lock(mutex_);
      busy_ = false;
      ++done_shots_;
    }
    changed_.notify_all();
  }
}

void LiveSession::run_shot(RecordedShot& recorded, int number) {
  const fs::path dir = options_.out / shot_name(number);
  const fs::path shot_dir = dir / "shot", result_dir = dir / "result";
  make_directories(dir);
  const auto row = [&]() -> viewer::LiveShotRow& {
    for (viewer::LiveShotRow& r : view_.session)
      if (r.number == number) return r;
    return view_.session.emplace_back();
  };

  Shot shot;
  shot.dir = fs::absolute(shot_dir);
  shot.info = options_.info;
  shot.info.frame_count = static_cast<int>(recorded.frames.size());
  if (options_.template_dir) shot.info.extra["template"] = fs::absolute(*options_.template_dir).string();
  shot.info.extra["live"] = {{"trigger", recorded.trigger},
                             {"trigger_frame", recorded.trigger_frame},
                             {"triggered_at", clock_time(recorded.triggered_at)}};
  shot.calibration = options_.calibration;
  shot.frames = recorded.frames;

  // The shot goes to disk beside the processing, which reads the same frames from memory. At
  // the same priority: below it, a busy machine starved the writer until after the result.
  std::string write_error;
  std::thread writer([&] {
    try {
      ShotWriter w(shot_dir, shot.info, shot.calibration);
      w.set_png_compression(0);
      for (std::size_t i = 0; i < recorded.pairs.size(); ++i)
        w.write_frame(recorded.pairs[i], recorded.frames[i].t0_ns, recorded.frames[i].t1_ns, recorded.frames[i].dropped);
      w.finish();
      emit({{"event", "saved"}, {"shot", number}, {"shot_dir", shot_dir.string()}, {"frames", recorded.pairs.size()}});
    } catch (const std::exception& e) {
      write_error = e.what();
      emit({{"event", "error"}, {"shot", number}, {"error", std::string("writing the shot: ") + e.what()}});
    }
  });

  {
    std::lock_guard lock(mutex_);
    view_.armed = false;
    view_.positions.clear();
    view_.frame = -1;
    view_.angles.clear();
    view_.peak.reset();
    row().state = "processing";
    ++view_.version;
  }
  BendPeakWatch watch(options_.peak);
  std::vector<Vec3> peak_positions;  // the shape of the frame of most A-B bend so far, shown at the end
  const int total = static_cast<int>(recorded.pairs.size());
  const auto peak_event = [&](const char* kind, const BendPeak& p, double latency) {
    json e = {{"event", kind},           {"shot", number},
              {"latency_s", latency},    {"frame", p.frame_ab},
              {"angle_ab_deg", p.angle_ab_deg}, {"angle_ac_deg", p.angle_ac_deg},
              {"frame_ac", p.frame_ac}};
    return e;
  };
  ProcessOptions process = options_.process;
  process.cancel = &cancel_;
  // From the trigger on: the pairs before it are still (the motion mask compares with them).
  process.first_frame = recorded.trigger_frame;
  process.frame_done = [&](const ProcessedFrame& f) {
    json e = {{"event", "frame"}, {"shot", number}, {"frame", f.frame}, {"ok", f.ok}, {"ms", f.ms}};
    if (f.ok) {
      e["angle_ab_deg"] = f.angle_ab_deg;
      e["angle_ac_deg"] = f.angle_ac_deg;
      e["quality"] = to_string(f.assessment.quality);
      if (!f.assessment.reasons.empty()) e["quality_reasons"] = f.assessment.reasons;
    } else {
      e["failure"] = f.failure;
    }
    const bool passed = f.ok && watch.add(f.frame, f.angle_ab_deg, f.angle_ac_deg);
    if (f.positions && watch.peak().frame_ab == f.frame) peak_positions = *f.positions;
    const double latency = seconds_since(recorded.last_frame_at);
    {
      std::lock_guard lock(mutex_);
      view_.angles.push_back({f.frame, f.ok, f.angle_ab_deg, f.angle_ac_deg});
      if (f.positions) {
        view_.positions = *f.positions;
        view_.frame = f.frame;
      }
      viewer::LiveShotRow& r = row();
      r.state = "processing " + std::to_string(f.frame + 1) + "/" + std::to_string(total);
      r.max_angle_ab_deg = watch.peak().angle_ab_deg;
      r.max_angle_ac_deg = watch.peak().angle_ac_deg;
      if (passed) {
        view_.peak = viewer::LiveFrameAngles{watch.peak().frame_ab, true, watch.peak().angle_ab_deg,
                                             watch.peak().angle_ac_deg};
        r.peak_frame = watch.peak().frame_ab;
        r.latency_s = latency;
      }
      ++view_.version;
    }
    emit(e);
    if (passed) emit(peak_event("peak", watch.peak(), latency));
  };

  json done = {{"event", "done"}, {"shot", number}, {"shot_dir", shot_dir.string()}, {"result_dir", result_dir.string()}};
  std::string state = "done";
  try {
    const ProcessSummary s = process_shot(shot, [&](int k) {
      const StereoPair& p = recorded.pairs[static_cast<std::size_t>(k)];
      if (!recorded.frames[static_cast<std::size_t>(k)].usable() || p.left.empty() || p.right.empty())
        throw FrameError(k, "dropped in capture");
      return StereoPair{p.left.clone(), p.right.clone()};
    }, options_.stick, result_dir, process);
    if (s.frames > 0 && s.failed_frames == s.frames)
      throw std::runtime_error("every one of the " + std::to_string(s.frames) +
                               " frames failed: no frame reconstructed (" + result_dir.string() +
                               "/report.json says why, frame by frame)");
    const BendPeak full{s.max_angle_ab_frame, s.max_angle_ac_frame, s.max_angle_ab_deg, s.max_angle_ac_deg};
    const double latency = seconds_since(recorded.last_frame_at);
    if (!watch.passed()) {
      // No spring-back seen: the preview's peak is the full result's, shown now.
      emit(peak_event("peak", full, latency));
      std::lock_guard lock(mutex_);
      row().peak_frame = full.frame_ab;
      row().latency_s = latency;
    }
    json full_event = peak_event("done", full, latency);
    full_event.update(done);
    done = full_event;
    done["frames"] = s.frames;
    done["failed_frames"] = s.failed_frames;
    done["peak_may_be_in_failed_frames"] = s.peak_may_be_in_failed_frames;
    done["preview_angle_ab_deg"] = watch.peak().angle_ab_deg;
    done["preview_angle_ac_deg"] = watch.peak().angle_ac_deg;
    std::lock_guard lock(mutex_);
    view_.peak = viewer::LiveFrameAngles{full.frame_ab, true, full.angle_ab_deg, full.angle_ac_deg};
    if (!peak_positions.empty()) {
      view_.positions = peak_positions;
      view_.frame = full.frame_ab;
    }
    row().max_angle_ab_deg = full.angle_ab_deg;
    row().max_angle_ac_deg = full.angle_ac_deg;
  } catch (const std::exception& e) {
    const bool stopped = dynamic_cast<const Cancelled*>(&e) != nullptr;
    state = std::string(stopped ? "stopped: " : "failed: ") + e.what();
    done["error"] = e.what();
    done["latency_s"] = seconds_since(recorded.last_frame_at);
    if (!stopped) emit({{"event", "error"}, {"shot", number}, {"error", std::string("processing the shot: ") + e.what()}});
  }
  writer.join();
  if (!write_error.empty()) {
    state = "failed: writing the shot: " + write_error;
    done["error"] = state;
  }
  {
    std::lock_guard lock(mutex_);
    // Once per shot, whether its processing or its writing failed, or both.
    if (state.rfind("failed: ", 0) == 0) ++failed_shots_;
    row().state = state;
    view_.status = "shot " + shot_name(number) + " " + state +
                   (stream_ended_ ? "; the cameras stopped" : "; armed: waiting for motion (T or SIGUSR1 to trigger)");
    ++view_.version;
  }
  write_session_table();
  emit(done);
}

void LiveSession::write_session_table() {
  std::ostringstream table;
  table << "shot,time,frames,state,max_angle_ab_deg,max_angle_ac_deg,peak_frame,peak_latency_s\n" << earlier_rows_;
  {
    std::lock_guard lock(mutex_);
    for (const viewer::LiveShotRow& r : view_.session) {
      std::string state = r.state;
      std::replace(state.begin(), state.end(), ',', ';');
      table << shot_name(r.number) << ',' << r.time << ',' << r.frames << ',' << state << ',' << r.max_angle_ab_deg
            << ',' << r.max_angle_ac_deg << ',' << r.peak_frame << ',' << r.latency_s << '\n';
    }
  }
  write_file_atomically(options_.out / "session.csv", [&](std::ostream& o) { o << table.str(); }, false);
}

}  // namespace sb::app
