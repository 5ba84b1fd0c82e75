// Private to the viewer's window code: what `stickbend view` (window.cpp) and `stickbend live`
// (live_window.cpp) share. A GLFW window with its Vulkan surface and swapchain, the mesh renderer
// (view_renderer.h), Dear ImGui's context and backends, and one frame's acquire, record, submit
// and present, with the screenshot. One frame in flight. The header is free of GLFW and ImGui
// (window_loop.cpp holds them); each window draws its own panels between new_imgui_frame() and
// ImGui::Render().
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

#include "viewer/scene.h"
#include "viewer/view_renderer.h"
#include "viewer/view_state.h"

namespace sb::viewer {

struct WindowSetup {
  std::string title;
  int width = 1280;
  int height = 800;
  std::string device;  // Vulkan device name filter
  bool validation = false;
};

class WindowLoop {
 public:
  // Opens the window and starts everything; throws NoWindowError (window.h) without a display,
  // Vulkan surface support or a device that can present.
  explicit WindowLoop(const WindowSetup& setup);
  ~WindowLoop();  // waits for the GPU before anything goes
  WindowLoop(const WindowLoop&) = delete;
  WindowLoop& operator=(const WindowLoop&) = delete;

  bool open() const;   // false once the user closed the window or close() was called
  void close();
  void poll_events();
  // Waits up to `seconds` for an event: a loop that need not run flat out (lavapipe draws on
  // the CPU the processing needs) caps its rate so.
  void wait_events(double seconds);
  double time() const;  // seconds since the window opened
  PixelSize extent() const;  // the swapchain image's size (0 x 0 when minimised)
  ViewRenderer& renderer();

  // Waits for the last frame, after which the renderer's camera images may be rewritten.
  void wait_for_last_frame();
  // ImGui's backends' NewFrame: the caller goes on with ImGui::NewFrame() ... ImGui::Render().
  void new_imgui_frame();
  // After ImGui::Render(): draws `scene` and ImGui's draw data into the next swapchain image and
  // presents it, recreating the swapchain first when it went stale. Returns false when nothing
  // was drawn (minimised, out of date); the loop then goes on with its next frame. With
  // view.screenshot, the image is copied out for save_screenshot (throws NoWindowError when the
  // swapchain cannot be copied from).
  bool draw(const DrawScene& scene, const FrameView& view);
  // Once a frame drawn with view.screenshot: waits for it and writes its image as a PNG.
  void save_screenshot(const std::filesystem::path& path);

  int frames_drawn() const;
  // Waits for the GPU, then what the validation layers reported (STICKBEND_VALIDATION=1).
  std::size_t validation_errors();
  std::string validation_messages();  // one a line
  // Those three as a ViewReport or LiveWindowReport (frames_drawn, validation_errors, _messages).
  template <class Report>
  Report report() {
    Report r;
    r.frames_drawn = frames_drawn();
    r.validation_errors = validation_errors();
    r.validation_messages = validation_messages();
    return r;
  }

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace sb::viewer
