// Private to the viewer's .cpp files: the Vulkan device, the mesh pipeline and its buffers,
// shared by the off-screen renderer and the window. Members are in construction order, so
// destruction (reverse order) releases children before their device.
//
// Not runtime/'s sb::gpu::Context: that one is compute-only and cannot enable the surface and
// swapchain extensions a window needs. Device choice and validation reporting are runtime/'s.
#pragma once

#include <vulkan/vulkan_raii.hpp>

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "runtime/context.h"
#include "viewer/scene.h"

namespace sb::viewer {

struct DeviceSetup {
  std::string name_filter;  // --device; empty: STICKBEND_DEVICE, else by type
  bool validation = false;  // also on with STICKBEND_VALIDATION=1
  std::vector<std::string> instance_extensions;  // a window's surface extensions
  bool swapchain = false;
  // For a window: whether the queue family of the device can present to the surface.
  std::function<bool(const vk::raii::PhysicalDevice&, std::uint32_t family)> can_present;
};

struct GraphicsDevice {
  std::shared_ptr<gpu::ValidationLog> log = std::make_shared<gpu::ValidationLog>();
  std::unique_ptr<vk::raii::Context> loader;
  vk::raii::Instance instance = nullptr;
  vk::raii::DebugUtilsMessengerEXT messenger = nullptr;
  vk::raii::PhysicalDevice physical = nullptr;
  std::string device_name;
  std::uint32_t queue_family = 0;
  bool large_points = false;  // points wider than one pixel (enabled where the device has it)
  vk::raii::Device device = nullptr;
  vk::raii::Queue queue = nullptr;
  vk::raii::CommandPool command_pool = nullptr;

  // Throws gpu::NoDeviceError when no device has a graphics queue (that can present, for a window).
  static std::unique_ptr<GraphicsDevice> create(const DeviceSetup& setup);
  // The two halves of create, for a window, which makes its surface in between (the device
  // choice asks whether a queue can present to it).
  static std::unique_ptr<GraphicsDevice> create_instance(const DeviceSetup& setup);
  void open_device(const DeviceSetup& setup);

  std::uint32_t memory_type(std::uint32_t type_bits, vk::MemoryPropertyFlags wanted) const;
  void submit_and_wait(const std::function<void(const vk::raii::CommandBuffer&)>& record) const;
  // The first of D32, D24S8, D16 usable as a depth attachment.
  vk::Format depth_format() const;
};

// A buffer in host-visible memory, mapped for its lifetime (vertex and index data change every
// frame and are small: a 2,200-vertex stick is 80 KB).
struct HostBuffer {
  vk::raii::DeviceMemory memory = nullptr;
  vk::raii::Buffer buffer = nullptr;
  vk::DeviceSize size = 0;
  void* mapped = nullptr;

  HostBuffer() = default;
  HostBuffer(const GraphicsDevice& gpu, vk::DeviceSize size, vk::BufferUsageFlags usage);
};

// An image with its own device memory, and a view when its usage allows one.
struct Image {
  vk::raii::DeviceMemory memory = nullptr;
  vk::raii::Image image = nullptr;
  vk::raii::ImageView view = nullptr;

  Image() = default;
  Image(const GraphicsDevice& gpu, vk::Extent2D extent, vk::Format format, vk::ImageUsageFlags usage,
        vk::ImageAspectFlags aspect);
};

// A render pass with one colour and one depth attachment: cleared, colour kept for
// `colour_final_layout` (transfer source off-screen, present for a window).
vk::raii::RenderPass make_render_pass(const GraphicsDevice& gpu, vk::Format colour, vk::Format depth,
                                      vk::ImageLayout colour_final_layout);

// One DrawMesh as triangles, lines or points: vertex and index buffers it grows as needed, and
// the pipeline for one render pass.
class MeshDrawer {
 public:
  // `depth_test` false: drawn over everything drawn before it (the fitted axis, inside the mesh).
  MeshDrawer(const GraphicsDevice& gpu, const vk::raii::RenderPass& render_pass,
             vk::PrimitiveTopology topology = vk::PrimitiveTopology::eTriangleList, bool depth_test = true);
  // Copies the mesh to the buffers; call when the GPU no longer reads them (after a fence).
  void upload(const DrawMesh& mesh);
  // Inside the render pass: sets viewport and scissor to `area` and draws.
  void draw(const vk::raii::CommandBuffer& cmd, const Camera& camera, vk::Rect2D area) const;

 private:
  const GraphicsDevice* gpu_;
  float point_size_ = 1;
  vk::raii::PipelineLayout layout_ = nullptr;
  vk::raii::Pipeline pipeline_ = nullptr;
  HostBuffer vertices_;
  HostBuffer indices_;
  std::uint32_t index_count_ = 0;
};

// A DrawScene's four drawers for one render pass, the same for the off-screen renderer and the
// window's: the mesh (triangles), the ghost (lines), the cloud (points) and the fitted axis
// (lines over everything), drawn in that order.
class SceneDrawers {
 public:
  SceneDrawers(const GraphicsDevice& gpu, const vk::raii::RenderPass& render_pass);
  // Copies the scene to the buffers; call when the GPU no longer reads them (after a fence).
  void upload(const DrawScene& scene);
  // Inside the render pass: all four, each with viewport and scissor `area`.
  void draw(const vk::raii::CommandBuffer& cmd, const Camera& camera, vk::Rect2D area) const;

 private:
  MeshDrawer mesh_;
  MeshDrawer ghost_;
  MeshDrawer cloud_;
  MeshDrawer curve_;
};

// What make_render_pass's attachments are cleared to: the background (kBackgroundBgr) and the far depth.
std::array<vk::ClearValue, 2> scene_clear_values();

}  // namespace sb::viewer
