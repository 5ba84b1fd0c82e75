// Private to runtime/*.cpp: device memory taken from the driver in a few large blocks and handed
// out in ranges, so that a shot's buffers make a handful of vkAllocateMemory calls rather than
// one each (drivers cap the count, maxMemoryAllocationCount, and each call is slow).
#pragma once

#include <vulkan/vulkan_raii.hpp>

#include <cstddef>
#include <cstdint>
#include <list>
#include <map>

namespace sb::gpu {

class MemoryArena {
 public:
  // Blocks of this size; a range of over a quarter of it gets a block of its own, returned to
  // the driver with the range (a stereo cost volume, replaced when a shot's images grow).
  static constexpr vk::DeviceSize kBlockBytes = vk::DeviceSize{64} << 20;

  struct Block {
    vk::raii::DeviceMemory memory = nullptr;
    vk::DeviceSize size = 0;
    std::uint32_t type = 0;
    bool dedicated = false;
    std::byte* mapped = nullptr;                    // the whole block, mapped once where host-visible
    std::map<vk::DeviceSize, vk::DeviceSize> free;  // offset -> size, neighbours merged
  };

  // `size` bytes of a block at `offset`, given back to the arena when destroyed. Move-only.
  class Range {
   public:
    Range() = default;
    Range(MemoryArena* arena, Block* block, vk::DeviceSize offset, vk::DeviceSize size)
        : arena_(arena), block_(block), offset_(offset), size_(size) {}
    Range(Range&& other) noexcept { *this = std::move(other); }
    Range& operator=(Range&& other) noexcept;
    ~Range();
    Range(const Range&) = delete;
    Range& operator=(const Range&) = delete;

    const Block& block() const { return *block_; }
    vk::DeviceSize offset() const { return offset_; }
    std::byte* mapped() const { return block_->mapped ? block_->mapped + offset_ : nullptr; }

   private:
    MemoryArena* arena_ = nullptr;
    Block* block_ = nullptr;
    vk::DeviceSize offset_ = 0, size_ = 0;
  };

  // Counts its vkAllocateMemory calls into `*allocations`.
  MemoryArena(const vk::raii::Device& device, const vk::PhysicalDeviceMemoryProperties& properties,
              std::uint64_t* allocations)
      : device_(&device), properties_(properties), allocations_(allocations) {}
  MemoryArena(const MemoryArena&) = delete;
  MemoryArena& operator=(const MemoryArena&) = delete;

  // `size` bytes of memory type `type` at a multiple of `alignment` (a power of two), mapped
  // where the type is host-visible.
  Range allocate(vk::DeviceSize size, vk::DeviceSize alignment, std::uint32_t type);

 private:
  void release(Block* block, vk::DeviceSize offset, vk::DeviceSize size);
  // A block of `size` bytes whose first `used` are taken (the range it is made for).
  Block& new_block(vk::DeviceSize size, vk::DeviceSize used, std::uint32_t type, bool dedicated);

  const vk::raii::Device* device_;
  vk::PhysicalDeviceMemoryProperties properties_;
  std::uint64_t* allocations_;
  std::list<Block> blocks_;  // a list: ranges point at their block
};

}  // namespace sb::gpu
