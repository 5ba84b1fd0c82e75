// `stickbend view`: the result in a GLFW window with a Vulkan swapchain, the mesh renderer of
// `render` and Dear ImGui panels. This header is free of GLFW, ImGui and Vulkan.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>

namespace sb::viewer {

struct ViewOptions {
  std::filesystem::path result;               // OUT, SHOT/truth or SHOT
  std::optional<std::filesystem::path> shot;  // camera images; default: the shot of a truth/ result
  bool follow = false;                        // re-scan for frames while `process` writes them
  int width = 1280;
  int height = 800;
  // Save the swapchain image after `frames` frames as a PNG and close (tests, docs).
  std::optional<std::filesystem::path> screenshot;
  int frames = 0;                             // 0: run until the window is closed
  bool play = false;                          // start playing
  std::optional<int> start_frame;             // the frame number shown first; default: the first
  bool ghost = false;                         // start with the rest shape ghost on
  bool strain = false;                        // start colouring by strain instead of deflection
  std::string device;
  bool validation = false;
};

// No display or no Vulkan surface support: a message that points to `stickbend render`.
class NoWindowError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ViewReport {
  int frames_drawn = 0;
  std::size_t validation_errors = 0;
  std::string validation_messages;
};

ViewReport run_view(const ViewOptions& options, std::ostream& log);

}  // namespace sb::viewer
