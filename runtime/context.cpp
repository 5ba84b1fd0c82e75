#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <sstream>

#include "runtime/vulkan_impl.h"

namespace sb::gpu {
namespace {

constexpr const char* kInstallHint =
    "Install a Vulkan driver (Debian: `apt install libvulkan1 mesa-vulkan-drivers` gives lavapipe, a CPU "
    "implementation), or run with the CPU backend.";

std::string env_or_empty(const char* name) {
  const char* value = std::getenv(name);
  return value ? value : "";
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string version_string(std::uint32_t v) {
  return std::to_string(VK_API_VERSION_MAJOR(v)) + "." + std::to_string(VK_API_VERSION_MINOR(v)) + "." +
         std::to_string(VK_API_VERSION_PATCH(v));
}

// Lower is preferred.
int type_rank(const std::string& type) {
  const std::array<const char*, 4> order = {"discrete", "integrated", "virtual", "cpu"};
  return static_cast<int>(std::find(order.begin(), order.end(), type) - order.begin());
}

// The compute queue family, preferring one with timestamps.
std::optional<std::uint32_t> compute_queue_family(const vk::raii::PhysicalDevice& physical) {
  std::optional<std::uint32_t> found;
  const auto families = physical.getQueueFamilyProperties();
  for (std::uint32_t i = 0; i < families.size(); ++i) {
    if (!(families[i].queueFlags & vk::QueueFlagBits::eCompute)) continue;
    if (families[i].timestampValidBits > 0) return i;
    if (!found) found = i;
  }
  return found;
}

DeviceInfo describe(const vk::raii::PhysicalDevice& physical) {
  const vk::PhysicalDeviceProperties props = physical.getProperties();
  DeviceInfo info;
  info.name = props.deviceName.data();
  info.type = device_type_name(props.deviceType);
  info.api_version = version_string(props.apiVersion);
  const auto family = compute_queue_family(physical);
  info.usable = props.apiVersion >= VK_API_VERSION_1_1 && family.has_value();
  if (props.apiVersion >= VK_API_VERSION_1_1) {
    const auto chain = physical.getProperties2<vk::PhysicalDeviceProperties2, vk::PhysicalDeviceSubgroupProperties>();
    info.subgroup_size = chain.get<vk::PhysicalDeviceSubgroupProperties>().subgroupSize;
  }
  const vk::PhysicalDeviceLimits& limits = props.limits;
  std::copy_n(limits.maxComputeWorkGroupCount.begin(), 3, info.max_workgroup_count.begin());
  std::copy_n(limits.maxComputeWorkGroupSize.begin(), 3, info.max_workgroup_size.begin());
  info.max_workgroup_invocations = limits.maxComputeWorkGroupInvocations;
  info.max_shared_memory_bytes = limits.maxComputeSharedMemorySize;
  info.max_push_constant_bytes = limits.maxPushConstantsSize;
  info.max_storage_buffer_bytes = limits.maxStorageBufferRange;
  info.timestamps = family && physical.getQueueFamilyProperties()[*family].timestampValidBits > 0;
  info.timestamp_period_ns = limits.timestampPeriod;
  info.shader_float64 = physical.getFeatures().shaderFloat64 == VK_TRUE;
  return info;
}

std::unique_ptr<vk::raii::Context> load_vulkan() {
  try {
    return std::make_unique<vk::raii::Context>();
  } catch (const std::exception& e) {
    throw NoDeviceError(std::string("The Vulkan loader (libvulkan.so.1) could not be loaded: ") + e.what() + ". " +
                        kInstallHint);
  }
}

VKAPI_ATTR VkBool32 VKAPI_CALL on_validation_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                      VkDebugUtilsMessageTypeFlagsEXT /*types*/,
                                                      const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  static_cast<ValidationLog*>(user)->add(severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT,
                                         data->pMessage ? data->pMessage : "(no message)");
  return VK_FALSE;
}

vk::raii::Instance make_instance(const vk::raii::Context& loader, ValidationLog* validation) {
  const vk::ApplicationInfo app("stickbend", 1, "stickbend", 1, VK_API_VERSION_1_1);
  std::vector<const char*> layers;
  std::vector<const char*> extensions;
  const std::array enabled_features = {vk::ValidationFeatureEnableEXT::eSynchronizationValidation};
  // The chained messenger reports during vkCreateInstance and vkDestroyInstance too.
  vk::StructureChain<vk::InstanceCreateInfo, vk::DebugUtilsMessengerCreateInfoEXT, vk::ValidationFeaturesEXT> chain(
      vk::InstanceCreateInfo{}, validation_messenger_info(validation), vk::ValidationFeaturesEXT(enabled_features));
  if (validation) {
    const auto available = loader.enumerateInstanceLayerProperties();
    if (std::none_of(available.begin(), available.end(),
                     [](const vk::LayerProperties& l) { return std::string_view(l.layerName) == kValidationLayer; })) {
      throw std::runtime_error(std::string("Vulkan validation was requested but ") + kValidationLayer +
                               " is not installed (Debian: `apt install vulkan-validationlayers`, or run "
                               "scripts/install-deps.sh).");
    }
    layers.push_back(kValidationLayer);
    extensions = {VK_EXT_DEBUG_UTILS_EXTENSION_NAME, VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME};
  } else {
    chain.unlink<vk::DebugUtilsMessengerCreateInfoEXT>();
    chain.unlink<vk::ValidationFeaturesEXT>();
  }
  chain.get<vk::InstanceCreateInfo>().setPApplicationInfo(&app).setPEnabledLayerNames(layers).setPEnabledExtensionNames(
      extensions);
  try {
    return vk::raii::Instance(loader, chain.get<vk::InstanceCreateInfo>());
  } catch (const vk::IncompatibleDriverError&) {
    throw NoDeviceError(std::string("No Vulkan driver found (VK_ERROR_INCOMPATIBLE_DRIVER). ") + kInstallHint);
  } catch (const vk::SystemError& e) {
    // The loader answers a malformed driver manifest (ICD JSON) with VK_ERROR_OUT_OF_HOST_MEMORY.
    std::string manifests;
    for (const char* name : {"VK_ICD_FILENAMES", "VK_DRIVER_FILES", "VK_ADD_DRIVER_FILES"})
      if (const std::string v = env_or_empty(name); !v.empty()) manifests += std::string(" ") + name + "=" + v;
    throw NoDeviceError(std::string("The Vulkan loader could not create an instance (") + e.what() +
                        "), which a malformed driver manifest causes: check the ICD JSON files" +
                        (manifests.empty() ? std::string(" in /usr/share/vulkan/icd.d and /etc/vulkan/icd.d")
                                           : " named by" + manifests) +
                        ". " + kInstallHint);
  }
}

std::string describe_all(const std::vector<DeviceInfo>& devices) {
  if (devices.empty()) return "none";
  std::ostringstream out;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    out << (i ? ", " : "") << "'" << devices[i].name << "' (" << devices[i].type << ", Vulkan " << devices[i].api_version
        << (devices[i].usable ? "" : ", unusable: needs Vulkan 1.1 and a compute queue") << ")";
  }
  return out.str();
}

}  // namespace

