// The window of `stickbend view`: GLFW, the Vulkan surface and swapchain, Dear ImGui's backends
// and the frame loop, which hands the view state through view_input, view_panels and
// view_renderer in that order. One frame in flight: the CPU waits for the previous frame's fence
// before it touches buffers again, which is plenty for a 2,200-vertex mesh.
#include "viewer/window.h"

// Vulkan before GLFW: glfw3.h declares glfwCreateWindowSurface only when Vulkan is declared.
#include "viewer/vulkan_device.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>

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

namespace sb::viewer {
namespace fs = std::filesystem;
namespace {

constexpr const char* kRenderHint = "Use `stickbend render OUT --all --out DIR` to draw the result off-screen instead.";

// glfwInit/glfwTerminate and the window, released in reverse order.
struct GlfwWindow {
  GLFWwindow* window = nullptr;
  GlfwWindow(int width, int height) {
    if (!glfwInit()) {
      const char* why = nullptr;
      glfwGetError(&why);
      throw NoWindowError(std::string("cannot open a window: ") + (why ? why : "GLFW could not initialise") +
                          " (is DISPLAY set, and an X server or Wayland running?). " + kRenderHint);
    }
    if (!glfwVulkanSupported()) {
      glfwTerminate();
      throw NoWindowError(std::string("cannot open a window: GLFW finds no Vulkan loader with surface support. ") +
                          kRenderHint);
    }
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    window = glfwCreateWindow(width, height, "stickbend view", nullptr, nullptr);
    if (!window) {
      glfwTerminate();
      throw NoWindowError(std::string("cannot create a window of ") + std::to_string(width) + "x" +
                          std::to_string(height) + ". " + kRenderHint);
    }
  }
  ~GlfwWindow() {
    glfwDestroyWindow(window);
    glfwTerminate();
  }
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;
};

struct ImGuiContextGuard {
  ImGuiContextGuard() { ImGui::CreateContext(); }
  ~ImGuiContextGuard() { ImGui::DestroyContext(); }
  ImGuiContextGuard(const ImGuiContextGuard&) = delete;
  ImGuiContextGuard& operator=(const ImGuiContextGuard&) = delete;
};

// Backends shut down before the device goes (declared after it), each only if it started.
struct ImGuiBackends {
  bool glfw = false;
  bool vulkan = false;
  ~ImGuiBackends() {
    if (vulkan) ImGui_ImplVulkan_Shutdown();
    if (glfw) ImGui_ImplGlfw_Shutdown();
  }
};

// The swapchain and everything sized by it.
struct Swapchain {
  vk::raii::SwapchainKHR swapchain = nullptr;
  vk::Format format = vk::Format::eUndefined;
  vk::Extent2D extent{0, 0};
  bool can_copy = false;  // TRANSFER_SRC and TRANSFER_DST usage (screenshot, camera images)
  std::vector<vk::Image> images;
  std::vector<vk::raii::ImageView> views;
  Image depth;
  std::vector<vk::raii::Framebuffer> framebuffers;
  std::vector<vk::raii::Semaphore> rendered;  // one per image: presentation waits on it
};

std::uint32_t clamp_u32(std::uint32_t v, std::uint32_t lo, std::uint32_t hi) { return std::max(lo, std::min(v, hi)); }

void create_swapchain(const GraphicsDevice& gpu, const vk::raii::SurfaceKHR& surface, GLFWwindow* window,
                      const vk::raii::RenderPass* render_pass, vk::Format depth_format, Swapchain& sc) {
  const vk::SurfaceCapabilitiesKHR caps = gpu.physical.getSurfaceCapabilitiesKHR(*surface);
  int fb_w = 0, fb_h = 0;
  glfwGetFramebufferSize(window, &fb_w, &fb_h);
  vk::Extent2D extent = caps.currentExtent;
  if (extent.width == UINT32_MAX) {
    extent = vk::Extent2D(clamp_u32(static_cast<std::uint32_t>(fb_w), caps.minImageExtent.width, caps.maxImageExtent.width),
                          clamp_u32(static_cast<std::uint32_t>(fb_h), caps.minImageExtent.height, caps.maxImageExtent.height));
  }
  const vk::ImageUsageFlags copy = vk::ImageUsageFlagBits::eTransferSrc | vk::ImageUsageFlagBits::eTransferDst;
  sc.can_copy = (caps.supportedUsageFlags & copy) == copy;
  std::uint32_t count = caps.minImageCount + 1;
  if (caps.maxImageCount > 0) count = std::min(count, caps.maxImageCount);
  const vk::SwapchainKHR old = *sc.swapchain;  // null on the first call
  const vk::SwapchainCreateInfoKHR info(
      {}, *surface, count, sc.format, vk::ColorSpaceKHR::eSrgbNonlinear, extent, 1,
      vk::ImageUsageFlagBits::eColorAttachment | (sc.can_copy ? copy : vk::ImageUsageFlags{}), vk::SharingMode::eExclusive,
      {}, caps.currentTransform, vk::CompositeAlphaFlagBitsKHR::eOpaque, vk::PresentModeKHR::eFifo, true, old);
  vk::raii::SwapchainKHR fresh(gpu.device, info);
  sc.framebuffers.clear();
  sc.views.clear();
  sc.rendered.clear();
  sc.swapchain = std::move(fresh);
  sc.extent = extent;
  sc.images = sc.swapchain.getImages();
  sc.depth = Image(gpu, extent, depth_format, vk::ImageUsageFlagBits::eDepthStencilAttachment,
                   vk::ImageAspectFlagBits::eDepth);
  for (const vk::Image image : sc.images) {
    sc.views.emplace_back(gpu.device, vk::ImageViewCreateInfo({}, image, vk::ImageViewType::e2D, sc.format, {},
                                                              {vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1}));
    sc.rendered.emplace_back(gpu.device, vk::SemaphoreCreateInfo{});
  }
  if (render_pass) {
    for (const vk::raii::ImageView& view : sc.views) {
      const std::array attachments = {*view, *sc.depth.view};
      sc.framebuffers.emplace_back(gpu.device, vk::FramebufferCreateInfo({}, **render_pass, attachments, extent.width,
                                                                         extent.height, 1));
    }
  }
}

vk::Format choose_format(const GraphicsDevice& gpu, const vk::raii::SurfaceKHR& surface) {
  const auto formats = gpu.physical.getSurfaceFormatsKHR(*surface);
  // UNORM like the off-screen image, so a screenshot and a `render` PNG have the same colours.
  for (const vk::Format wanted : {vk::Format::eB8G8R8A8Unorm, vk::Format::eR8G8B8A8Unorm}) {
    for (const auto& f : formats) {
      if (f.format == wanted && f.colorSpace == vk::ColorSpaceKHR::eSrgbNonlinear) return wanted;
    }
  }
  throw NoWindowError("the window surface offers neither B8G8R8A8_UNORM nor R8G8B8A8_UNORM. " + std::string(kRenderHint));
}

}  // namespace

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

