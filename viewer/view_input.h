// `stickbend view`'s keys, mouse and clock turned into ViewState changes. Part of the window code
// (it reads GLFW's keys through ImGui); the header is free of GLFW, ImGui and Vulkan.
#pragma once

#include <cstddef>

#include "viewer/scene.h"
#include "viewer/view_state.h"

namespace sb::viewer {

// The keys and mouse the panels did not take, since the last ImGui frame, for a result of
// `frame_count` frames drawn in `scene`. Returns true when the user asked to quit.
bool apply_input(ViewState& state, std::size_t frame_count, const PixelRect& scene);
// The mouse part of apply_input: orbit (left drag), pan (right, or Shift + left) and zoom (wheel).
void apply_mouse(ViewState& state, const PixelRect& scene);

// `stickbend live`'s keys since the last ImGui frame: T or Space trigger, Q or Esc quit.
struct LiveKeys {
  bool trigger = false;
  bool quit = false;
};
LiveKeys live_keys();

// Steps the position by the time played since the last frame (`dt` seconds).
void advance_playback(ViewState& state, double dt, std::size_t frame_count);

// Points the orbit camera at `bounds` as state.preset frames them at `aspect` (width / height).
void fit_camera(const Bounds& bounds, ViewState& state, double aspect);

}  // namespace sb::viewer
