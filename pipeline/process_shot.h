// `stickbend process`: the frame pipeline over a shot, writing the result directory described
// in docs/output-format.md as it goes (every file atomically; report.json says "complete" only
// at the end), resumable after an interruption.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "capture/shot.h"
#include "pipeline/frame_pipeline.h"
#include "pipeline/frame_quality.h"
#include "stick_template/stick_template.h"

namespace sb {

// A frame as it is done, for a caller that shows the bend while the shot is processed (live).
struct ProcessedFrame {
  int frame = 0;
  bool ok = false;
  std::string failure;
  double angle_ab_deg = 0, angle_ac_deg = 0;
  FrameAssessment assessment;                    // ok or doubtful with reasons; failed when !ok
  const std::vector<Vec3>* positions = nullptr;  // the deformed template; null when !ok
  double ms = 0;                                 // the frame's wall time
};

struct ProcessOptions {
  Backend backend = Backend::cpu;
  std::string device;              // Vulkan device name filter (gpu backend)
  gpu::Context* context = nullptr; // gpu backend: use this device instead of opening one
  int first_frame = 0;             // frames [first_frame, end_frame) of the shot
  int end_frame = -1;              // -1: to the end
  std::optional<std::filesystem::path> markers;  // marker frames A, B, C instead of the template's
  bool resume = false;             // continue an interrupted run in the same OUT; none there: start one
  PipelineOptions pipeline;
  FrameQualityOptions quality;     // when a frame that did not fail is still doubtful
  // After each frame: (frames done, frames in all).
  std::function<void(int, int)> progress;
  // After each frame is written, with its angles and shape.
  std::function<void(const ProcessedFrame&)> frame_done;
  // Set from outside to stop after the frame in hand: what was written stays, resumable, and
  // process_shot throws Cancelled.
  const std::atomic<bool>* cancel = nullptr;
};

class Cancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ProcessSummary {
  std::string backend, device, bend_solver, stereo;
  int frames = 0, failed_frames = 0, resumed_frames = 0;
  double max_angle_ab_deg = 0, max_angle_ac_deg = 0;
  int max_angle_ab_frame = -1, max_angle_ac_frame = -1;
  // Failed frames that may hold a larger bend than the maxima (BendPeakWatch): the maxima are
  // of the frames reconstructed, and these were not.
  std::vector<int> peak_may_be_in_failed_frames;
  std::map<std::string, double> median_ms;  // per stage, over the frames processed in this run
  double seconds = 0;
  std::vector<std::string> failures;        // "frame N: stage: why"
  // Good frames whose checks did not all pass (pipeline/frame_quality.h): frame -> "reason; reason".
  std::map<int, std::string> doubts;
};

// Throws FileError / std::invalid_argument for a shot, template, marker file or frame range
// that cannot be used; frames that fail are reported, not thrown.
ProcessSummary process_shot(const std::filesystem::path& shot_dir, const StickTemplate& stick,
                            const std::filesystem::path& out, const ProcessOptions& options);

// Where frame k's images come from: the shot's files (read_stereo_pair), or for `live` the
// frames still in memory while the shot is written. Throws FrameError for a frame that cannot
// be used.
using PairReader = std::function<StereoPair(int frame)>;

// The same over a shot described by `shot` (its dir, info, calibration and frame records: the
// result names shot.dir, which --resume reads from later) with its images from `read`.
ProcessSummary process_shot(const Shot& shot, const PairReader& read, const StickTemplate& stick,
                            const std::filesystem::path& out, const ProcessOptions& options);

// The gpu backend's device: the first whose name holds `name_filter`. Throws std::runtime_error
// saying the cpu backend needs none where there is no device.
std::unique_ptr<gpu::Context> open_gpu_backend_device(const std::string& name_filter);

// Marker frames from a JSON file: {"markers": [{"name": "A", "vertices": [origin, along, side]},
// ...]} with at least three frames, vertex indices into the template. Throws FileError.
std::vector<MarkerFrame> read_marker_frames(const std::filesystem::path& path, std::size_t vertex_count);

}  // namespace sb