  GlfwWindow window(options.width, options.height);
  std::uint32_t extension_count = 0;
  const char** glfw_extensions = glfwGetRequiredInstanceExtensions(&extension_count);
  if (!glfw_extensions) throw NoWindowError("GLFW reports no Vulkan surface extensions for this display. " + std::string(kRenderHint));
  DeviceSetup setup;
  setup.name_filter = options.device;
  setup.validation = options.validation;
  setup.swapchain = true;
  for (std::uint32_t i = 0; i < extension_count; ++i) setup.instance_extensions.emplace_back(glfw_extensions[i]);
  std::unique_ptr<GraphicsDevice> gpu;
  // Declared after gpu, so that they go before its device and instance.
  vk::raii::SurfaceKHR surface = nullptr;
  setup.can_present = [&](const vk::raii::PhysicalDevice& physical, std::uint32_t family) {
    return physical.getSurfaceSupportKHR(family, *surface) == VK_TRUE;
  };
  Swapchain sc;
  std::unique_ptr<ViewRenderer> renderer;
  vk::raii::DescriptorPool imgui_pool = nullptr;
  vk::raii::CommandBuffers command_buffers = nullptr;
  vk::raii::Semaphore acquired = nullptr;
  vk::raii::Fence in_flight = nullptr;
  ImGuiContextGuard imgui_context;
  ImGuiBackends backends;
  // Destroyed first: nothing above may go while the GPU still uses it (also on an exception).
  struct IdleGuard {
    std::unique_ptr<GraphicsDevice>& gpu;
    ~IdleGuard() {
      if (gpu && static_cast<bool>(*gpu->device)) gpu->device.waitIdle();
    }
  } idle_guard{gpu};

