// The window of `stickbend live`: both camera images while armed, the bend of the shot being
// processed frame by frame, its peak frame with the A-B and A-C angles and the bend plot, and
// the session's table of shots. The live loop (app/live_command.cpp) owns the state; the window
// only reads a snapshot of it each display frame and sends back the user's commands. This
// header is free of GLFW, ImGui and Vulkan.
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "geometry/types.h"

namespace sb::viewer {

// One processed frame of the shot in hand: what the bend plot draws.
struct LiveFrameAngles {
  int frame = 0;
  bool ok = false;
  double angle_ab_deg = 0, angle_ac_deg = 0;
};

// One row of the session table.
struct LiveShotRow {
  int number = 0;           // NNNN of SESSION/NNNN
  std::string time;         // wall-clock time of the trigger, "HH:MM:SS"
  std::string state;        // "queued", "processing 12/60", "done", "failed: why"
  int frames = 0;
  double max_angle_ab_deg = 0, max_angle_ac_deg = 0;  // so far
  int peak_frame = -1;      // -1: no peak yet
  double latency_s = -1;    // shot's last frame to its peak on screen; -1: not yet
};

struct LiveSnapshot {
  // Increases whenever anything below changes, so the window re-uploads only then.
  std::uint64_t version = 0;
  std::string status;  // one line: "armed: waiting for motion (T to trigger)", "recording", ...
  bool armed = false;  // true: the cameras are shown full size; false: the shot's bend is
  cv::Mat left, right;  // the latest camera images, CV_8UC1 or CV_8UC3 (BGR); empty: none yet
  // The shot being processed (or the last one done): its template's triangles and the last
  // processed frame's vertex positions (camera-0 frame, metres), and the rest shape.
  std::vector<Triangle> triangles;
  std::vector<Vec3> rest_positions;
  std::vector<Vec3> positions;  // empty: no frame processed yet
  int frame = -1;               // the frame `positions` belong to
  std::vector<LiveFrameAngles> angles;  // every frame processed so far, in order
  std::optional<LiveFrameAngles> peak;  // set once the bend has passed its peak (or at done)
  std::vector<LiveShotRow> session;
};

enum class LiveCommand { trigger, quit };

struct LiveWindowOptions {
  int width = 1280;
  int height = 800;
  std::string device;  // Vulkan device name filter
  bool validation = false;
  // Tests and docs: save the window as a PNG once `screenshot_when` says so (it sees the
  // snapshot of the frame about to be drawn), then close.
  std::optional<std::filesystem::path> screenshot;
  std::function<bool(const LiveSnapshot&)> screenshot_when;
};

struct LiveWindowReport {
  int frames_drawn = 0;
  std::size_t validation_errors = 0;
  std::string validation_messages;
};

// Runs the window on the calling thread until the user closes it, `quit` is sent by a key (Q,
// Esc), `keep_open` returns false, or the screenshot is taken. T or space sends `trigger`.
// `snapshot` is called once per display frame from this thread, and must be cheap (the loop's
// state under its lock, images shared not copied). Throws NoWindowError (viewer/window.h) when
// no window can be opened.
LiveWindowReport run_live_window(const LiveWindowOptions& options, const std::function<LiveSnapshot()>& snapshot,
                                 const std::function<void(LiveCommand)>& command,
                                 const std::function<bool()>& keep_open, std::ostream& log);

}  // namespace sb::viewer
