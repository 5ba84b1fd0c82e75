// The window both `view` and `live` draw in (window_loop.h): GLFW, the Vulkan surface and
// swapchain, Dear ImGui's backends, and one frame's acquire, record, submit and present. One
// frame in flight: the CPU waits for the previous frame's fence before it touches buffers again,
// which is plenty for a 2,200-vertex mesh.
#include "viewer/window_loop.h"

// Vulkan before GLFW: glfw3.h declares glfwCreateWindowSurface only when Vulkan is declared.
#include "viewer/vulkan_device.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>

#include <algorithm>
#include <stdexcept>

#include "viewer/window.h"

namespace sb::viewer {
namespace {

constexpr const char* kRenderHint = "Use `stickbend render OUT --all --out DIR` to draw the result off-screen instead.";

// glfwInit/glfwTerminate and the window, released in reverse order.
struct GlfwWindow {
  GLFWwindow* window = nullptr;
  GlfwWindow(const std::string& title, int width, int height) {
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
    window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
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

// Members in the order run_view's locals had: each goes before what it was made from.
struct WindowLoop::State {
  GlfwWindow window;
  std::unique_ptr<GraphicsDevice> gpu;
  vk::raii::SurfaceKHR surface = nullptr;
  vk::Format depth_format = vk::Format::eUndefined;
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
  bool swapchain_stale = false;
  int frames_drawn = 0;

  State(const WindowSetup& setup) : window(setup.title, setup.width, setup.height) {}

  void wait_for_fence() const {
    if (gpu->device.waitForFences(*in_flight, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess) {
      throw std::runtime_error("waiting for a Vulkan fence failed");
    }
  }
};

WindowLoop::WindowLoop(const WindowSetup& window_setup) : s_(std::make_unique<State>(window_setup)) {
  State& s = *s_;
  std::uint32_t extension_count = 0;
  const char** glfw_extensions = glfwGetRequiredInstanceExtensions(&extension_count);
  if (!glfw_extensions) throw NoWindowError("GLFW reports no Vulkan surface extensions for this display. " + std::string(kRenderHint));
  DeviceSetup setup;
  setup.name_filter = window_setup.device;
  setup.validation = window_setup.validation;
  setup.swapchain = true;
  for (std::uint32_t i = 0; i < extension_count; ++i) setup.instance_extensions.emplace_back(glfw_extensions[i]);
  setup.can_present = [&s](const vk::raii::PhysicalDevice& physical, std::uint32_t family) {
    return physical.getSurfaceSupportKHR(family, *s.surface) == VK_TRUE;
  };
  try {
    s.gpu = GraphicsDevice::create_instance(setup);
    VkSurfaceKHR raw = VK_NULL_HANDLE;
    if (glfwCreateWindowSurface(*s.gpu->instance, s.window.window, nullptr, &raw) != VK_SUCCESS) {
      throw NoWindowError("cannot create a Vulkan surface for the window (no surface support). " + std::string(kRenderHint));
    }
    s.surface = vk::raii::SurfaceKHR(s.gpu->instance, raw);
    s.gpu->open_device(setup);
  } catch (const gpu::NoDeviceError& e) {
    throw NoWindowError(e.what());
  }
  GraphicsDevice& gpu = *s.gpu;
  s.sc.format = choose_format(gpu, s.surface);
  s.depth_format = gpu.depth_format();
  s.renderer = std::make_unique<ViewRenderer>(gpu, s.sc.format, s.depth_format);
  create_swapchain(gpu, s.surface, s.window.window, &s.renderer->render_pass(), s.depth_format, s.sc);
  s.command_buffers = vk::raii::CommandBuffers(gpu.device, {*gpu.command_pool, vk::CommandBufferLevel::ePrimary, 1});
  s.acquired = vk::raii::Semaphore(gpu.device, vk::SemaphoreCreateInfo{});
  s.in_flight = vk::raii::Fence(gpu.device, vk::FenceCreateInfo(vk::FenceCreateFlagBits::eSignaled));

  const vk::DescriptorPoolSize pool_size(vk::DescriptorType::eCombinedImageSampler, 8);
  s.imgui_pool = vk::raii::DescriptorPool(
      gpu.device, vk::DescriptorPoolCreateInfo(vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, 8, pool_size));
  ImGui::StyleColorsDark();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to wherever the viewer was started
  s.backends.glfw = ImGui_ImplGlfw_InitForVulkan(s.window.window, true);
  ImGui_ImplVulkan_InitInfo init{};
  init.Instance = *gpu.instance;
  init.PhysicalDevice = *gpu.physical;
  init.Device = *gpu.device;
  init.QueueFamily = gpu.queue_family;
  init.Queue = *gpu.queue;
  init.DescriptorPool = *s.imgui_pool;
  init.MinImageCount = 2;
  init.ImageCount = static_cast<std::uint32_t>(std::max<std::size_t>(2, s.sc.images.size()));
  init.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  s.backends.vulkan = ImGui_ImplVulkan_Init(&init, *s.renderer->render_pass());
  if (!s.backends.glfw || !s.backends.vulkan) throw std::runtime_error("Dear ImGui's GLFW or Vulkan backend failed to start");
  gpu.submit_and_wait([](const vk::raii::CommandBuffer& cmd) { ImGui_ImplVulkan_CreateFontsTexture(*cmd); });
  ImGui_ImplVulkan_DestroyFontUploadObjects();
}

WindowLoop::~WindowLoop() = default;

bool WindowLoop::open() const { return !glfwWindowShouldClose(s_->window.window); }
void WindowLoop::close() { glfwSetWindowShouldClose(s_->window.window, 1); }
void WindowLoop::poll_events() { glfwPollEvents(); }
void WindowLoop::wait_events(double seconds) { glfwWaitEventsTimeout(seconds); }
double WindowLoop::time() const { return glfwGetTime(); }
PixelSize WindowLoop::extent() const { return {s_->sc.extent.width, s_->sc.extent.height}; }
ViewRenderer& WindowLoop::renderer() { return *s_->renderer; }
void WindowLoop::wait_for_last_frame() { s_->wait_for_fence(); }
int WindowLoop::frames_drawn() const { return s_->frames_drawn; }

void WindowLoop::new_imgui_frame() {
  ImGui_ImplVulkan_NewFrame();
  ImGui_ImplGlfw_NewFrame();
}

bool WindowLoop::draw(const DrawScene& scene, const FrameView& view) {
  State& s = *s_;
  GraphicsDevice& gpu = *s.gpu;
  Swapchain& sc = s.sc;
  if (sc.extent.width == 0 || sc.extent.height == 0 || s.swapchain_stale) {
    int w = 0, h = 0;
    glfwGetFramebufferSize(s.window.window, &w, &h);
    if (w == 0 || h == 0) {
      glfwWaitEvents();  // minimised
      return false;
    }
    gpu.device.waitIdle();
    create_swapchain(gpu, s.surface, s.window.window, &s.renderer->render_pass(), s.depth_format, sc);
    s.swapchain_stale = false;
  }
  s.wait_for_fence();
  std::uint32_t image_index = 0;
  try {
    const auto [result, index] = sc.swapchain.acquireNextImage(UINT64_MAX, *s.acquired);
    if (result == vk::Result::eSuboptimalKHR) s.swapchain_stale = true;
    image_index = index;
  } catch (const vk::OutOfDateKHRError&) {
    s.swapchain_stale = true;
    return false;
  }
  gpu.device.resetFences(*s.in_flight);
  s.renderer->upload(scene);
  if (view.screenshot && !sc.can_copy) {
    throw NoWindowError("the swapchain cannot be copied from (no TRANSFER_SRC usage), so no screenshot; use `stickbend render`.");
  }
  const FrameTarget target{*sc.framebuffers[image_index], sc.images[image_index], sc.extent, sc.can_copy};
  const vk::raii::CommandBuffer& cmd = s.command_buffers.front();
  s.renderer->record(cmd, target, view, [](const vk::raii::CommandBuffer& c) {
    ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), *c);
  });
  using S = vk::PipelineStageFlagBits;
  const vk::PipelineStageFlags wait_stage = S::eColorAttachmentOutput | S::eTransfer;
  const vk::CommandBuffer handle = *cmd;
  const vk::Semaphore wait = *s.acquired;
  const vk::Semaphore signal = *sc.rendered[image_index];
  gpu.queue.submit(vk::SubmitInfo(wait, wait_stage, handle, signal), *s.in_flight);
  const vk::SwapchainKHR swapchain = *sc.swapchain;
  try {
    const vk::Result presented = gpu.queue.presentKHR(vk::PresentInfoKHR(signal, swapchain, image_index));
    if (presented == vk::Result::eSuboptimalKHR) s.swapchain_stale = true;
  } catch (const vk::OutOfDateKHRError&) {
    s.swapchain_stale = true;
  }
  ++s.frames_drawn;
  return true;
}

void WindowLoop::save_screenshot(const std::filesystem::path& path) {
  s_->wait_for_fence();
  s_->renderer->save_screenshot(path, s_->sc.extent, s_->sc.format);
}

std::size_t WindowLoop::validation_errors() {
  s_->gpu->device.waitIdle();
  return s_->gpu->log->error_count();
}

std::string WindowLoop::validation_messages() {
  s_->gpu->device.waitIdle();
  std::string out;
  for (const std::string& m : s_->gpu->log->messages()) out += m + "\n";
  return out;
}

}  // namespace sb::viewer
