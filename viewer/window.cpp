// The window of `stickbend view`: the frame loop, which hands the view state through view_input,
// view_panels and view_renderer in that order, in the window and swapchain of window_loop.h.
#include "viewer/window.h"

#include <algorithm>
#include <chrono>
#include <ostream>
#include <tuple>

#include "capture/shot.h"
#include "viewer/camera_overlay.h"
#include "viewer/result.h"
#include "viewer/view_input.h"
#include "viewer/view_panels.h"
#include "viewer/view_renderer.h"
#include "viewer/window_loop.h"

namespace sb::viewer {
namespace fs = std::filesystem;

ViewReport run_view(const ViewOptions& options, std::ostream& log) {
  ResultCache loaded;
  refresh(options.result, loaded);
  if (!options.follow && loaded.index.frames.empty() && !fs::is_directory(loaded.index.dir / "meshes")) {
    // Nothing will ever appear: say so here rather than in an empty window.
    throw ResultError(loaded.error);
  }
  std::optional<Shot> shot;
  std::string shot_error;
  if (const auto shot_dir = options.shot ? options.shot : loaded.index.shot_dir) {
    try {
      shot = open_shot(*shot_dir);
    } catch (const std::exception& e) {
      shot_error = e.what();
    }
  }

  WindowLoop window({"stickbend view", options.width, options.height, options.device, options.validation});

  ViewState state;
  state.playing = options.play;
  state.ghost = options.ghost;
  state.strain = options.strain;
  if (options.start_frame) {
    const auto& frames = loaded.index.frames;
    state.position = static_cast<std::size_t>(std::lower_bound(frames.begin(), frames.end(), *options.start_frame) -
                                              frames.begin());
  }
  std::string status;
  // What the camera images show: frame, mesh drawn over them, strain colours, colour scale
  // (it grows while --follow loads frames).
  std::tuple<int, bool, bool, double> camera_content{-1, false, false, 0.0};
  auto last_scan = std::chrono::steady_clock::now();
  auto last_time = window.time();

  while (window.open()) {
    window.poll_events();
    const double now = window.time();
    const double dt = now - last_time;
    last_time = now;

    if ((options.follow || loaded.index.frames.empty()) &&
        std::chrono::steady_clock::now() - last_scan > std::chrono::milliseconds(500)) {
      const std::size_t before = loaded.index.frames.size();
      const bool at_end = before == 0 || state.position + 1 >= before;
      refresh(options.result, loaded);
      // Near-live: while the newest frame is shown, keep showing the newest.
      if (at_end && loaded.index.frames.size() > before) state.position = loaded.index.frames.size() - 1;
      last_scan = std::chrono::steady_clock::now();
    }
    const std::size_t count = loaded.index.frames.size();
    const ViewLayout layout = layout_view(window.extent(), shot.has_value() || !shot_error.empty());
    const double aspect = static_cast<double>(layout.scene.size.width) / layout.scene.size.height;
    if (!state.camera_fitted && !loaded.bounds.empty()) fit_camera(loaded.bounds, state, aspect);
    if (apply_input(state, count, layout.scene)) window.close();
    advance_playback(state, dt, count);
    const int current_frame = count > 0 ? loaded.index.frames[state.position] : 0;
    const LoadedFrame* shown = loaded.at(state.position);
    SceneOptions scene_options;
    scene_options.colour = state.strain ? ColourBy::strain : ColourBy::deflection;
    scene_options.max_deflection = loaded.max_deflection;
    scene_options.max_strain = loaded.max_strain;
    scene_options.ghost = state.ghost;
    scene_options.cloud = state.cloud;
    scene_options.curve = state.curve;
    const DrawScene scene = shown ? make_scene(*shown, scene_options) : DrawScene{};

    ViewRenderer& renderer = window.renderer();
    const std::tuple<int, bool, bool, double> wanted{current_frame, state.project && shown, state.strain,
                                                     state.strain ? loaded.max_strain : loaded.max_deflection};
    if (shot && wanted != camera_content && count > 0) {
      // The GPU is done with the staging buffers: the previous frame's fence was waited on.
      window.wait_for_last_frame();
      try {
        const StereoPair pair = read_stereo_pair(*shot, current_frame);
        if (std::get<1>(wanted)) {
          renderer.set_camera_images(overlay_mesh(pair.left, scene.mesh, shot->calibration, 0),
                                     overlay_mesh(pair.right, scene.mesh, shot->calibration, 1));
        } else {
          renderer.set_camera_images(pair.left, pair.right);
        }
        status.clear();
      } catch (const std::exception& e) {
        renderer.clear_camera_images();
        status = e.what();
      }
      camera_content = wanted;
    }

    window.new_imgui_frame();
    const PanelContent content{loaded,         shown,      current_frame, options.follow,
                               status,         shot_error, renderer.camera_image_sizes()};
    const std::array<PixelRect, 2> camera_rects = draw_panels(content, layout, state);

    const bool take_screenshot = options.screenshot && window.frames_drawn() + 1 >= std::max(1, options.frames);
    const FrameView view{orbit_camera(state.target, state.distance, state.yaw_deg, state.pitch_deg), layout.scene,
                         layout.show_cameras, camera_rects, take_screenshot};
    if (!window.draw(scene, view)) continue;
    if (take_screenshot) {
      window.save_screenshot(*options.screenshot);
      log << "screenshot of frame " << current_frame << " after " << window.frames_drawn() << " drawn frames: "
          << options.screenshot->string() << "\n";
      break;
    }
    if (options.frames > 0 && window.frames_drawn() >= options.frames) break;
  }
  return window.report<ViewReport>();
}

}  // namespace sb::viewer
