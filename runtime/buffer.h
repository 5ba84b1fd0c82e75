// Device storage buffers with upload and download.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace sb::gpu {

class Context;

// A storage buffer of a fixed byte size. Where device memory is host-visible and cached it is
// mapped directly (flushed and invalidated unless coherent); otherwise, or with
// DeviceOptions::force_staging, transfers go through a staging buffer and a copy with barriers.
// Upload and download wait for completion. Its memory, and its staging buffer's, are ranges of
// the context's few large blocks (runtime/memory_arena.h), given back when it goes.
class Buffer {
 public:
  Buffer(Context& context, std::size_t size_bytes);
  ~Buffer();
  Buffer(Buffer&&) noexcept;
  Buffer& operator=(Buffer&&) noexcept;

  std::size_t size_bytes() const;
  bool staged() const;  // transfers go through a staging buffer

  void upload(std::span<const std::byte> data, std::size_t offset_bytes = 0);
  void download(std::span<std::byte> out, std::size_t offset_bytes = 0) const;

  template <class T>
  void upload(std::span<const T> values, std::size_t first = 0) {
    upload(std::as_bytes(values), first * sizeof(T));
  }
  template <class T>
  std::vector<T> download(std::size_t count, std::size_t first = 0) const {
    std::vector<T> out(count);
    download(std::as_writable_bytes(std::span(out)), first * sizeof(T));
    return out;
  }

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Reuses `buffer` across frames; replaces it only when it is smaller than `size_bytes`.
Buffer& ensure_capacity(Context& context, std::optional<Buffer>& buffer, std::size_t size_bytes);

}  // namespace sb::gpu
