// Uploads, dispatches and downloads recorded into one command buffer and submitted once, with
// timestamps: a stage's whole round trip in one submission and one wait.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace sb::gpu {

class Buffer;
class ComputePipeline;
class Context;

struct DispatchTiming {
  std::string label;
  // GPU time from the batch's first timestamp (timestampPeriod applied); 0 when unavailable.
  double start_ms = 0.0;
  double end_ms = 0.0;
  double gpu_ms() const { return end_ms - start_ms; }
};

struct BatchTimings {
  bool gpu_timestamps = false;  // false: the queue has no timestamps, GPU times are unavailable
  double wall_ms = 0.0;         // record, submit and wait, on the host
  std::vector<DispatchTiming> dispatches;
  double total_gpu_ms() const;
  // Of the dispatches whose label starts with `prefix` (a stage's, in a submission it shares);
  // nullopt without timestamps or without such a dispatch.
  std::optional<double> gpu_ms_of(std::string_view prefix) const;
};

// A batch runs its uploads first, then its dispatches in the order added, then its downloads.
// Before each dispatch a barrier makes earlier shader writes (this batch's or earlier
// submissions') visible to it; after the last, a barrier makes them visible to the host and to
// transfers, so Buffer::download needs nothing more. The descriptor set of each pipeline and
// buffer list is written once and reused.
class Batch {
 public:
  explicit Batch(Context& context);
  ~Batch();
  Batch(const Batch&) = delete;
  Batch& operator=(const Batch&) = delete;

  // `item_count` invocations of a 1D kernel; buffers bind to bindings 0, 1, ... in order. More
  // than 65,535 workgroups spill into the y axis (compute_shaders/grid.glsl undoes it).
  Batch& dispatch_1d(const ComputePipeline& pipeline, std::initializer_list<std::reference_wrapper<Buffer>> buffers,
                     std::span<const std::byte> push_constants, std::uint32_t item_count, std::string label);
  template <class Push>
  Batch& dispatch_1d(const ComputePipeline& pipeline, std::initializer_list<std::reference_wrapper<Buffer>> buffers,
                     const Push& push, std::uint32_t item_count, std::string label) {
    return dispatch_1d(pipeline, buffers, std::as_bytes(std::span(&push, 1)), item_count, std::move(label));
  }

  // `data` into `buffer` at `offset_bytes`, before the batch's dispatches. The bytes are copied
  // at once (into mapped or staging memory), so `data` may go; upload a region once a batch.
  Batch& upload(Buffer& buffer, std::span<const std::byte> data, std::size_t offset_bytes = 0);
  template <class T>
  Batch& upload(Buffer& buffer, std::span<const T> values, std::size_t first = 0) {
    return upload(buffer, std::as_bytes(values), first * sizeof(T));
  }
  // `out.size()` bytes of `buffer` from `offset_bytes`, after the batch's dispatches; `out` is
  // filled when submit() returns and must live until then.
  Batch& download(const Buffer& buffer, std::span<std::byte> out, std::size_t offset_bytes = 0);
  template <class T>
  Batch& download(const Buffer& buffer, std::vector<T>& out, std::size_t first = 0) {
    return download(buffer, std::as_writable_bytes(std::span(out)), first * sizeof(T));
  }

  // Records everything added since the last submit, submits, waits on the context's fence.
  BatchTimings submit();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The (x, y) workgroup grid for `groups` workgroups with at most `max_per_axis` per axis.
struct Grid {
  std::uint32_t x = 0;
  std::uint32_t y = 0;
};
Grid grid_for(std::uint64_t groups, std::uint32_t max_per_axis);

}  // namespace sb::gpu
