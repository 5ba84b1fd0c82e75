#include "runtime/memory_arena.h"

#include <algorithm>
#include <utility>

namespace sb::gpu {
namespace {

vk::DeviceSize align_up(vk::DeviceSize value, vk::DeviceSize alignment) {
  return (value + alignment - 1) / alignment * alignment;
}

}  // namespace

MemoryArena::Range& MemoryArena::Range::operator=(Range&& other) noexcept {
  if (this != &other) {
    if (arena_) arena_->release(block_, offset_, size_);
    arena_ = std::exchange(other.arena_, nullptr);
    block_ = std::exchange(other.block_, nullptr);
    offset_ = std::exchange(other.offset_, 0);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

MemoryArena::Range::~Range() {
  if (arena_) arena_->release(block_, offset_, size_);
}

MemoryArena::Block& MemoryArena::new_block(vk::DeviceSize size, vk::DeviceSize used, std::uint32_t type,
                                           bool dedicated) {
  Block block;
  block.memory = vk::raii::DeviceMemory(*device_, vk::MemoryAllocateInfo(size, type));
  ++*allocations_;
  block.size = size;
  block.type = type;
  block.dedicated = dedicated;
  if (properties_.memoryTypes[type].propertyFlags & vk::MemoryPropertyFlagBits::eHostVisible)
    block.mapped = static_cast<std::byte*>(block.memory.mapMemory(0, VK_WHOLE_SIZE));
  if (used < size) block.free.emplace(used, size - used);
  return blocks_.emplace_back(std::move(block));
}

MemoryArena::Range MemoryArena::allocate(vk::DeviceSize size, vk::DeviceSize alignment, std::uint32_t type) {
  size = std::max<vk::DeviceSize>(align_up(size, alignment), alignment);
  if (size > kBlockBytes / 4) {
    return Range(this, &new_block(size, size, type, true), 0, size);
  }
  for (Block& block : blocks_) {
    if (block.dedicated || block.type != type) continue;
    for (auto it = block.free.begin(); it != block.free.end(); ++it) {
      const auto [free_offset, free_size] = *it;
      const vk::DeviceSize offset = align_up(free_offset, alignment);
      if (offset + size > free_offset + free_size) continue;
      block.free.erase(it);
      if (offset > free_offset) block.free.emplace(free_offset, offset - free_offset);
      if (offset + size < free_offset + free_size) block.free.emplace(offset + size, free_offset + free_size - offset - size);
      return Range(this, &block, offset, size);
    }
  }
  // No room: a fresh block, never more than the heap holds.
  const vk::DeviceSize heap = properties_.memoryHeaps[properties_.memoryTypes[type].heapIndex].size;
  return Range(this, &new_block(std::max(size, std::min(kBlockBytes, heap / 4)), size, type, false), 0, size);
}

void MemoryArena::release(Block* block, vk::DeviceSize offset, vk::DeviceSize size) {
  if (block->dedicated) {
    blocks_.remove_if([block](const Block& b) { return &b == block; });
    return;
  }
  const auto it = block->free.emplace(offset, size).first;
  if (const auto next = std::next(it); next != block->free.end() && offset + size == next->first) {
    it->second += next->second;
    block->free.erase(next);
  }
  if (it != block->free.begin()) {
    const auto previous = std::prev(it);
    if (previous->first + previous->second == offset) {
      previous->second += it->second;
      block->free.erase(it);
    }
  }
}

}  // namespace sb::gpu
