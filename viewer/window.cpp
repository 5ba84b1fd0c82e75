// The only file with GLFW and ImGui. One frame in flight: the CPU waits for the previous
// frame's fence before it touches buffers again, which is plenty for a 2,200-vertex mesh.
#include "viewer/window.h"

// Vulkan before GLFW: glfw3.h declares glfwCreateWindowSurface only when Vulkan is declared.
#include "viewer/vulkan_device.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ostream>
#include <tuple>
#include <numbers>

#include "capture/shot.h"
#include "geometry/files.h"
#include "viewer/camera_overlay.h"
#include "viewer/offscreen.h"
#include "viewer/result.h"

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

// A camera image on the GPU, refilled when the frame changes.
struct CameraTexture {
  HostBuffer staging;
  Image image;
  vk::Extent2D extent{0, 0};
  bool valid = false;
};

// Playback and camera state: plain data the panels edit.
struct ViewState {
  std::size_t position = 0;  // index into ResultIndex::frames
  bool playing = false;
  double speed_fps = 10;
  double play_clock = 0;
  double yaw_deg = 0, pitch_deg = 0, distance = 3;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  bool show_help = true;
  bool ghost = false;  // the rest shape's edges
  bool cloud = true;   // the frame's point cloud, where OUT/clouds has one
  bool curve = true;   // the fitted shaft axis, where curves.csv has the frame
  bool strain = false; // colour by strain instead of deflection
  bool project = true; // the mesh drawn over the camera images
  bool camera_fitted = false;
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

void image_barrier(const vk::raii::CommandBuffer& cmd, vk::Image image, vk::ImageLayout from, vk::ImageLayout to,
                   vk::AccessFlags src_access, vk::AccessFlags dst_access, vk::PipelineStageFlags src_stage,
                   vk::PipelineStageFlags dst_stage) {
  const vk::ImageMemoryBarrier barrier(src_access, dst_access, from, to, VK_QUEUE_FAMILY_IGNORED, VK_QUEUE_FAMILY_IGNORED,
                                       image, {vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1});
  cmd.pipelineBarrier(src_stage, dst_stage, {}, {}, {}, barrier);
}

// Fills a camera texture's staging buffer with a BGRA copy of `image` (mono8 or BGR).
void fill_camera(const GraphicsDevice& gpu, const cv::Mat& image, CameraTexture& tex) {
  cv::Mat bgra;
  cv::cvtColor(image, bgra, image.channels() == 1 ? cv::COLOR_GRAY2BGRA : cv::COLOR_BGR2BGRA);
  const vk::Extent2D extent(static_cast<std::uint32_t>(bgra.cols), static_cast<std::uint32_t>(bgra.rows));
  if (extent != tex.extent) {
    tex.image = Image(gpu, extent, vk::Format::eB8G8R8A8Unorm,
                      vk::ImageUsageFlagBits::eTransferDst | vk::ImageUsageFlagBits::eTransferSrc,
                      vk::ImageAspectFlagBits::eColor);
    tex.staging = HostBuffer(gpu, vk::DeviceSize{extent.width} * extent.height * 4, vk::BufferUsageFlagBits::eTransferSrc);
    tex.extent = extent;
  }
  std::memcpy(tex.staging.mapped, bgra.data, bgra.total() * 4);
  tex.valid = true;
}

void fit_camera(const ResultCache& loaded, ViewState& s, ViewPreset preset, double aspect) {
  const Camera c = frame_camera(loaded.bounds, preset, aspect);
  s.target = c.target;
  s.distance = (c.eye - c.target).norm();
  const Eigen::Vector3d f = (c.target - c.eye).normalized();
  s.pitch_deg = std::asin(std::clamp(f.y(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  s.yaw_deg = std::atan2(f.x(), f.z()) * 180.0 / std::numbers::pi;
  s.camera_fitted = true;
}

// The bend-angle curves, a line at the current frame and the maximum labelled.
void angle_plot(const std::vector<AngleSample>& angles, int current_frame) {
  const ImVec2 size(ImGui::GetContentRegionAvail().x, 140);
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImGui::InvisibleButton("angle plot", size);
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 p1(p0.x + size.x, p0.y + size.y);
  draw->AddRectFilled(p0, p1, IM_COL32(20, 20, 24, 255));
  draw->AddRect(p0, p1, IM_COL32(90, 90, 90, 255));
  if (angles.size() < 2) {
    draw->AddText(ImVec2(p0.x + 8, p0.y + 8), IM_COL32(200, 200, 200, 255), "no angles.csv (yet)");
    return;
  }
  const int f0 = angles.front().frame, f1 = std::max(angles.back().frame, f0 + 1);
  double lo = 0, hi = 1;
  for (const AngleSample& a : angles) {
    lo = std::min({lo, a.angle_ab_deg, a.angle_ac_deg});
    hi = std::max({hi, a.angle_ab_deg, a.angle_ac_deg});
  }
  const auto to_screen = [&](double frame, double deg) {
    return ImVec2(p0.x + 4 + static_cast<float>((frame - f0) / (f1 - f0)) * (size.x - 8),
                  p1.y - 14 - static_cast<float>((deg - lo) / (hi - lo)) * (size.y - 30));
  };
  const std::array<ImU32, 2> colours = {IM_COL32(90, 170, 255, 255), IM_COL32(255, 140, 60, 255)};
  for (int series = 0; series < 2; ++series) {
    for (std::size_t i = 1; i < angles.size(); ++i) {
      const auto value = [&](const AngleSample& a) { return series == 0 ? a.angle_ab_deg : a.angle_ac_deg; };
      draw->AddLine(to_screen(angles[i - 1].frame, value(angles[i - 1])), to_screen(angles[i].frame, value(angles[i])),
                    colours[series], 1.5f);
    }
  }
  const float x = to_screen(current_frame, 0).x;
  draw->AddLine(ImVec2(x, p0.y), ImVec2(x, p1.y), IM_COL32(255, 255, 255, 160), 1.0f);
  if (const auto max = angle_maximum(angles)) {
    const ImVec2 at = to_screen(max->frame_ac, max->angle_ac_deg);
    draw->AddCircleFilled(at, 4, colours[1]);
    char label[64];
    std::snprintf(label, sizeof label, "max A-C %.1f deg @ %d", max->angle_ac_deg, max->frame_ac);
    draw->AddText(ImVec2(std::min(at.x + 6, p1.x - 150), at.y), colours[1], label);
  }
  ImGui::TextColored(ImVec4(0.35f, 0.67f, 1, 1), "A-B");
  ImGui::SameLine();
  ImGui::TextColored(ImVec4(1, 0.55f, 0.24f, 1), "A-C");
  ImGui::SameLine();
  ImGui::TextUnformatted("bend angle (deg) over frames");
}

void legend_panel(const LegendScale& scale) {
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float w = ImGui::GetContentRegionAvail().x, h = 14;
  ImGui::InvisibleButton("legend", ImVec2(w, h));
  ImDrawList* draw = ImGui::GetWindowDrawList();
  constexpr int kSteps = 32;
  for (int i = 0; i < kSteps; ++i) {
    const auto c = colour_map((i + 0.5) / kSteps);
    const float x0 = p0.x + w * static_cast<float>(i) / kSteps, x1 = p0.x + w * static_cast<float>(i + 1) / kSteps;
    draw->AddRectFilled(ImVec2(x0, p0.y), ImVec2(x1, p0.y + h),
                        IM_COL32(c[0] * 255, c[1] * 255, c[2] * 255, 255));
  }
  ImGui::Text("%s: 0 .. %.2f %s", scale.title.c_str(), scale.max_value, scale.unit.c_str());
}

void help_panel() {
  ImGui::TextUnformatted(
      "Space        play / pause\n"
      "Left, Right  step one frame\n"
      "Home, End    first / last frame\n"
      "+, -         playback speed\n"
      "mouse left   orbit\n"
      "mouse right  pan (or Shift + left)\n"
      "wheel        zoom\n"
      "1, 2, 3      front / side / orbit view\n"
      "R            fit the camera to the stick\n"
      "G            rest shape ghost on / off\n"
      "P            point cloud on / off\n"
      "C            fitted curve on / off\n"
      "S            colour by strain / deflection\n"
      "M            mesh on the camera images on / off\n"
      "H            show / hide this help\n"
      "Esc, Q       quit");
}

void write_screenshot(const fs::path& path, const HostBuffer& buffer, vk::Extent2D extent, vk::Format format) {
  const cv::Mat raw(static_cast<int>(extent.height), static_cast<int>(extent.width), CV_8UC4, buffer.mapped);
  cv::Mat bgr;
  cv::cvtColor(raw, bgr, format == vk::Format::eB8G8R8A8Unorm ? cv::COLOR_BGRA2BGR : cv::COLOR_RGBA2BGR);
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", bgr, bytes)) throw std::runtime_error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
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
  vk::raii::RenderPass render_pass = nullptr;
  std::unique_ptr<MeshDrawer> mesh_drawer;
  std::unique_ptr<MeshDrawer> ghost_drawer;
  std::unique_ptr<MeshDrawer> cloud_drawer;
  std::unique_ptr<MeshDrawer> curve_drawer;
  vk::raii::DescriptorPool imgui_pool = nullptr;
  std::array<CameraTexture, 2> cameras;
  HostBuffer screenshot_buffer;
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
  render_pass = make_render_pass(*gpu, sc.format, depth_format, vk::ImageLayout::ePresentSrcKHR);
  create_swapchain(*gpu, surface, window.window, &render_pass, depth_format, sc);
  mesh_drawer = std::make_unique<MeshDrawer>(*gpu, render_pass);
  ghost_drawer = std::make_unique<MeshDrawer>(*gpu, render_pass, vk::PrimitiveTopology::eLineList);
  cloud_drawer = std::make_unique<MeshDrawer>(*gpu, render_pass, vk::PrimitiveTopology::ePointList);
  curve_drawer = std::make_unique<MeshDrawer>(*gpu, render_pass, vk::PrimitiveTopology::eLineList, /*depth_test=*/false);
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
  backends.vulkan = ImGui_ImplVulkan_Init(&init, *render_pass);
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
  ViewPreset preset = ViewPreset::orbit;
  std::string status;
  // What the camera textures show: frame, mesh drawn over them, strain colours, colour scale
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
    // Layout: the Result panel on the left, the camera images below the 3D view on the right.
    const bool show_cameras = shot.has_value() || !shot_error.empty();
    const float fw = static_cast<float>(sc.extent.width), fh = static_cast<float>(sc.extent.height);
    const float left_w = std::min(430.0f, fw * 0.4f);
    const float cameras_h = show_cameras ? std::min(260.0f, fh * 0.33f) : 0.0f;
    const vk::Rect2D view_rect(
        {static_cast<std::int32_t>(left_w + 20), 0},
        {static_cast<std::uint32_t>(std::max(1.0f, fw - left_w - 20)),
         static_cast<std::uint32_t>(std::max(1.0f, fh - (show_cameras ? cameras_h + 20 : 0.0f)))});
    const double aspect = static_cast<double>(view_rect.extent.width) / view_rect.extent.height;
    if (!state.camera_fitted && !loaded.bounds.empty()) fit_camera(loaded, state, preset, aspect);

    // Input the panels did not take.
    ImGuiIO& io = ImGui::GetIO();
    if (!io.WantCaptureKeyboard) {
      if (ImGui::IsKeyPressed(GLFW_KEY_SPACE)) state.playing = !state.playing;
      if (ImGui::IsKeyPressed(GLFW_KEY_RIGHT) && state.position + 1 < count) ++state.position;
      if (ImGui::IsKeyPressed(GLFW_KEY_LEFT) && state.position > 0) --state.position;
      if (ImGui::IsKeyPressed(GLFW_KEY_HOME)) state.position = 0;
      if (ImGui::IsKeyPressed(GLFW_KEY_END) && count > 0) state.position = count - 1;
      if (ImGui::IsKeyPressed(GLFW_KEY_KP_ADD) || ImGui::IsKeyPressed(GLFW_KEY_EQUAL)) state.speed_fps = std::min(275.0, state.speed_fps * 1.5);
      if (ImGui::IsKeyPressed(GLFW_KEY_KP_SUBTRACT) || ImGui::IsKeyPressed(GLFW_KEY_MINUS)) state.speed_fps = std::max(0.5, state.speed_fps / 1.5);
      if (ImGui::IsKeyPressed(GLFW_KEY_H)) state.show_help = !state.show_help;
      if (ImGui::IsKeyPressed(GLFW_KEY_G)) state.ghost = !state.ghost;
      if (ImGui::IsKeyPressed(GLFW_KEY_P)) state.cloud = !state.cloud;
      if (ImGui::IsKeyPressed(GLFW_KEY_C)) state.curve = !state.curve;
      if (ImGui::IsKeyPressed(GLFW_KEY_S)) state.strain = !state.strain;
      if (ImGui::IsKeyPressed(GLFW_KEY_M)) state.project = !state.project;
      if (ImGui::IsKeyPressed(GLFW_KEY_ESCAPE) || ImGui::IsKeyPressed(GLFW_KEY_Q)) glfwSetWindowShouldClose(window.window, 1);
      const std::array<std::pair<int, ViewPreset>, 3> presets = {
          {{GLFW_KEY_1, ViewPreset::front}, {GLFW_KEY_2, ViewPreset::side}, {GLFW_KEY_3, ViewPreset::orbit}}};
      for (const auto& [key, p] : presets) {
        if (ImGui::IsKeyPressed(key)) preset = p, state.camera_fitted = false;
      }
      if (ImGui::IsKeyPressed(GLFW_KEY_R)) state.camera_fitted = false;
    }
    if (!io.WantCaptureMouse) {
      const bool pan = ImGui::IsMouseDragging(ImGuiMouseButton_Right) ||
                       (ImGui::IsMouseDragging(ImGuiMouseButton_Left) && io.KeyShift);
      if (pan) {
        const Camera c = orbit_camera(state.target, state.distance, state.yaw_deg, state.pitch_deg);
        const Eigen::Vector3d f = (c.target - c.eye).normalized();
        const Eigen::Vector3d right = Eigen::Vector3d(0, 1, 0).cross(f).normalized();
        const Eigen::Vector3d down = f.cross(right);
        const double scale = state.distance / view_rect.extent.height;
        state.target -= scale * (io.MouseDelta.x * right + io.MouseDelta.y * down);
      } else if (ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
        state.yaw_deg += io.MouseDelta.x * 0.4;
        state.pitch_deg = std::clamp(state.pitch_deg + io.MouseDelta.y * 0.4, -85.0, 85.0);
      }
      if (io.MouseWheel != 0) state.distance *= std::pow(0.9, io.MouseWheel);
    }
    if (state.playing && count > 1) {
      state.play_clock += dt * state.speed_fps;
      while (state.play_clock >= 1) {
        state.play_clock -= 1;
        state.position = (state.position + 1) % count;
      }
    }
    if (count > 0) state.position = std::min(state.position, count - 1);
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

    // Panels.
    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_Once);
    ImGui::SetNextWindowSize(ImVec2(left_w, fh - 20), ImGuiCond_Once);
    ImGui::Begin("Result");
    ImGui::TextWrapped("%s", loaded.index.dir.string().c_str());
    if (!loaded.error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", loaded.error.c_str());
    if (const std::string e = loaded.error_at(state.position); !e.empty()) {
      ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", e.c_str());
    }
    if (!status.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", status.c_str());
    ImGui::Text("frame %d  (%zu of %zu with meshes)%s", current_frame, count ? state.position + 1 : 0, count,
                options.follow ? "  following" : "");
    if (ImGui::Button(state.playing ? "Pause" : "Play")) state.playing = !state.playing;
    ImGui::SameLine();
    if (ImGui::Button("<") && state.position > 0) --state.position;
    ImGui::SameLine();
    if (ImGui::Button(">") && state.position + 1 < count) ++state.position;
    ImGui::SameLine();
    float speed = static_cast<float>(state.speed_fps);
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat("##speed", &speed, 0.5f, 275.0f, "%.1f frames/s", ImGuiSliderFlags_Logarithmic)) state.speed_fps = speed;
    int scrub = static_cast<int>(state.position);
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderInt("##frame", &scrub, 0, std::max(0, static_cast<int>(count) - 1), "position %d")) {
      state.position = static_cast<std::size_t>(scrub);
    }
    angle_plot(loaded.index.angles, current_frame);
    if (const auto max = angle_maximum(loaded.index.angles)) {
      ImGui::Text("maximum bend%s: A-B %.1f deg (frame %d), A-C %.1f deg (frame %d)", options.follow ? " so far" : "",
                  max->angle_ab_deg, max->frame_ab, max->angle_ac_deg, max->frame_ac);
    }
    int colour_by = state.strain ? 1 : 0;
    ImGui::TextUnformatted("colour (S):");
    ImGui::SameLine();
    ImGui::RadioButton("deflection", &colour_by, 0);
    ImGui::SameLine();
    ImGui::RadioButton("strain", &colour_by, 1);
    state.strain = colour_by == 1;
    legend_panel(legend_scale(state.strain, loaded.max_deflection, loaded.max_strain));
    ImGui::Checkbox("rest shape ghost (G)", &state.ghost);
    ImGui::SameLine();
    ImGui::Checkbox("point cloud (P)", &state.cloud);
    ImGui::Checkbox("fitted curve (C)", &state.curve);
    ImGui::SameLine();
    ImGui::Checkbox("mesh on cameras (M)", &state.project);
    if (!loaded.tets_error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", loaded.tets_error.c_str());
    if (shown) {
      if (!shown->cloud_error.empty()) {
        ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", shown->cloud_error.c_str());
      } else if (!shown->cloud) {
        ImGui::TextDisabled("no point cloud for this frame");
      }
      if (!shown->strain_error.empty()) {
        ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", shown->strain_error.c_str());
      } else if (state.strain && shown->strain.empty()) {
        ImGui::TextDisabled("no strain for this frame (grey): OUT/strain/ or template/volume.ele is missing");
      }
      if (!shown->curve) ImGui::TextDisabled("no fitted curve for this frame");
    }
    ImGui::End();

    if (state.show_help) {
      ImGui::SetNextWindowPos(ImVec2(fw - 10, 10), ImGuiCond_Once, ImVec2(1, 0));
      ImGui::Begin("Help (H)", &state.show_help, ImGuiWindowFlags_AlwaysAutoResize);
      help_panel();
      ImGui::End();
    }
    // The camera images are copied over the swapchain image after the pass, into the space
    // this panel keeps free (the Vulkan backend of this ImGui has no user textures).
    std::array<vk::Rect2D, 2> camera_rects{};
    if (show_cameras) {
      ImGui::SetNextWindowPos(ImVec2(left_w + 20, fh - cameras_h - 10), ImGuiCond_Always);
      ImGui::SetNextWindowSize(ImVec2(fw - left_w - 30, cameras_h), ImGuiCond_Always);
      ImGui::Begin("Cameras", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoScrollbar);
      if (!shot_error.empty()) {
        ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", shot_error.c_str());
      } else {
        const std::tuple<int, bool, bool, double> wanted{current_frame, state.project && shown, state.strain,
                                                         state.strain ? loaded.max_strain : loaded.max_deflection};
        if (wanted != camera_content && count > 0) {
          // The GPU is done with the staging buffers: the previous frame's fence was waited on.
          if (gpu->device.waitForFences(*in_flight, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess) {
            throw std::runtime_error("waiting for a Vulkan fence failed");
          }
          try {
            const StereoPair pair = read_stereo_pair(*shot, current_frame);
            if (std::get<1>(wanted)) {
              fill_camera(*gpu, overlay_mesh(pair.left, scene.mesh, shot->calibration, 0), cameras[0]);
              fill_camera(*gpu, overlay_mesh(pair.right, scene.mesh, shot->calibration, 1), cameras[1]);
            } else {
              fill_camera(*gpu, pair.left, cameras[0]);
              fill_camera(*gpu, pair.right, cameras[1]);
            }
            status.clear();
          } catch (const std::exception& e) {
            cameras[0].valid = cameras[1].valid = false;
            status = e.what();
          }
          camera_content = wanted;
        }
        const ImVec2 avail = ImGui::GetContentRegionAvail();
        for (int c = 0; c < 2; ++c) {
          const CameraTexture& tex = cameras[c];
          const float aspect_img = tex.extent.height ? static_cast<float>(tex.extent.width) / static_cast<float>(tex.extent.height) : 1.1f;
          const float w = std::min(avail.x / 2 - 6, avail.y * aspect_img);
          const ImVec2 size(std::max(1.0f, w), std::max(1.0f, w / aspect_img));
          if (c == 1) ImGui::SameLine();
          ImGui::Dummy(size);
          const ImVec2 min = ImGui::GetItemRectMin();
          camera_rects[c] = vk::Rect2D({static_cast<std::int32_t>(min.x), static_cast<std::int32_t>(min.y)},
                                       {static_cast<std::uint32_t>(size.x), static_cast<std::uint32_t>(size.y)});
        }
      }
      ImGui::End();
    }
    ImGui::Render();

    // Draw.
    if (sc.extent.width == 0 || sc.extent.height == 0 || swapchain_stale) {
      int w = 0, h = 0;
      glfwGetFramebufferSize(window.window, &w, &h);
      if (w == 0 || h == 0) {
        glfwWaitEvents();  // minimised
        continue;
      }
      gpu->device.waitIdle();
      create_swapchain(*gpu, surface, window.window, &render_pass, depth_format, sc);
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
    mesh_drawer->upload(scene.mesh);
    ghost_drawer->upload(scene.ghost);
    cloud_drawer->upload(scene.points);
    curve_drawer->upload(scene.curve);
    const bool take_screenshot = options.screenshot && report.frames_drawn + 1 >= std::max(1, options.frames);
    if (take_screenshot && !sc.can_copy) {
      throw NoWindowError("the swapchain cannot be copied from (no TRANSFER_SRC usage), so no screenshot; use `stickbend render`.");
    }
    if (take_screenshot) {
      screenshot_buffer = HostBuffer(*gpu, vk::DeviceSize{sc.extent.width} * sc.extent.height * 4,
                                     vk::BufferUsageFlagBits::eTransferDst);
    }
    const vk::raii::CommandBuffer& cmd = command_buffers.front();
    cmd.reset();
    cmd.begin({vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
    const std::array clear = {
        vk::ClearValue(vk::ClearColorValue(std::array<float, 4>{kBackgroundBgr[2] / 255.0f, kBackgroundBgr[1] / 255.0f,
                                                                kBackgroundBgr[0] / 255.0f, 1.0f})),
        vk::ClearValue(vk::ClearDepthStencilValue(1.0f, 0))};
    const vk::Rect2D area({0, 0}, sc.extent);
    cmd.beginRenderPass(vk::RenderPassBeginInfo(*render_pass, *sc.framebuffers[image_index], area, clear),
                        vk::SubpassContents::eInline);
    const Camera camera = orbit_camera(state.target, state.distance, state.yaw_deg, state.pitch_deg);
    mesh_drawer->draw(cmd, camera, view_rect);
    ghost_drawer->draw(cmd, camera, view_rect);
    cloud_drawer->draw(cmd, camera, view_rect);
    curve_drawer->draw(cmd, camera, view_rect);
    ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), *cmd);
    cmd.endRenderPass();

    using S = vk::PipelineStageFlagBits;
    using A = vk::AccessFlagBits;
    const vk::Image target_image = sc.images[image_index];
    const bool blit_cameras = show_cameras && sc.can_copy && cameras[0].valid && cameras[1].valid;
    if (blit_cameras || take_screenshot) {
      image_barrier(cmd, target_image, vk::ImageLayout::ePresentSrcKHR, vk::ImageLayout::eTransferDstOptimal,
                    A::eColorAttachmentWrite, A::eTransferWrite | A::eTransferRead, S::eColorAttachmentOutput, S::eTransfer);
    }
    if (blit_cameras) {
      for (int c = 0; c < 2; ++c) {
        CameraTexture& tex = cameras[c];
        image_barrier(cmd, *tex.image.image, vk::ImageLayout::eUndefined, vk::ImageLayout::eTransferDstOptimal, {},
                      A::eTransferWrite, S::eTopOfPipe, S::eTransfer);
        const vk::BufferImageCopy region(0, 0, 0, {vk::ImageAspectFlagBits::eColor, 0, 0, 1}, {0, 0, 0},
                                         vk::Extent3D(tex.extent, 1));
        cmd.copyBufferToImage(*tex.staging.buffer, *tex.image.image, vk::ImageLayout::eTransferDstOptimal, region);
        image_barrier(cmd, *tex.image.image, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::eTransferSrcOptimal,
                      A::eTransferWrite, A::eTransferRead, S::eTransfer, S::eTransfer);
        // Clip the destination to the swapchain image.
        const vk::Rect2D r = camera_rects[c];
        const std::int32_t x0 = std::clamp(r.offset.x, 0, static_cast<std::int32_t>(sc.extent.width));
        const std::int32_t y0 = std::clamp(r.offset.y, 0, static_cast<std::int32_t>(sc.extent.height));
        const std::int32_t x1 = std::clamp(r.offset.x + static_cast<std::int32_t>(r.extent.width), 0,
                                           static_cast<std::int32_t>(sc.extent.width));
        const std::int32_t y1 = std::clamp(r.offset.y + static_cast<std::int32_t>(r.extent.height), 0,
                                           static_cast<std::int32_t>(sc.extent.height));
        if (x1 - x0 < 2 || y1 - y0 < 2) continue;
        const vk::ImageBlit blit(
            {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
            {vk::Offset3D(0, 0, 0), vk::Offset3D(static_cast<std::int32_t>(tex.extent.width),
                                                 static_cast<std::int32_t>(tex.extent.height), 1)},
            {vk::ImageAspectFlagBits::eColor, 0, 0, 1}, {vk::Offset3D(x0, y0, 0), vk::Offset3D(x1, y1, 1)});
        cmd.blitImage(*tex.image.image, vk::ImageLayout::eTransferSrcOptimal, target_image,
                      vk::ImageLayout::eTransferDstOptimal, blit, vk::Filter::eLinear);
      }
    }
    if (take_screenshot) {
      image_barrier(cmd, target_image, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::eTransferSrcOptimal,
                    A::eTransferWrite, A::eTransferRead, S::eTransfer, S::eTransfer);
      const vk::BufferImageCopy region(0, 0, 0, {vk::ImageAspectFlagBits::eColor, 0, 0, 1}, {0, 0, 0},
                                       vk::Extent3D(sc.extent, 1));
      cmd.copyImageToBuffer(target_image, vk::ImageLayout::eTransferSrcOptimal, *screenshot_buffer.buffer, region);
      const vk::BufferMemoryBarrier to_host(A::eTransferWrite, A::eHostRead, VK_QUEUE_FAMILY_IGNORED,
                                            VK_QUEUE_FAMILY_IGNORED, *screenshot_buffer.buffer, 0, VK_WHOLE_SIZE);
      cmd.pipelineBarrier(S::eTransfer, S::eHost, {}, {}, to_host, {});
      image_barrier(cmd, target_image, vk::ImageLayout::eTransferSrcOptimal, vk::ImageLayout::ePresentSrcKHR,
                    A::eTransferRead, {}, S::eTransfer, S::eBottomOfPipe);
    } else if (blit_cameras) {
      image_barrier(cmd, target_image, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::ePresentSrcKHR,
                    A::eTransferWrite, {}, S::eTransfer, S::eBottomOfPipe);
    }
    cmd.end();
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
      write_screenshot(*options.screenshot, screenshot_buffer, sc.extent, sc.format);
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
