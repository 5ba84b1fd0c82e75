// Private to runtime/*.cpp: the Vulkan objects behind the pimpl handles of the public headers.
#pragma once

#include <vulkan/vulkan_raii.hpp>

#include <functional>
#include <optional>
#include <string>

#include "runtime/buffer.h"
#include "runtime/context.h"
#include "runtime/pipeline.h"

namespace sb::gpu {

// "discrete", "integrated", "virtual", "cpu" or "other" (DeviceInfo::type). Shared by the
// compute context and the viewer's graphics device.
std::string device_type_name(vk::PhysicalDeviceType type);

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
  vk::raii::Queue queue = nullptr;
  vk::raii::CommandPool command_pool = nullptr;

  // The first memory type allowed by `type_bits` that has all flags of a candidate, trying the
  // candidates in order.
  std::optional<std::uint32_t> find_memory_type(std::uint32_t type_bits,
                                                std::initializer_list<vk::MemoryPropertyFlags> candidates) const;
  // Records one command buffer with `record`, submits it and waits on a fence.
  void submit_and_wait(const std::function<void(const vk::raii::CommandBuffer&)>& record) const;
};

// A VkBuffer with its own memory, mapped when host-visible. Memory first, so the buffer goes first.
struct Allocation {
  vk::raii::DeviceMemory memory = nullptr;
  vk::raii::Buffer buffer = nullptr;
  vk::DeviceSize size = 0;  // allocation size (>= the buffer's)
  vk::MemoryPropertyFlags properties;
  std::byte* mapped = nullptr;
  bool coherent = false;
};

struct Buffer::Impl {
  Context::Impl* context = nullptr;
  std::size_t size_bytes = 0;
  Allocation device;
  std::optional<Allocation> staging;  // set when transfers go through a copy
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
