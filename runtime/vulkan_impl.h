// Private to runtime/*.cpp: the Vulkan objects behind the pimpl handles of the public headers.
#pragma once

#include <vulkan/vulkan_raii.hpp>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "runtime/buffer.h"
#include "runtime/context.h"
#include "runtime/memory_arena.h"
#include "runtime/pipeline.h"

namespace sb::gpu {

// "discrete", "integrated", "virtual", "cpu" or "other" (DeviceInfo::type). Shared by the
// compute context and the viewer's graphics device.
std::string device_type_name(vk::PhysicalDeviceType type);

// The Khronos validation layer, and the messenger that reports its warnings and errors into
// `log` (errors counted), chained into the instance and made after it. Shared by the compute
// context and the viewer's graphics device.
inline constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";
vk::DebugUtilsMessengerCreateInfoEXT validation_messenger_info(ValidationLog* log);

// Records one command buffer from `pool` with `record`, submits it to `queue` and waits on a
// fence. Shared by the compute context and the viewer's graphics device.
void submit_and_wait(const vk::raii::Device& device, const vk::raii::CommandPool& pool, const vk::raii::Queue& queue,
                     const std::function<void(const vk::raii::CommandBuffer&)>& record);

// Members in construction order; destruction runs in reverse, device before instance.
struct Context::Impl {
  DeviceOptions options;
  DeviceInfo info;
  std::shared_ptr<ValidationLog> log = std::make_shared<ValidationLog>();
  std::unique_ptr<vk::raii::Context> loader;  // the dynamically loaded libvulkan
  vk::raii::Instance instance = nullptr;
  vk::raii::DebugUtilsMessengerEXT messenger = nullptr;
  vk::raii::PhysicalDevice physical = nullptr;
  vk::PhysicalDeviceMemoryProperties memory;
  vk::DeviceSize non_coherent_atom = 1;
  std::uint32_t queue_family = 0;
  std::uint32_t timestamp_valid_bits = 0;
  vk::raii::Device device = nullptr;
  // Every buffer's memory; after the device, so that it goes first.
  std::unique_ptr<MemoryArena> arena;
  vk::raii::Queue queue = nullptr;
  vk::raii::CommandPool command_pool = nullptr;
  // Made once and reused by every submission: one is in flight at a time.
  vk::raii::CommandBuffer command_buffer = nullptr;
  vk::raii::Fence fence = nullptr;
  vk::raii::QueryPool timestamps = nullptr;
  std::uint32_t timestamp_capacity = 0;
  // A descriptor set per pipeline and list of buffers, written once (buffer ids never repeat,
  // so a set is never rebound to a buffer that was freed and its handle reused).
  using DescriptorKey = std::pair<const void*, std::vector<std::uint64_t>>;
  std::vector<vk::raii::DescriptorPool> descriptor_pools;
  std::uint32_t sets_in_last_pool = 0, buffers_in_last_pool = 0;
  std::map<DescriptorKey, vk::raii::DescriptorSet> descriptor_sets;
  std::uint64_t next_buffer_id = 1;
  mutable GpuCounters counters;

  // The first memory type allowed by `type_bits` that has all flags of a candidate, trying the
  // candidates in order.
  std::optional<std::uint32_t> find_memory_type(std::uint32_t type_bits,
                                                std::initializer_list<vk::MemoryPropertyFlags> candidates) const;
  // Records the command buffer with `record`, submits it and waits on the fence; counted.
  void submit_and_wait(const std::function<void(const vk::raii::CommandBuffer&)>& record);
  // The set for `pipeline` with `buffers` at bindings 0, 1, ...: allocated and written once.
  vk::DescriptorSet descriptor_set(const ComputePipeline::Impl& pipeline, const std::vector<std::uint64_t>& ids,
                                   const std::vector<vk::Buffer>& buffers);
  // A timestamp pool of at least `count` queries.
  vk::QueryPool timestamp_pool(std::uint32_t count);
};

// A VkBuffer on a range of the arena's memory, mapped when host-visible. The range first, so
// the buffer goes first.
struct Allocation {
  MemoryArena::Range memory;
  vk::raii::Buffer buffer = nullptr;
  vk::MemoryPropertyFlags properties;
  bool coherent = false;
  std::byte* mapped() const { return memory.mapped(); }
};

struct Buffer::Impl {
  Context::Impl* context = nullptr;
  std::uint64_t id = 0;  // unique within its Context
  std::size_t size_bytes = 0;
  Allocation device;
  std::optional<Allocation> staging;  // set when transfers go through a copy

  // Host -> device: into mapped memory now, or into staging now with the copy recorded on `cmd`.
  void write_host_side(std::span<const std::byte> data, std::size_t offset) const;
  void record_upload(const vk::raii::CommandBuffer& cmd, std::size_t offset, std::size_t size) const;
  // Device -> host: the copy into staging recorded on `cmd`; read_host_side after the wait.
  void record_download(const vk::raii::CommandBuffer& cmd, std::size_t offset, std::size_t size) const;
  void read_host_side(std::span<std::byte> out, std::size_t offset) const;
};

struct ComputePipeline::Impl {
  std::uint32_t workgroup_size = 0;
  std::uint32_t buffer_count = 0;
  std::uint32_t push_constant_bytes = 0;
  vk::raii::DescriptorSetLayout set_layout = nullptr;
  vk::raii::PipelineLayout layout = nullptr;
  vk::raii::Pipeline pipeline = nullptr;
};

}  // namespace sb::gpu
