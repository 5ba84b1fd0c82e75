// `stickbend view`'s renderer: records one frame into a swapchain image. The scene goes through
// the mesh drawers `render` uses, then the panels (an overlay the window code records, so that
// ImGui stays there), then the camera images are blitted into the space the Cameras panel keeps
// and, for a screenshot, the image is copied out. Vulkan; no GLFW or ImGui.
#pragma once

#include <opencv2/core/mat.hpp>

#include <array>
#include <filesystem>
#include <functional>

#include "viewer/view_state.h"
#include "viewer/vulkan_device.h"

namespace sb::viewer {

// The swapchain image a frame is drawn into, in the present layout before and after.
struct FrameTarget {
  vk::Framebuffer framebuffer;
  vk::Image image;
  vk::Extent2D extent;
  bool can_copy = false;  // TRANSFER_SRC and TRANSFER_DST usage (screenshot, camera images)
};

// What a frame shows beside the uploaded scene.
struct FrameView {
  Camera camera;
  PixelRect scene;                        // the 3D view
  bool show_cameras = false;
  std::array<PixelRect, 2> camera_rects;  // from the Cameras panel
  bool screenshot = false;                // copy the image out for save_screenshot
};

class ViewRenderer {
 public:
  ViewRenderer(const GraphicsDevice& gpu, vk::Format colour_format, vk::Format depth_format);
  const vk::raii::RenderPass& render_pass() const { return render_pass_; }

  // The buffers below are rewritten: call only once the GPU is done with the last frame (its fence).
  void upload(const DrawScene& scene);
  // The camera images (mono8 or BGR), blitted in every frame until replaced or cleared.
  void set_camera_images(const cv::Mat& left, const cv::Mat& right);
  void clear_camera_images();
  std::array<PixelSize, 2> camera_image_sizes() const;

  // Resets and records `cmd`; `overlay` is recorded inside the render pass, after the scene.
  void record(const vk::raii::CommandBuffer& cmd, const FrameTarget& target, const FrameView& view,
              const std::function<void(const vk::raii::CommandBuffer&)>& overlay);
  // Once the frame recorded with view.screenshot has finished: its image as a PNG.
  void save_screenshot(const std::filesystem::path& path, vk::Extent2D extent, vk::Format format) const;

 private:
  // A camera image on the GPU, refilled when the frame changes.
  struct CameraTexture {
    HostBuffer staging;
    Image image;
    vk::Extent2D extent{0, 0};
    bool valid = false;
  };
  void fill_camera(const cv::Mat& image, CameraTexture& tex);

  const GraphicsDevice* gpu_;
  vk::raii::RenderPass render_pass_;
  SceneDrawers drawers_;
  std::array<CameraTexture, 2> cameras_;
  HostBuffer screenshot_;
};

}  // namespace sb::viewer
