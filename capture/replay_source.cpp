#include "capture/replay_source.h"

#include <cmath>
#include <thread>

namespace sb {

ReplaySource::ReplaySource(const std::filesystem::path& shot_dir, double lead_s) : shot_(open_shot(shot_dir)) {
  if (shot_.frames.empty()) throw FileError(shot_dir, "holds no frames to replay");
  for (int k = 0; k < static_cast<int>(shot_.frames.size()); ++k)
    pairs_.push_back(shot_.frames[static_cast<std::size_t>(k)].usable() ? read_stereo_pair(shot_, k) : StereoPair{});
  if (pairs_.front().left.empty()) throw FileError(shot_dir, "its first frame is not usable: nothing to hold still");
  lead_frames_ = static_cast<int>(std::lround(std::max(0.0, lead_s) * shot_.info.fps));
}

int ReplaySource::width() const { return shot_.info.width; }
int ReplaySource::height() const { return shot_.info.height; }
PixelFormat ReplaySource::pixel_format() const { return shot_.info.pixel_format; }
double ReplaySource::fps() const { return shot_.info.fps; }
std::string ReplaySource::camera_name(int camera) const {
  return "replay of " + shot_.dir.filename().string() + " camera " + std::to_string(camera);
}

void ReplaySource::start() {
  start_ = std::chrono::steady_clock::now();
  next_[0] = next_[1] = 0;
}

std::optional<CameraFrame> ReplaySource::next(int camera, std::chrono::milliseconds timeout) {
  const int i = next_[camera];
  const double period_s = 1.0 / shot_.info.fps;
  const auto due = start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(i * period_s));
  if (i >= total_frames() || due > std::chrono::steady_clock::now() + timeout) {
    std::this_thread::sleep_for(timeout);
    return std::nullopt;
  }
  std::this_thread::sleep_until(due);
  const int k = std::max(0, i - lead_frames_);  // the lead-in holds frame 0
  const StereoPair& pair = pairs_[static_cast<std::size_t>(k)];
  const cv::Mat& image = camera == 0 ? pair.left : pair.right;
  CameraFrame f;
  f.sequence = static_cast<std::uint64_t>(i);
  f.timestamp_ns = static_cast<std::int64_t>(std::llround(i * period_s * 1e9));
  f.host_timestamp_ns = 0;
  f.complete = !image.empty();
  if (f.complete) {
    f.data = image.data;
  } else {
    f.problem = "frame " + std::to_string(k) + " is dropped or missing in the recorded shot";
  }
  ++next_[camera];
  return f;
}

}  // namespace sb
