// A recorded shot played back as if from the cameras (`live --replay`): both cameras deliver
// its frames at the shot's frame rate, after a lead-in of its first frame held still, so the
// armed loop sees a still scene and then the shot, and the motion trigger fires at its first
// moving frame. The frames are read into memory first, so the disk does not set the pace.
#pragma once

#include "capture/frame_source.h"

#include <chrono>
#include <filesystem>
#include <vector>

namespace sb {

class ReplaySource : public FrameSource {
 public:
  // Throws FileError for a shot that cannot be read, FrameError for a frame that cannot.
  ReplaySource(const std::filesystem::path& shot_dir, double lead_s);

  int width() const override;
  int height() const override;
  PixelFormat pixel_format() const override;
  double fps() const override;
  bool synchronized() const override { return true; }
  std::string camera_name(int camera) const override;
  void start() override;
  void stop() override {}
  std::optional<CameraFrame> next(int camera, std::chrono::milliseconds timeout) override;

  const Shot& shot() const { return shot_; }
  int lead_frames() const { return lead_frames_; }
  int total_frames() const { return lead_frames_ + static_cast<int>(pairs_.size()); }  // what next() delivers

 private:
  Shot shot_;
  std::vector<StereoPair> pairs_;  // empty images where the shot's frame is dropped or missing
  int lead_frames_ = 0;
  std::chrono::steady_clock::time_point start_;
  int next_[2] = {0, 0};
};

}  // namespace sb