  try {
    gpu = GraphicsDevice::create_instance(setup);
    VkSurfaceKHR raw = VK_NULL_HANDLE;
    if (glfwCreateWindowSurface(*gpu->instance, window.window, nullptr, &raw) != VK_SUCCESS) {
      throw NoWindowError("cannot create a Vulkan surface for the window (no surface support). " + std::string(kRenderHint));
    }
    surface = vk::raii::SurfaceKHR(gpu->instance, raw);
    gpu->open_device(setup);
  } catch (const gpu::NoDeviceError& e) {
    throw NoWindowError(e.what());
  }
  sc.format = choose_format(*gpu, surface);
  const vk::Format depth_format = gpu->depth_format();
  renderer = std::make_unique<ViewRenderer>(*gpu, sc.format, depth_format);
  create_swapchain(*gpu, surface, window.window, &renderer->render_pass(), depth_format, sc);
  command_buffers = vk::raii::CommandBuffers(gpu->device, {*gpu->command_pool, vk::CommandBufferLevel::ePrimary, 1});
  acquired = vk::raii::Semaphore(gpu->device, vk::SemaphoreCreateInfo{});
  in_flight = vk::raii::Fence(gpu->device, vk::FenceCreateInfo(vk::FenceCreateFlagBits::eSignaled));

  const vk::DescriptorPoolSize pool_size(vk::DescriptorType::eCombinedImageSampler, 8);
  imgui_pool = vk::raii::DescriptorPool(
      gpu->device, vk::DescriptorPoolCreateInfo(vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, 8, pool_size));
  ImGui::StyleColorsDark();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to wherever the viewer was started
  backends.glfw = ImGui_ImplGlfw_InitForVulkan(window.window, true);
  ImGui_ImplVulkan_InitInfo init{};
  init.Instance = *gpu->instance;
  init.PhysicalDevice = *gpu->physical;
  init.Device = *gpu->device;
  init.QueueFamily = gpu->queue_family;
  init.Queue = *gpu->queue;
  init.DescriptorPool = *imgui_pool;
  init.MinImageCount = 2;
  init.ImageCount = static_cast<std::uint32_t>(std::max<std::size_t>(2, sc.images.size()));
  init.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  backends.vulkan = ImGui_ImplVulkan_Init(&init, *renderer->render_pass());
  if (!backends.glfw || !backends.vulkan) throw std::runtime_error("Dear ImGui's GLFW or Vulkan backend failed to start");
  gpu->submit_and_wait([](const vk::raii::CommandBuffer& cmd) { ImGui_ImplVulkan_CreateFontsTexture(*cmd); });
  ImGui_ImplVulkan_DestroyFontUploadObjects();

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
  auto last_time = glfwGetTime();
  ViewReport report;
  bool swapchain_stale = false;

