// `stickbend process`: the frame pipeline over a shot, writing the result directory described
// in docs/output-format.md as it goes (every file atomically; report.json says "complete" only
// at the end), resumable after an interruption.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/frame_pipeline.h"
#include "stick_template/stick_template.h"

namespace sb {

struct ProcessOptions {
  Backend backend = Backend::cpu;
  std::string device;              // Vulkan device name filter (gpu backend)
  gpu::Context* context = nullptr; // gpu backend: use this device instead of opening one
  int first_frame = 0;             // frames [first_frame, end_frame) of the shot
  int end_frame = -1;              // -1: to the end
  std::optional<std::filesystem::path> markers;  // marker frames A, B, C instead of the template's
  bool resume = false;             // continue an interrupted run in the same OUT; none there: start one
  PipelineOptions pipeline;
  // After each frame: (frames done, frames in all).
  std::function<void(int, int)> progress;
};

struct ProcessSummary {
  std::string backend, device, bend_solver, stereo;
  int frames = 0, failed_frames = 0, resumed_frames = 0;
  double max_angle_ab_deg = 0, max_angle_ac_deg = 0;
  int max_angle_ab_frame = -1, max_angle_ac_frame = -1;
  std::map<std::string, double> median_ms;  // per stage, over the frames processed in this run
  double seconds = 0;
  std::vector<std::string> failures;        // "frame N: stage: why"
};

// Throws FileError / std::invalid_argument for a shot, template, marker file or frame range
// that cannot be used; frames that fail are reported, not thrown.
ProcessSummary process_shot(const std::filesystem::path& shot_dir, const StickTemplate& stick,
                            const std::filesystem::path& out, const ProcessOptions& options);

// Marker frames from a JSON file: {"markers": [{"name": "A", "vertices": [origin, along, side]},
// ...]} with at least three frames, vertex indices into the template. Throws FileError.
std::vector<MarkerFrame> read_marker_frames(const std::filesystem::path& path, std::size_t vertex_count);

}  // namespace sb