std::string device_type_name(vk::PhysicalDeviceType type) {
  switch (type) {
    case vk::PhysicalDeviceType::eDiscreteGpu: return "discrete";
    case vk::PhysicalDeviceType::eIntegratedGpu: return "integrated";
    case vk::PhysicalDeviceType::eVirtualGpu: return "virtual";
    case vk::PhysicalDeviceType::eCpu: return "cpu";
    default: return "other";
  }
}

vk::DebugUtilsMessengerCreateInfoEXT validation_messenger_info(ValidationLog* log) {
  using S = vk::DebugUtilsMessageSeverityFlagBitsEXT;
  using T = vk::DebugUtilsMessageTypeFlagBitsEXT;
  return {{}, S::eWarning | S::eError, T::eGeneral | T::eValidation | T::ePerformance, &on_validation_message, log};
}

std::size_t select_device(const std::vector<DeviceInfo>& devices, const std::string& filter) {
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    if (!devices[i].usable) continue;
    if (!filter.empty() && lower(devices[i].name).find(lower(filter)) == std::string::npos) continue;
    if (!best || type_rank(devices[i].type) < type_rank(devices[*best].type)) best = i;
  }
  if (best) return *best;
  if (!filter.empty()) {
    throw NoDeviceError("No Vulkan device name contains '" + filter + "' (from --device or STICKBEND_DEVICE). Devices seen: " +
                        describe_all(devices) + ".");
  }
  throw NoDeviceError("No usable Vulkan device. Devices seen: " + describe_all(devices) + ". " + kInstallHint);
}

