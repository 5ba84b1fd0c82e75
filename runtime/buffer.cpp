#include <cstring>

#include "runtime/vulkan_impl.h"

namespace sb::gpu {
namespace {

constexpr vk::BufferUsageFlags kStorageUsage =
    vk::BufferUsageFlagBits::eStorageBuffer | vk::BufferUsageFlagBits::eTransferSrc | vk::BufferUsageFlagBits::eTransferDst;

Allocation allocate(const Context::Impl& ctx, std::size_t size_bytes, vk::BufferUsageFlags usage,
                    std::initializer_list<vk::MemoryPropertyFlags> candidates) {
  Allocation a;
  // Vulkan has no empty buffers; an empty sb::gpu::Buffer still owns a small one.
  vk::raii::Buffer buffer(ctx.device, {{}, std::max<vk::DeviceSize>(size_bytes, 4), usage});
  const vk::MemoryRequirements req = buffer.getMemoryRequirements();
  const auto type = ctx.find_memory_type(req.memoryTypeBits, candidates);
  if (!type) throw std::runtime_error("no Vulkan memory type with " + vk::to_string(*candidates.begin()) + " for a buffer");
  a.properties = ctx.memory.memoryTypes[*type].propertyFlags;
  const bool host_visible = bool(a.properties & vk::MemoryPropertyFlagBits::eHostVisible);
  a.coherent = host_visible && (a.properties & vk::MemoryPropertyFlagBits::eHostCoherent) && !ctx.options.force_flush;
  // Mapped ranges start and end on whole non-coherent atoms, so that flushing or invalidating
  // one buffer never touches its neighbour's bytes.
  const vk::DeviceSize alignment = host_visible ? std::max(req.alignment, ctx.non_coherent_atom) : req.alignment;
  a.memory = ctx.arena->allocate(req.size, alignment, *type);
  buffer.bindMemory(*a.memory.block().memory, a.memory.offset());
  a.buffer = std::move(buffer);
  return a;
}

// [offset, offset + size) of the buffer, as a range of its block widened to whole non-coherent
// atoms, as flush and invalidate require.
vk::MappedMemoryRange atom_range(const Allocation& a, std::size_t offset, std::size_t size, vk::DeviceSize atom) {
  const vk::DeviceSize begin = (a.memory.offset() + offset) / atom * atom;
  const vk::DeviceSize end = (a.memory.offset() + offset + size + atom - 1) / atom * atom;
  return {*a.memory.block().memory, begin, end >= a.memory.block().size ? VK_WHOLE_SIZE : end - begin};
}

void flush(const Context::Impl& ctx, const Allocation& a, std::size_t offset, std::size_t size) {
  if (!a.coherent) ctx.device.flushMappedMemoryRanges(atom_range(a, offset, size, ctx.non_coherent_atom));
}

void invalidate(const Context::Impl& ctx, const Allocation& a, std::size_t offset, std::size_t size) {
  if (!a.coherent) ctx.device.invalidateMappedMemoryRanges(atom_range(a, offset, size, ctx.non_coherent_atom));
}

void memory_barrier(const vk::raii::CommandBuffer& cmd, vk::PipelineStageFlags src_stage, vk::AccessFlags src_access,
                    vk::PipelineStageFlags dst_stage, vk::AccessFlags dst_access) {
  const vk::MemoryBarrier barrier(src_access, dst_access);
  cmd.pipelineBarrier(src_stage, dst_stage, {}, barrier, {}, {});
}

void check_range(std::size_t offset, std::size_t size, std::size_t buffer_size) {
  if (offset > buffer_size || size > buffer_size - offset) {
    throw std::out_of_range("buffer transfer of " + std::to_string(size) + " bytes at " + std::to_string(offset) +
                            " exceeds the buffer's " + std::to_string(buffer_size) + " bytes");
  }
}

}  // namespace

Buffer::Buffer(Context& context, std::size_t size_bytes) : impl_(std::make_unique<Impl>()) {
  using M = vk::MemoryPropertyFlagBits;
  Context::Impl& ctx = context.impl();
  impl_->context = &ctx;
  impl_->id = ctx.next_buffer_id++;
  impl_->size_bytes = size_bytes;
  // Map device memory directly only where it is also host-cached (unified memory): reading back
  // through uncached write-combined memory, as on a discrete GPU's BAR, is slow.
  const vk::MemoryPropertyFlags direct = M::eDeviceLocal | M::eHostVisible | M::eHostCached;
  if (ctx.options.force_staging) {
    impl_->device = allocate(ctx, size_bytes, kStorageUsage, {M::eDeviceLocal});
  } else {
    impl_->device = allocate(ctx, size_bytes, kStorageUsage, {direct, M::eDeviceLocal});
    if ((impl_->device.properties & direct) == direct) return;
  }
  impl_->staging = allocate(ctx, size_bytes, vk::BufferUsageFlagBits::eTransferSrc | vk::BufferUsageFlagBits::eTransferDst,
                            {M::eHostVisible | M::eHostCached, M::eHostVisible});
}

Buffer::~Buffer() = default;
Buffer::Buffer(Buffer&&) noexcept = default;
Buffer& Buffer::operator=(Buffer&&) noexcept = default;

std::size_t Buffer::size_bytes() const { return impl_->size_bytes; }
bool Buffer::staged() const { return impl_->staging.has_value(); }

void Buffer::Impl::write_host_side(std::span<const std::byte> data, std::size_t offset) const {
  check_range(offset, data.size(), size_bytes);
  const Allocation& host = staging ? *staging : device;
  std::memcpy(host.mapped() + offset, data.data(), data.size());
  flush(*context, host, offset, data.size());
  context->counters.bytes_up += data.size();
}

void Buffer::Impl::record_upload(const vk::raii::CommandBuffer& cmd, std::size_t offset, std::size_t size) const {
  if (!staging || size == 0) return;  // mapped: the queue submission makes host writes visible
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  // After earlier shader and transfer accesses of the device buffer (write after read/write).
  memory_barrier(cmd, S::eComputeShader | S::eTransfer, A::eShaderWrite | A::eShaderRead | A::eTransferWrite,
                 S::eTransfer, A::eTransferWrite);
  cmd.copyBuffer(*staging->buffer, *device.buffer, vk::BufferCopy(offset, offset, size));
  memory_barrier(cmd, S::eTransfer, A::eTransferWrite, S::eComputeShader | S::eTransfer,
                 A::eShaderRead | A::eShaderWrite | A::eTransferRead);
}

void Buffer::Impl::record_download(const vk::raii::CommandBuffer& cmd, std::size_t offset, std::size_t size) const {
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  if (!staging) {
    memory_barrier(cmd, S::eComputeShader | S::eTransfer, A::eShaderWrite | A::eTransferWrite, S::eHost, A::eHostRead);
    return;
  }
  memory_barrier(cmd, S::eComputeShader | S::eTransfer, A::eShaderWrite | A::eTransferWrite, S::eTransfer,
                 A::eTransferRead | A::eTransferWrite);
  cmd.copyBuffer(*device.buffer, *staging->buffer, vk::BufferCopy(offset, offset, size));
  memory_barrier(cmd, S::eTransfer, A::eTransferWrite, S::eHost, A::eHostRead);
}

void Buffer::Impl::read_host_side(std::span<std::byte> out, std::size_t offset) const {
  const Allocation& host = staging ? *staging : device;
  invalidate(*context, host, offset, out.size());
  std::memcpy(out.data(), host.mapped() + offset, out.size());
  context->counters.bytes_down += out.size();
}

void Buffer::upload(std::span<const std::byte> data, std::size_t offset) {
  check_range(offset, data.size(), impl_->size_bytes);
  if (data.empty()) return;
  impl_->write_host_side(data, offset);
  if (impl_->staging)
    impl_->context->submit_and_wait([&](const vk::raii::CommandBuffer& cmd) { impl_->record_upload(cmd, offset, data.size()); });
}

void Buffer::download(std::span<std::byte> out, std::size_t offset) const {
  check_range(offset, out.size(), impl_->size_bytes);
  if (out.empty()) return;
  if (impl_->staging)
    impl_->context->submit_and_wait([&](const vk::raii::CommandBuffer& cmd) { impl_->record_download(cmd, offset, out.size()); });
  impl_->read_host_side(out, offset);
}

Buffer& ensure_capacity(Context& context, std::optional<Buffer>& buffer, std::size_t size_bytes) {
  if (!buffer || buffer->size_bytes() < size_bytes) buffer.emplace(context, size_bytes);
  return *buffer;
}

}  // namespace sb::gpu
