#include <algorithm>
#include <chrono>
#include <numeric>

#include "runtime/batch.h"
#include "runtime/vulkan_impl.h"

namespace sb::gpu {
namespace {

// Never more workgroups per axis than this, whatever the device allows: 65,535 is the minimum
// Vulkan guarantees and the most many drivers (lavapipe included) take.
constexpr std::uint32_t kMaxGroupsPerAxis = 65535;

struct Dispatch {
  const ComputePipeline::Impl* pipeline = nullptr;
  std::vector<vk::Buffer> buffers;
  std::vector<std::uint64_t> buffer_ids;
  std::vector<std::byte> push_constants;
  std::uint32_t item_count = 0;
  std::string label;
};

struct Transfer {
  const Buffer::Impl* buffer = nullptr;
  std::size_t offset = 0;
  std::size_t size = 0;
  std::span<std::byte> out;  // downloads
};

}  // namespace

struct Batch::Impl {
  Context::Impl* context = nullptr;
  std::vector<Transfer> uploads;
  std::vector<Dispatch> dispatches;
  std::vector<Transfer> downloads;
};

Grid grid_for(std::uint64_t groups, std::uint32_t max_per_axis) {
  if (groups == 0) return {0, 0};
  const auto x = static_cast<std::uint32_t>(std::min<std::uint64_t>(groups, max_per_axis));
  const std::uint64_t y = (groups + x - 1) / x;
  if (y > max_per_axis) {
    throw std::invalid_argument(std::to_string(groups) + " workgroups exceed a " + std::to_string(max_per_axis) +
                                " x " + std::to_string(max_per_axis) + " grid");
  }
  return {x, static_cast<std::uint32_t>(y)};
}

std::optional<double> BatchTimings::gpu_ms_of(std::string_view prefix) const {
  std::optional<double> total;
  if (!gpu_timestamps) return total;
  for (const DispatchTiming& d : dispatches)
    if (std::string_view(d.label).substr(0, prefix.size()) == prefix) total = total.value_or(0) + d.gpu_ms();
  return total;
}

double BatchTimings::total_gpu_ms() const {
  return std::accumulate(dispatches.begin(), dispatches.end(), 0.0,
                         [](double sum, const DispatchTiming& d) { return sum + d.gpu_ms(); });
}

Batch::Batch(Context& context) : impl_(std::make_unique<Impl>(Impl{&context.impl(), {}, {}, {}})) {}
Batch::~Batch() = default;

Batch& Batch::dispatch_1d(const ComputePipeline& pipeline, std::initializer_list<std::reference_wrapper<Buffer>> buffers,
                          std::span<const std::byte> push_constants, std::uint32_t item_count, std::string label) {
  const ComputePipeline::Impl& p = pipeline.impl();
  if (buffers.size() != p.buffer_count || push_constants.size() != p.push_constant_bytes) {
    throw std::invalid_argument("dispatch '" + label + "': " + std::to_string(buffers.size()) + " buffers and " +
                                std::to_string(push_constants.size()) + " push-constant bytes, the pipeline takes " +
                                std::to_string(p.buffer_count) + " and " + std::to_string(p.push_constant_bytes));
  }
  Dispatch d{&p, {}, {}, {push_constants.begin(), push_constants.end()}, item_count, std::move(label)};
  for (Buffer& b : buffers) {
    d.buffers.push_back(*b.impl().device.buffer);
    d.buffer_ids.push_back(b.impl().id);
  }
  impl_->dispatches.push_back(std::move(d));
  return *this;
}

Batch& Batch::upload(Buffer& buffer, std::span<const std::byte> data, std::size_t offset) {
  if (data.empty()) return *this;
  buffer.impl().write_host_side(data, offset);
  impl_->uploads.push_back({&buffer.impl(), offset, data.size(), {}});
  return *this;
}

Batch& Batch::download(const Buffer& buffer, std::span<std::byte> out, std::size_t offset) {
  if (out.empty()) return *this;
  if (offset > buffer.size_bytes() || out.size() > buffer.size_bytes() - offset)
    throw std::out_of_range("batch download of " + std::to_string(out.size()) + " bytes at " + std::to_string(offset) +
                            " exceeds the buffer's " + std::to_string(buffer.size_bytes()) + " bytes");
  impl_->downloads.push_back({&buffer.impl(), offset, out.size(), out});
  return *this;
}

BatchTimings Batch::submit() {
  const auto start = std::chrono::steady_clock::now();
  Context::Impl& ctx = *impl_->context;
  const std::vector<Transfer> uploads = std::move(impl_->uploads);
  const std::vector<Dispatch> dispatches = std::move(impl_->dispatches);
  const std::vector<Transfer> downloads = std::move(impl_->downloads);
  impl_->uploads.clear();
  impl_->dispatches.clear();
  impl_->downloads.clear();
  BatchTimings timings;
  if (dispatches.empty() && downloads.empty() && std::none_of(uploads.begin(), uploads.end(), [](const Transfer& t) {
        return t.buffer->staging.has_value();
      }))
    return timings;  // nothing for the device to do: mapped uploads are already in place
  const auto n = static_cast<std::uint32_t>(dispatches.size());

  std::vector<vk::DescriptorSet> sets;
  for (const Dispatch& d : dispatches) sets.push_back(ctx.descriptor_set(*d.pipeline, d.buffer_ids, d.buffers));

  timings.gpu_timestamps = ctx.timestamp_valid_bits > 0 && n > 0;
  const std::uint32_t query_count = timings.gpu_timestamps ? 2 * n : 0;
  const vk::QueryPool queries = query_count ? ctx.timestamp_pool(query_count) : vk::QueryPool{};

  const std::uint32_t max_x = std::min(kMaxGroupsPerAxis, ctx.info.max_workgroup_count[0]);
  const std::uint32_t max_y = std::min(kMaxGroupsPerAxis, ctx.info.max_workgroup_count[1]);
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  ctx.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    if (query_count) cmd.resetQueryPool(queries, 0, query_count);
    for (const Transfer& t : uploads) t.buffer->record_upload(cmd, t.offset, t.size);
    for (std::uint32_t k = 0; k < n; ++k) {
      const Dispatch& d = dispatches[k];
      // Earlier shader writes (this batch or a previous submit) before this dispatch reads or
      // overwrites them; uploads end with their own transfer->compute barrier.
      const vk::MemoryBarrier before(A::eShaderWrite, A::eShaderRead | A::eShaderWrite);
      cmd.pipelineBarrier(S::eComputeShader, S::eComputeShader, {}, before, {}, {});
      cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *d.pipeline->pipeline);
      cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, *d.pipeline->layout, 0, sets[k], {});
      if (!d.push_constants.empty()) {
        cmd.pushConstants<std::byte>(*d.pipeline->layout, vk::ShaderStageFlagBits::eCompute, 0, d.push_constants);
      }
      const std::uint64_t groups = (std::uint64_t{d.item_count} + d.pipeline->workgroup_size - 1) / d.pipeline->workgroup_size;
      const Grid grid = grid_for(groups, std::min(max_x, max_y));
      // Written once all earlier commands finished their compute work, i.e. when this one starts.
      if (query_count) cmd.writeTimestamp(S::eComputeShader, queries, 2 * k);
      if (groups > 0) cmd.dispatch(grid.x, grid.y, 1);
      if (query_count) cmd.writeTimestamp(S::eComputeShader, queries, 2 * k + 1);
    }
    const vk::MemoryBarrier after(A::eShaderWrite, A::eHostRead | A::eTransferRead);
    cmd.pipelineBarrier(S::eComputeShader, S::eHost | S::eTransfer, {}, after, {}, {});
    for (const Transfer& t : downloads) t.buffer->record_download(cmd, t.offset, t.size);
  });
  ctx.counters.dispatches += n;
  for (const Transfer& t : downloads) t.buffer->read_host_side(t.out, t.offset);

  for (const Dispatch& d : dispatches) timings.dispatches.push_back({d.label, 0.0, 0.0});
  if (query_count) {
    std::vector<std::uint64_t> ticks(query_count);
    const vk::Result result = (*ctx.device).getQueryPoolResults(
        queries, 0, query_count, ticks.size() * sizeof(std::uint64_t), ticks.data(), sizeof(std::uint64_t),
        vk::QueryResultFlagBits::e64 | vk::QueryResultFlagBits::eWait, *ctx.device.getDispatcher());
    if (result != vk::Result::eSuccess) throw std::runtime_error("reading Vulkan timestamps failed");
    // Only timestampValidBits bits count; differences are taken modulo that width.
    const std::uint64_t mask =
        ctx.timestamp_valid_bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << ctx.timestamp_valid_bits) - 1;
    const double ms_per_tick = ctx.info.timestamp_period_ns * 1e-6;
    const auto since_first = [&](std::uint32_t q) {
      return static_cast<double>((ticks[q] - ticks[0]) & mask) * ms_per_tick;
    };
    for (std::uint32_t k = 0; k < n; ++k) {
      timings.dispatches[k].start_ms = since_first(2 * k);
      timings.dispatches[k].end_ms = since_first(2 * k + 1);
    }
    ctx.counters.gpu_ms += timings.total_gpu_ms();
  }
  timings.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return timings;
}

}  // namespace sb::gpu
