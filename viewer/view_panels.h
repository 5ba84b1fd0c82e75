// `stickbend view`'s Dear ImGui panels: Result (playback, bend angles, colouring, overlays),
// Help, and Cameras, which keeps the space the renderer blits the camera images into. The
// header is free of ImGui, GLFW and Vulkan.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "viewer/offscreen.h"
#include "viewer/result.h"
#include "viewer/view_state.h"

namespace sb::viewer {

// The panels' places in a window of `window` pixels, and the 3D view's between them.
ViewLayout layout_view(PixelSize window, bool show_cameras);

// What the panels show beside the view state.
struct PanelContent {
  const ResultCache& result;
  const LoadedFrame* shown;  // the frame at the position; nullptr when it failed to load
  int frame = 0;             // its frame number
  bool follow = false;
  const std::string& status;      // why the camera images could not be read; empty: fine
  const std::string& shot_error;  // why the shot could not be opened; empty: fine
  std::array<PixelSize, 2> camera_images;  // 0 x 0: none yet
};

// One ImGui frame (after the backends' NewFrame; ends in ImGui::Render): the panels, which edit
// `state`. Returns where the camera images go (empty rectangles without them).
std::array<PixelRect, 2> draw_panels(const PanelContent& content, const ViewLayout& layout, ViewState& state);

// Pieces `live` draws too, inside the current ImGui window, the full width of its content region.
struct AnglePlotOptions {
  float height = 140;
  const char* empty_text = "no angles.csv (yet)";  // shown with fewer than two samples
  std::optional<int> peak_frame;                    // a marked line at this frame
};
// The bend-angle curves (A-B, A-C over frames), a line at `current_frame`, the maximum labelled.
void angle_plot(const std::vector<AngleSample>& angles, int current_frame, const AnglePlotOptions& options = {});
// The colour scale bar with its range.
void legend_bar(const LegendScale& scale);

}  // namespace sb::viewer