std::string effective_name_filter(const std::string& name_filter) {
  return name_filter.empty() ? env_or_empty("STICKBEND_DEVICE") : name_filter;
}

void ValidationLog::add(bool is_error, std::string message) {
  std::lock_guard lock(mutex_);
  errors_ += is_error ? 1 : 0;
  messages_.push_back((is_error ? "error: " : "warning: ") + std::move(message));
}

std::size_t ValidationLog::error_count() const {
  std::lock_guard lock(mutex_);
  return errors_;
}

std::vector<std::string> ValidationLog::messages() const {
  std::lock_guard lock(mutex_);
  return messages_;
}

std::vector<DeviceInfo> list_devices(std::string* why) {
  try {
    const auto loader = load_vulkan();
    const vk::raii::Instance instance = make_instance(*loader, nullptr);
    std::vector<DeviceInfo> out;
    for (const auto& physical : vk::raii::PhysicalDevices(instance)) out.push_back(describe(physical));
    return out;
  } catch (const NoDeviceError& e) {
    if (why) *why = e.what();
    return {};
  }
}

std::optional<std::uint32_t> Context::Impl::find_memory_type(
    std::uint32_t type_bits, std::initializer_list<vk::MemoryPropertyFlags> candidates) const {
  for (const vk::MemoryPropertyFlags wanted : candidates) {
    for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
      if ((type_bits & (1u << i)) && (memory.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
    }
  }
  return std::nullopt;
}

void submit_and_wait(const vk::raii::Device& device, const vk::raii::CommandPool& pool, const vk::raii::Queue& queue,
                     const std::function<void(const vk::raii::CommandBuffer&)>& record) {
  vk::raii::CommandBuffers buffers(device, {*pool, vk::CommandBufferLevel::ePrimary, 1});
  const vk::raii::CommandBuffer& cmd = buffers.front();
  cmd.begin({vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
  record(cmd);
  cmd.end();
  const vk::raii::Fence fence(device, vk::FenceCreateInfo{});
  const vk::CommandBuffer handle = *cmd;
  queue.submit(vk::SubmitInfo({}, {}, handle), *fence);
  if (device.waitForFences(*fence, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess) {
    throw std::runtime_error("waiting for a Vulkan fence failed");
  }
}

void Context::Impl::submit_and_wait(const std::function<void(const vk::raii::CommandBuffer&)>& record) {
  command_buffer.reset();
  command_buffer.begin({vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
  record(command_buffer);
  command_buffer.end();
  device.resetFences(*fence);
  const vk::CommandBuffer handle = *command_buffer;
  queue.submit(vk::SubmitInfo({}, {}, handle), *fence);
  ++counters.submissions;
  const auto start = std::chrono::steady_clock::now();
  const vk::Result waited = device.waitForFences(*fence, VK_TRUE, UINT64_MAX);
  ++counters.waits;
  counters.wait_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (waited != vk::Result::eSuccess) throw std::runtime_error("waiting for a Vulkan fence failed");
}

vk::DescriptorSet Context::Impl::descriptor_set(const ComputePipeline::Impl& pipeline,
                                                const std::vector<std::uint64_t>& ids,
                                                const std::vector<vk::Buffer>& buffers) {
  DescriptorKey key{&pipeline, ids};
  if (const auto found = descriptor_sets.find(key); found != descriptor_sets.end()) return *found->second;
  // Sets whose buffers are gone are never looked up again; past this many, start afresh (safe:
  // nothing is in flight between submissions).
  constexpr std::size_t kMaxSets = 4096;
  constexpr std::uint32_t kSetsPerPool = 64, kBuffersPerPool = 1024;
  const auto needed = static_cast<std::uint32_t>(buffers.size());
  if (needed > kBuffersPerPool) throw std::invalid_argument("a pipeline with more than 1024 storage buffers");
  if (descriptor_sets.size() >= kMaxSets) {
    descriptor_sets.clear();
    descriptor_pools.clear();
  }
  if (descriptor_pools.empty() || sets_in_last_pool == kSetsPerPool || buffers_in_last_pool + needed > kBuffersPerPool) {
    const vk::DescriptorPoolSize size(vk::DescriptorType::eStorageBuffer, kBuffersPerPool);
    descriptor_pools.emplace_back(device, vk::DescriptorPoolCreateInfo(
                                              vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, kSetsPerPool, size));
    sets_in_last_pool = 0;
    buffers_in_last_pool = 0;
  }
  vk::raii::DescriptorSets sets(device, vk::DescriptorSetAllocateInfo(*descriptor_pools.back(), *pipeline.set_layout));
  ++sets_in_last_pool;
  buffers_in_last_pool += needed;
  std::vector<vk::DescriptorBufferInfo> infos;
  for (const vk::Buffer b : buffers) infos.emplace_back(b, 0, VK_WHOLE_SIZE);
  if (!infos.empty()) {
    const vk::WriteDescriptorSet write(*sets.front(), 0, 0, vk::DescriptorType::eStorageBuffer, {}, infos);
    device.updateDescriptorSets(write, {});
  }
  return *descriptor_sets.emplace(std::move(key), std::move(sets.front())).first->second;
}

vk::QueryPool Context::Impl::timestamp_pool(std::uint32_t count) {
  if (count > timestamp_capacity) {
    timestamps = vk::raii::QueryPool(device, {{}, vk::QueryType::eTimestamp, count});
    timestamp_capacity = count;
  }
  return *timestamps;
}

GpuCounters operator-(const GpuCounters& a, const GpuCounters& b) {
  return {a.submissions - b.submissions, a.waits - b.waits, a.dispatches - b.dispatches, a.bytes_up - b.bytes_up,
          a.bytes_down - b.bytes_down,  a.wait_ms - b.wait_ms, a.gpu_ms - b.gpu_ms,
          a.memory_allocations - b.memory_allocations};
}

Context::Context(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Context::~Context() = default;

std::unique_ptr<Context> Context::create(const DeviceOptions& requested) {
  DeviceOptions options = requested;
  options.name_filter = effective_name_filter(options.name_filter);
  options.validation = options.validation || env_or_empty("STICKBEND_VALIDATION") == "1";

  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->loader = load_vulkan();
  impl->instance = make_instance(*impl->loader, options.validation ? impl->log.get() : nullptr);
  if (options.validation)
    impl->messenger = impl->instance.createDebugUtilsMessengerEXT(validation_messenger_info(impl->log.get()));

  vk::raii::PhysicalDevices physicals(impl->instance);
  std::vector<DeviceInfo> infos;
  for (const auto& physical : physicals) infos.push_back(describe(physical));
  const std::size_t chosen = select_device(infos, options.name_filter);
  impl->info = infos[chosen];
  impl->physical = std::move(physicals[chosen]);
  impl->memory = impl->physical.getMemoryProperties();
  impl->non_coherent_atom = impl->physical.getProperties().limits.nonCoherentAtomSize;
  impl->queue_family = *compute_queue_family(impl->physical);
  impl->timestamp_valid_bits = impl->physical.getQueueFamilyProperties()[impl->queue_family].timestampValidBits;

  const float priority = 1.0f;
  const vk::DeviceQueueCreateInfo queue_info({}, impl->queue_family, 1, &priority);
  vk::PhysicalDeviceFeatures features;
  features.shaderFloat64 = impl->info.shader_float64 ? VK_TRUE : VK_FALSE;
  impl->device = vk::raii::Device(impl->physical, vk::DeviceCreateInfo({}, queue_info, {}, {}, &features));
  impl->queue = impl->device.getQueue(impl->queue_family, 0);
  impl->arena = std::make_unique<MemoryArena>(impl->device, impl->memory, &impl->counters.memory_allocations);
  impl->command_pool = vk::raii::CommandPool(
      impl->device, {vk::CommandPoolCreateFlagBits::eResetCommandBuffer, impl->queue_family});
  impl->command_buffer =
      std::move(vk::raii::CommandBuffers(impl->device, {*impl->command_pool, vk::CommandBufferLevel::ePrimary, 1}).front());
  impl->fence = vk::raii::Fence(impl->device, vk::FenceCreateInfo{});
  return std::unique_ptr<Context>(new Context(std::move(impl)));
}

const DeviceInfo& Context::device() const { return impl_->info; }
const DeviceOptions& Context::options() const { return impl_->options; }
std::size_t Context::validation_error_count() const { return impl_->log->error_count(); }
std::vector<std::string> Context::validation_messages() const { return impl_->log->messages(); }
std::shared_ptr<const ValidationLog> Context::validation_log() const { return impl_->log; }
GpuCounters Context::counters() const { return impl_->counters; }

}  // namespace sb::gpu
