// `stickbend render`: the result drawn off-screen into PNG frames (and an MP4 where OpenCV can).
#pragma once

#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <utility>

#include "viewer/result.h"

namespace sb::viewer {

struct RenderJob {
  std::filesystem::path result;        // OUT, SHOT/truth or SHOT
  std::optional<int> frame;            // a frame number; nullopt: every frame
  std::filesystem::path out;           // a .png for one frame, a directory for all
  int width = 1280;
  int height = 720;
  ViewPreset view = ViewPreset::front;
  bool legend = true;
  bool ghost = false;                  // the rest shape's edges, fitted at the grip
  bool cloud = false;                  // OUT/clouds/NNNNNN.ply, where present
  bool curve = false;                  // the frame's row of OUT/curves.csv, where present
  bool strain = false;                 // colour by OUT/strain/NNNNNN.csv instead of deflection
  bool mp4 = true;                     // with every frame: DIR/render.mp4 where OpenCV can encode it
  std::string device;
  bool validation = false;
};

struct RenderReport {
  int frames_written = 0;
  bool mp4_written = false;
  std::string mp4_problem;             // why no MP4, when asked for and not written
  double median_ms = 0;                // per frame, GPU render and read back
  std::string device_name;
};

// Throws ResultError / gpu::NoDeviceError / std::runtime_error with a message for the user.
RenderReport run_render(const RenderJob& job, std::ostream& log);

// "1280x720" -> {1280, 720}; throws std::invalid_argument.
std::pair<int, int> parse_size(const std::string& text);

}  // namespace sb::viewer
