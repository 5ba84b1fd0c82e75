#include "viewer/vulkan_device.h"

#include "runtime/vulkan_impl.h"

#include <cstdlib>
#include <cstring>

#include "embedded_shaders.h"
#include "viewer/offscreen.h"
#include "viewer/shaders/mesh_interface.h"

namespace sb::viewer {
namespace {

std::optional<std::uint32_t> graphics_family(const vk::raii::PhysicalDevice& physical, const DeviceSetup& setup) {
  const auto families = physical.getQueueFamilyProperties();
  for (std::uint32_t i = 0; i < families.size(); ++i) {
    if (!(families[i].queueFlags & vk::QueueFlagBits::eGraphics)) continue;
    if (setup.can_present && !setup.can_present(physical, i)) continue;
    return i;
  }
  return std::nullopt;
}

vk::raii::ShaderModule shader_module(const vk::raii::Device& device, std::span<const std::uint32_t> code) {
  return vk::raii::ShaderModule(device, vk::ShaderModuleCreateInfo({}, code.size_bytes(), code.data()));
}

}  // namespace

std::unique_ptr<GraphicsDevice> GraphicsDevice::create(const DeviceSetup& setup) {
  auto gpu = create_instance(setup);
  gpu->open_device(setup);
  return gpu;
}

std::unique_ptr<GraphicsDevice> GraphicsDevice::create_instance(const DeviceSetup& setup) {
  auto gpu = std::make_unique<GraphicsDevice>();
  try {
    gpu->loader = std::make_unique<vk::raii::Context>();
  } catch (const std::exception& e) {
    throw gpu::NoDeviceError(std::string("The Vulkan loader (libvulkan.so.1) could not be loaded: ") + e.what() +
                             ". Install a Vulkan driver (Debian: `apt install libvulkan1 mesa-vulkan-drivers`).");
  }
  const char* env = std::getenv("STICKBEND_VALIDATION");
  const bool validation = setup.validation || (env && std::string(env) == "1");

  std::vector<const char*> layers;
  std::vector<const char*> extensions;
  for (const std::string& e : setup.instance_extensions) extensions.push_back(e.c_str());
  if (validation) {
    const auto available = gpu->loader->enumerateInstanceLayerProperties();
    const bool found = std::any_of(available.begin(), available.end(), [](const vk::LayerProperties& l) {
      return std::strcmp(l.layerName, gpu::kValidationLayer) == 0;
    });
    if (!found) {
      throw std::runtime_error(std::string("Vulkan validation was requested but ") + gpu::kValidationLayer +
                               " is not installed (Debian: `apt install vulkan-validationlayers`).");
    }
    layers.push_back(gpu::kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
  }
  const vk::ApplicationInfo app("stickbend viewer", 1, "stickbend", 1, VK_API_VERSION_1_1);
  // As runtime/: synchronization validation too, since the window's barriers are hand-written.
  const std::array enabled_features = {vk::ValidationFeatureEnableEXT::eSynchronizationValidation};
  vk::StructureChain<vk::InstanceCreateInfo, vk::DebugUtilsMessengerCreateInfoEXT, vk::ValidationFeaturesEXT> chain(
      vk::InstanceCreateInfo({}, &app, layers, extensions), gpu::validation_messenger_info(gpu->log.get()),
      vk::ValidationFeaturesEXT(enabled_features));
  if (!validation) {
    chain.unlink<vk::DebugUtilsMessengerCreateInfoEXT>();
    chain.unlink<vk::ValidationFeaturesEXT>();
  }
  try {
    gpu->instance = vk::raii::Instance(*gpu->loader, chain.get<vk::InstanceCreateInfo>());
  } catch (const vk::IncompatibleDriverError&) {
    throw gpu::NoDeviceError("No Vulkan driver found (VK_ERROR_INCOMPATIBLE_DRIVER). Install one (Debian: "
                             "`apt install mesa-vulkan-drivers` gives lavapipe).");
  } catch (const vk::ExtensionNotPresentError&) {
    throw gpu::NoDeviceError("The Vulkan driver lacks the window-system extensions (surface support) a window needs. "
                             "Use `stickbend render` to draw off-screen instead.");
  }
  if (validation)
    gpu->messenger = gpu->instance.createDebugUtilsMessengerEXT(gpu::validation_messenger_info(gpu->log.get()));
  return gpu;
}

void GraphicsDevice::open_device(const DeviceSetup& setup) {
  vk::raii::PhysicalDevices physicals(instance);
  std::vector<gpu::DeviceInfo> infos;
  std::vector<std::optional<std::uint32_t>> families;
  for (const auto& candidate : physicals) {
    const vk::PhysicalDeviceProperties props = candidate.getProperties();
    gpu::DeviceInfo info;
    info.name = props.deviceName.data();
    info.type = gpu::device_type_name(props.deviceType);
    families.push_back(graphics_family(candidate, setup));
    info.usable = props.apiVersion >= VK_API_VERSION_1_1 && families.back().has_value();
    infos.push_back(info);
  }
  std::size_t chosen = 0;
  try {
    chosen = gpu::select_device(infos, gpu::effective_name_filter(setup.name_filter));
  } catch (const gpu::NoDeviceError& e) {
    throw gpu::NoDeviceError(std::string(e.what()) + (setup.can_present
                                                          ? " The viewer needs a graphics queue that can present to the "
                                                            "window; without one, use `stickbend render`."
                                                          : " The renderer needs a graphics queue."));
  }
  device_name = infos[chosen].name;
  physical = std::move(physicals[chosen]);
  queue_family = *families[chosen];

  const float priority = 1.0f;
  const vk::DeviceQueueCreateInfo queue_info({}, queue_family, 1, &priority);
  std::vector<const char*> device_extensions;
  if (setup.swapchain) device_extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  vk::PhysicalDeviceFeatures features{};
  large_points = physical.getFeatures().largePoints == VK_TRUE;
  features.largePoints = large_points ? VK_TRUE : VK_FALSE;
  device = vk::raii::Device(physical, vk::DeviceCreateInfo({}, queue_info, {}, device_extensions, &features));
  queue = device.getQueue(queue_family, 0);
  command_pool = vk::raii::CommandPool(
      device, {vk::CommandPoolCreateFlagBits::eResetCommandBuffer, queue_family});
}

std::uint32_t GraphicsDevice::memory_type(std::uint32_t type_bits, vk::MemoryPropertyFlags wanted) const {
  const vk::PhysicalDeviceMemoryProperties memory = physical.getMemoryProperties();
  for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    if ((type_bits & (1u << i)) && (memory.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
  }
  throw std::runtime_error("the Vulkan device '" + device_name + "' has no memory type with the properties " +
                           vk::to_string(wanted) + " that the viewer needs");
}

void GraphicsDevice::submit_and_wait(const std::function<void(const vk::raii::CommandBuffer&)>& record) const {
  gpu::submit_and_wait(device, command_pool, queue, record);
}

vk::Format GraphicsDevice::depth_format() const {
  for (const vk::Format f : {vk::Format::eD32Sfloat, vk::Format::eD24UnormS8Uint, vk::Format::eD16Unorm}) {
    if (physical.getFormatProperties(f).optimalTilingFeatures & vk::FormatFeatureFlagBits::eDepthStencilAttachment) {
      return f;
    }
  }
  throw std::runtime_error("the Vulkan device '" + device_name + "' supports no depth attachment format");
}

HostBuffer::HostBuffer(const GraphicsDevice& gpu, vk::DeviceSize bytes, vk::BufferUsageFlags usage) : size(bytes) {
  buffer = vk::raii::Buffer(gpu.device, vk::BufferCreateInfo({}, bytes, usage));
  const vk::MemoryRequirements req = buffer.getMemoryRequirements();
  memory = vk::raii::DeviceMemory(
      gpu.device,
      vk::MemoryAllocateInfo(req.size, gpu.memory_type(req.memoryTypeBits, vk::MemoryPropertyFlagBits::eHostVisible |
                                                                               vk::MemoryPropertyFlagBits::eHostCoherent)));
  buffer.bindMemory(*memory, 0);
  mapped = memory.mapMemory(0, VK_WHOLE_SIZE);
}

Image::Image(const GraphicsDevice& gpu, vk::Extent2D extent, vk::Format format, vk::ImageUsageFlags usage,
             vk::ImageAspectFlags aspect) {
  image = vk::raii::Image(gpu.device, vk::ImageCreateInfo({}, vk::ImageType::e2D, format, vk::Extent3D(extent, 1), 1, 1,
                                                          vk::SampleCountFlagBits::e1, vk::ImageTiling::eOptimal, usage));
  const vk::MemoryRequirements req = image.getMemoryRequirements();
  memory = vk::raii::DeviceMemory(
      gpu.device, vk::MemoryAllocateInfo(req.size, gpu.memory_type(req.memoryTypeBits, vk::MemoryPropertyFlagBits::eDeviceLocal)));
  image.bindMemory(*memory, 0);
  // Images that are only copied to and from (camera images for a blit) have no view.
  const vk::ImageUsageFlags viewable = vk::ImageUsageFlagBits::eColorAttachment |
                                       vk::ImageUsageFlagBits::eDepthStencilAttachment | vk::ImageUsageFlagBits::eSampled;
  if (!(usage & viewable)) return;
  view = vk::raii::ImageView(gpu.device, vk::ImageViewCreateInfo({}, *image, vk::ImageViewType::e2D, format, {},
                                                                 vk::ImageSubresourceRange(aspect, 0, 1, 0, 1)));
}

vk::raii::RenderPass make_render_pass(const GraphicsDevice& gpu, vk::Format colour, vk::Format depth,
                                      vk::ImageLayout colour_final_layout) {
  const std::array attachments = {
      vk::AttachmentDescription({}, colour, vk::SampleCountFlagBits::e1, vk::AttachmentLoadOp::eClear,
                                vk::AttachmentStoreOp::eStore, vk::AttachmentLoadOp::eDontCare,
                                vk::AttachmentStoreOp::eDontCare, vk::ImageLayout::eUndefined, colour_final_layout),
      vk::AttachmentDescription({}, depth, vk::SampleCountFlagBits::e1, vk::AttachmentLoadOp::eClear,
                                vk::AttachmentStoreOp::eDontCare, vk::AttachmentLoadOp::eDontCare,
                                vk::AttachmentStoreOp::eDontCare, vk::ImageLayout::eUndefined,
                                vk::ImageLayout::eDepthStencilAttachmentOptimal)};
  const vk::AttachmentReference colour_ref(0, vk::ImageLayout::eColorAttachmentOptimal);
  const vk::AttachmentReference depth_ref(1, vk::ImageLayout::eDepthStencilAttachmentOptimal);
  const vk::SubpassDescription subpass({}, vk::PipelineBindPoint::eGraphics, {}, colour_ref, {}, &depth_ref);
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  // In: earlier frames' use of the attachments (and a swapchain image's acquire) before this
  // pass writes them. Out: the pass's colour writes before a copy reads the image.
  const std::array dependencies = {
      vk::SubpassDependency(VK_SUBPASS_EXTERNAL, 0,
                            S::eColorAttachmentOutput | S::eEarlyFragmentTests | S::eLateFragmentTests,
                            S::eColorAttachmentOutput | S::eEarlyFragmentTests | S::eLateFragmentTests, {},
                            A::eColorAttachmentWrite | A::eDepthStencilAttachmentWrite),
      vk::SubpassDependency(0, VK_SUBPASS_EXTERNAL, S::eColorAttachmentOutput, S::eTransfer, A::eColorAttachmentWrite,
                            A::eTransferRead)};
  return vk::raii::RenderPass(gpu.device, vk::RenderPassCreateInfo({}, attachments, subpass, dependencies));
}

MeshDrawer::MeshDrawer(const GraphicsDevice& gpu, const vk::raii::RenderPass& render_pass,
                       vk::PrimitiveTopology topology, bool depth_test)
    : gpu_(&gpu), point_size_(gpu.large_points ? 3.0f : 1.0f) {
  const vk::PushConstantRange range(vk::ShaderStageFlagBits::eVertex | vk::ShaderStageFlagBits::eFragment, 0,
                                    sizeof(MeshPushConstants));
  layout_ = vk::raii::PipelineLayout(gpu.device, vk::PipelineLayoutCreateInfo({}, {}, range));
  const vk::raii::ShaderModule vert = shader_module(gpu.device, shaders::mesh_vert());
  const vk::raii::ShaderModule frag = shader_module(gpu.device, shaders::mesh_frag());
  const std::array stages = {
      vk::PipelineShaderStageCreateInfo({}, vk::ShaderStageFlagBits::eVertex, *vert, "main"),
      vk::PipelineShaderStageCreateInfo({}, vk::ShaderStageFlagBits::eFragment, *frag, "main")};
  const vk::VertexInputBindingDescription binding(0, sizeof(DrawVertex), vk::VertexInputRate::eVertex);
  const std::array attributes = {
      vk::VertexInputAttributeDescription(0, 0, vk::Format::eR32G32B32Sfloat, offsetof(DrawVertex, position)),
      vk::VertexInputAttributeDescription(1, 0, vk::Format::eR32G32B32Sfloat, offsetof(DrawVertex, normal)),
      vk::VertexInputAttributeDescription(2, 0, vk::Format::eR32G32B32Sfloat, offsetof(DrawVertex, colour))};
  const vk::PipelineVertexInputStateCreateInfo vertex_input({}, binding, attributes);
  const vk::PipelineInputAssemblyStateCreateInfo assembly({}, topology);
  const vk::PipelineViewportStateCreateInfo viewport({}, 1, nullptr, 1, nullptr);
  // No culling: result meshes may come with either winding; the fragment shader lights both sides.
  const vk::PipelineRasterizationStateCreateInfo raster({}, false, false, vk::PolygonMode::eFill,
                                                        vk::CullModeFlagBits::eNone, vk::FrontFace::eCounterClockwise,
                                                        false, 0, 0, 0, 1.0f);
  const vk::PipelineMultisampleStateCreateInfo multisample({}, vk::SampleCountFlagBits::e1);
  // Less-or-equal, so that a ghost edge lying on the surface (no bend there) still shows.
  const vk::PipelineDepthStencilStateCreateInfo depth({}, depth_test, depth_test, vk::CompareOp::eLessOrEqual);
  const vk::PipelineColorBlendAttachmentState blend_attachment(
      false, {}, {}, {}, {}, {}, {},
      vk::ColorComponentFlagBits::eR | vk::ColorComponentFlagBits::eG | vk::ColorComponentFlagBits::eB |
          vk::ColorComponentFlagBits::eA);
  const vk::PipelineColorBlendStateCreateInfo blend({}, false, vk::LogicOp::eCopy, blend_attachment);
  const std::array dynamic_states = {vk::DynamicState::eViewport, vk::DynamicState::eScissor};
  const vk::PipelineDynamicStateCreateInfo dynamic({}, dynamic_states);
  const vk::GraphicsPipelineCreateInfo info({}, stages, &vertex_input, &assembly, nullptr, &viewport, &raster,
                                            &multisample, &depth, &blend, &dynamic, *layout_, *render_pass, 0);
  pipeline_ = vk::raii::Pipeline(gpu.device, nullptr, info);
}

void MeshDrawer::upload(const DrawMesh& mesh) {
  const vk::DeviceSize vertex_bytes = mesh.vertices.size() * sizeof(DrawVertex);
  const vk::DeviceSize index_bytes = mesh.indices.size() * sizeof(std::uint32_t);
  if (vertex_bytes == 0 || index_bytes == 0) {
    index_count_ = 0;
    return;
  }
  if (vertices_.size < vertex_bytes) vertices_ = HostBuffer(*gpu_, vertex_bytes, vk::BufferUsageFlagBits::eVertexBuffer);
  if (indices_.size < index_bytes) indices_ = HostBuffer(*gpu_, index_bytes, vk::BufferUsageFlagBits::eIndexBuffer);
  std::memcpy(vertices_.mapped, mesh.vertices.data(), vertex_bytes);
  std::memcpy(indices_.mapped, mesh.indices.data(), index_bytes);
  index_count_ = static_cast<std::uint32_t>(mesh.indices.size());
}

void MeshDrawer::draw(const vk::raii::CommandBuffer& cmd, const Camera& camera, vk::Rect2D area) const {
  if (index_count_ == 0 || area.extent.width == 0 || area.extent.height == 0) return;
  const double aspect = static_cast<double>(area.extent.width) / area.extent.height;
  MeshPushConstants pc{};
  const Eigen::Matrix4f vp = view_projection(camera, aspect).cast<float>();
  std::memcpy(pc.view_projection, vp.data(), sizeof(pc.view_projection));  // Eigen is column-major too
  const Eigen::Vector3f towards_camera = (camera.eye - camera.target).normalized().cast<float>();
  for (int i = 0; i < 3; ++i) pc.light_direction[i] = towards_camera[i];
  pc.light_direction[3] = point_size_;
  cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, *pipeline_);
  cmd.setViewport(0, vk::Viewport(static_cast<float>(area.offset.x), static_cast<float>(area.offset.y),
                                  static_cast<float>(area.extent.width), static_cast<float>(area.extent.height), 0, 1));
  cmd.setScissor(0, area);
  cmd.pushConstants<MeshPushConstants>(*layout_, vk::ShaderStageFlagBits::eVertex | vk::ShaderStageFlagBits::eFragment,
                                       0, pc);
  cmd.bindVertexBuffers(0, *vertices_.buffer, {0});
  cmd.bindIndexBuffer(*indices_.buffer, 0, vk::IndexType::eUint32);
  cmd.drawIndexed(index_count_, 1, 0, 0, 0);
}

SceneDrawers::SceneDrawers(const GraphicsDevice& gpu, const vk::raii::RenderPass& render_pass)
    : mesh_(gpu, render_pass),
      ghost_(gpu, render_pass, vk::PrimitiveTopology::eLineList),
      cloud_(gpu, render_pass, vk::PrimitiveTopology::ePointList),
      curve_(gpu, render_pass, vk::PrimitiveTopology::eLineList, /*depth_test=*/false) {}

void SceneDrawers::upload(const DrawScene& scene) {
  mesh_.upload(scene.mesh);
  ghost_.upload(scene.ghost);
  cloud_.upload(scene.points);
  curve_.upload(scene.curve);
}

void SceneDrawers::draw(const vk::raii::CommandBuffer& cmd, const Camera& camera, vk::Rect2D area) const {
  mesh_.draw(cmd, camera, area);
  ghost_.draw(cmd, camera, area);
  cloud_.draw(cmd, camera, area);
  curve_.draw(cmd, camera, area);
}

std::array<vk::ClearValue, 2> scene_clear_values() {
  return {vk::ClearValue(vk::ClearColorValue(std::array<float, 4>{kBackgroundBgr[2] / 255.0f, kBackgroundBgr[1] / 255.0f,
                                                                  kBackgroundBgr[0] / 255.0f, 1.0f})),
          vk::ClearValue(vk::ClearDepthStencilValue(1.0f, 0))};
}

}  // namespace sb::viewer
