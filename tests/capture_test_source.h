// A scripted pair of cameras for the acquisition tests: frames paced at a fixed rate, each
// image filled with its sequence number (so a test sees which frame landed where), and faults
// on cue: lost frames, damaged buffers (some with a garbled counter), a late timestamp, a camera that stops.
#pragma once

#include "capture/frame_source.h"

#include <atomic>
#include <set>
#include <thread>
#include <vector>

namespace sb::test {

struct ScriptedCamera {
  std::set<std::uint64_t> lost;        // sequences never delivered
  std::set<std::uint64_t> incomplete;  // delivered damaged
  std::set<std::uint64_t> garbled;     // delivered damaged with a counter 118 ahead
  std::set<std::uint64_t> late;        // timestamp 0.4 periods late
  std::uint64_t stop_after = ~0ull;    // delivers nothing from this sequence on
};

class ScriptedSource : public FrameSource {
 public:
  // `noisy`: pixels after the first are random, so that PNG cannot shrink the images.
  ScriptedSource(double fps, ScriptedCamera cam0 = {}, ScriptedCamera cam1 = {}, int width = 64, int height = 48,
                 bool noisy = false)
      : fps_(fps), width_(width), height_(height), noisy_(noisy), script_{std::move(cam0), std::move(cam1)} {
    for (auto& b : pixels_) b.resize(static_cast<std::size_t>(width * height));
  }
  int width() const override { return width_; }
  int height() const override { return height_; }
  PixelFormat pixel_format() const override { return PixelFormat::mono8; }
  double fps() const override { return fps_; }
  bool synchronized() const override { return true; }
  std::string camera_name(int camera) const override { return "scripted" + std::to_string(camera); }
  void start() override { start_ = std::chrono::steady_clock::now(); }
  void stop() override {}

  std::optional<CameraFrame> next(int camera, std::chrono::milliseconds timeout) override {
    const ScriptedCamera& s = script_[camera];
    std::uint64_t& seq = next_[camera];
    while (s.lost.count(seq)) ++seq;
    const auto period = std::chrono::duration<double>(1.0 / fps_);
    const auto due = start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period * seq);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    if (seq >= s.stop_after || due > deadline) {
      std::this_thread::sleep_until(deadline);
      return std::nullopt;
    }
    std::this_thread::sleep_until(due);
    CameraFrame f;
    f.sequence = seq + 1000 + (s.garbled.count(seq) ? 118 : 0);  // cameras do not count from 0
    f.timestamp_ns = static_cast<std::int64_t>(static_cast<double>(seq) * 1e9 / fps_) +
                     (s.late.count(seq) ? static_cast<std::int64_t>(0.4e9 / fps_) : 0);
    f.host_timestamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(due.time_since_epoch()).count();
    f.complete = !s.incomplete.count(seq) && !s.garbled.count(seq);
    if (!f.complete) f.problem = "missing packets";
    std::vector<std::uint8_t>& px = pixels_[camera];
    std::fill(px.begin(), px.end(), static_cast<std::uint8_t>(seq % 256));
    if (noisy_) {
      std::uint32_t state = static_cast<std::uint32_t>(seq * 2654435761u + static_cast<std::uint32_t>(camera));
      for (std::size_t i = 1; i < px.size(); ++i) {
        state = state * 1664525u + 1013904223u;
        px[i] = static_cast<std::uint8_t>(state >> 24);
      }
    }
    f.data = f.complete ? pixels_[camera].data() : nullptr;
    ++seq;
    return f;
  }

 private:
  double fps_;
  int width_, height_;
  bool noisy_;
  ScriptedCamera script_[2];
  std::vector<std::uint8_t> pixels_[2];
  std::uint64_t next_[2] = {0, 0};
  std::chrono::steady_clock::time_point start_;
};

}  // namespace sb::test