  while (!glfwWindowShouldClose(window.window)) {
    glfwPollEvents();
    const double now = glfwGetTime();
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
    const ViewLayout layout =
        layout_view({sc.extent.width, sc.extent.height}, shot.has_value() || !shot_error.empty());
    const double aspect = static_cast<double>(layout.scene.size.width) / layout.scene.size.height;
    if (!state.camera_fitted && !loaded.bounds.empty()) fit_camera(loaded.bounds, state, aspect);
    if (apply_input(state, count, layout.scene)) glfwSetWindowShouldClose(window.window, 1);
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

    const std::tuple<int, bool, bool, double> wanted{current_frame, state.project && shown, state.strain,
                                                     state.strain ? loaded.max_strain : loaded.max_deflection};
    if (shot && wanted != camera_content && count > 0) {
      // The GPU is done with the staging buffers: the previous frame's fence was waited on.
      if (gpu->device.waitForFences(*in_flight, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess) {
        throw std::runtime_error("waiting for a Vulkan fence failed");
      }
      try {
        const StereoPair pair = read_stereo_pair(*shot, current_frame);
        if (std::get<1>(wanted)) {
          renderer->set_camera_images(overlay_mesh(pair.left, scene.mesh, shot->calibration, 0),
                                      overlay_mesh(pair.right, scene.mesh, shot->calibration, 1));
        } else {
          renderer->set_camera_images(pair.left, pair.right);
        }
        status.clear();
      } catch (const std::exception& e) {
        renderer->clear_camera_images();
        status = e.what();
      }
      camera_content = wanted;
    }

    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    const PanelContent content{loaded,         shown,      current_frame, options.follow,
                               status,         shot_error, renderer->camera_image_sizes()};
    const std::array<PixelRect, 2> camera_rects = draw_panels(content, layout, state);

    // Draw.
    if (sc.extent.width == 0 || sc.extent.height == 0 || swapchain_stale) {
      int w = 0, h = 0;
      glfwGetFramebufferSize(window.window, &w, &h);
      if (w == 0 || h == 0) {
        glfwWaitEvents();  // minimised
        continue;
      }
      gpu->device.waitIdle();
      create_swapchain(*gpu, surface, window.window, &renderer->render_pass(), depth_format, sc);
      swapchain_stale = false;
    }
    if (gpu->device.waitForFences(*in_flight, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess) {
      throw std::runtime_error("waiting for a Vulkan fence failed");
    }
    std::uint32_t image_index = 0;
    try {
      const auto [result, index] = sc.swapchain.acquireNextImage(UINT64_MAX, *acquired);
      if (result == vk::Result::eSuboptimalKHR) swapchain_stale = true;
      image_index = index;
    } catch (const vk::OutOfDateKHRError&) {
      swapchain_stale = true;
      continue;
    }
    gpu->device.resetFences(*in_flight);
    renderer->upload(scene);
    const bool take_screenshot = options.screenshot && report.frames_drawn + 1 >= std::max(1, options.frames);
    if (take_screenshot && !sc.can_copy) {
      throw NoWindowError("the swapchain cannot be copied from (no TRANSFER_SRC usage), so no screenshot; use `stickbend render`.");
    }
    const FrameTarget target{*sc.framebuffers[image_index], sc.images[image_index], sc.extent, sc.can_copy};
    const FrameView view{orbit_camera(state.target, state.distance, state.yaw_deg, state.pitch_deg), layout.scene,
                         layout.show_cameras, camera_rects, take_screenshot};
    const vk::raii::CommandBuffer& cmd = command_buffers.front();
    renderer->record(cmd, target, view, [](const vk::raii::CommandBuffer& c) {
      ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), *c);
    });
    using S = vk::PipelineStageFlagBits;
    const vk::PipelineStageFlags wait_stage = S::eColorAttachmentOutput | S::eTransfer;
    const vk::CommandBuffer handle = *cmd;
    const vk::Semaphore wait = *acquired;
    const vk::Semaphore signal = *sc.rendered[image_index];
    gpu->queue.submit(vk::SubmitInfo(wait, wait_stage, handle, signal), *in_flight);
    const vk::SwapchainKHR swapchain = *sc.swapchain;
    try {
      const vk::Result presented = gpu->queue.presentKHR(vk::PresentInfoKHR(signal, swapchain, image_index));
      if (presented == vk::Result::eSuboptimalKHR) swapchain_stale = true;
    } catch (const vk::OutOfDateKHRError&) {
      swapchain_stale = true;
    }
    ++report.frames_drawn;
    if (take_screenshot) {
      if (gpu->device.waitForFences(*in_flight, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess) {
        throw std::runtime_error("waiting for a Vulkan fence failed");
      }
      renderer->save_screenshot(*options.screenshot, sc.extent, sc.format);
      log << "screenshot of frame " << current_frame << " after " << report.frames_drawn << " drawn frames: "
          << options.screenshot->string() << "\n";
      break;
    }
    if (options.frames > 0 && report.frames_drawn >= options.frames) break;
  }
  gpu->device.waitIdle();
  report.validation_errors = gpu->log->error_count();
  for (const std::string& m : gpu->log->messages()) report.validation_messages += m + "\n";
  return report;
}

}  // namespace sb::viewer
