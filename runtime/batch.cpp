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
  std::vector<std::byte> push_constants;
  std::uint32_t item_count = 0;
  std::string label;
};

}  // namespace

struct Batch::Impl {
  Context::Impl* context = nullptr;
  std::vector<Dispatch> dispatches;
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

double BatchTimings::total_gpu_ms() const {
  return std::accumulate(dispatches.begin(), dispatches.end(), 0.0,
                         [](double sum, const DispatchTiming& d) { return sum + d.gpu_ms(); });
}

Batch::Batch(Context& context) : impl_(std::make_unique<Impl>(Impl{&context.impl(), {}})) {}
Batch::~Batch() = default;

Batch& Batch::dispatch_1d(const ComputePipeline& pipeline, std::initializer_list<std::reference_wrapper<Buffer>> buffers,
                          std::span<const std::byte> push_constants, std::uint32_t item_count, std::string label) {
  const ComputePipeline::Impl& p = pipeline.impl();
  if (buffers.size() != p.buffer_count || push_constants.size() != p.push_constant_bytes) {
    throw std::invalid_argument("dispatch '" + label + "': " + std::to_string(buffers.size()) + " buffers and " +
                                std::to_string(push_constants.size()) + " push-constant bytes, the pipeline takes " +
                                std::to_string(p.buffer_count) + " and " + std::to_string(p.push_constant_bytes));
  }
  Dispatch d{&p, {}, {push_constants.begin(), push_constants.end()}, item_count, std::move(label)};
  for (Buffer& b : buffers) d.buffers.push_back(*b.impl().device.buffer);
  impl_->dispatches.push_back(std::move(d));
  return *this;
}

BatchTimings Batch::submit() {
  const auto start = std::chrono::steady_clock::now();
  const Context::Impl& ctx = *impl_->context;
  const std::vector<Dispatch> dispatches = std::move(impl_->dispatches);
  impl_->dispatches.clear();
  BatchTimings timings;
  if (dispatches.empty()) return timings;
  const auto n = static_cast<std::uint32_t>(dispatches.size());

  std::uint32_t descriptor_count = 0;
  std::vector<vk::DescriptorSetLayout> set_layouts;
  for (const Dispatch& d : dispatches) {
    descriptor_count += d.pipeline->buffer_count;
    set_layouts.push_back(*d.pipeline->set_layout);
  }
  const vk::DescriptorPoolSize pool_size(vk::DescriptorType::eStorageBuffer, std::max(descriptor_count, 1u));
  const vk::raii::DescriptorPool pool(ctx.device, {vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, n, pool_size});
  const vk::raii::DescriptorSets sets(ctx.device, vk::DescriptorSetAllocateInfo(*pool, set_layouts));
  for (std::uint32_t k = 0; k < n; ++k) {
    std::vector<vk::DescriptorBufferInfo> infos;
    for (const vk::Buffer b : dispatches[k].buffers) infos.emplace_back(b, 0, VK_WHOLE_SIZE);
    if (infos.empty()) continue;
    const vk::WriteDescriptorSet write(*sets[k], 0, 0, vk::DescriptorType::eStorageBuffer, {}, infos);
    ctx.device.updateDescriptorSets(write, {});
  }

  timings.gpu_timestamps = ctx.timestamp_valid_bits > 0;
  const std::uint32_t query_count = timings.gpu_timestamps ? 2 * n : 0;
  vk::raii::QueryPool queries = nullptr;
  if (query_count) queries = vk::raii::QueryPool(ctx.device, {{}, vk::QueryType::eTimestamp, query_count});

  const std::uint32_t max_x = std::min(kMaxGroupsPerAxis, ctx.info.max_workgroup_count[0]);
  const std::uint32_t max_y = std::min(kMaxGroupsPerAxis, ctx.info.max_workgroup_count[1]);
  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  ctx.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    if (query_count) cmd.resetQueryPool(*queries, 0, query_count);
    for (std::uint32_t k = 0; k < n; ++k) {
      const Dispatch& d = dispatches[k];
      // Earlier shader writes (this batch or a previous submit) before this dispatch reads or
      // overwrites them; uploads end with their own transfer->compute barrier.
      const vk::MemoryBarrier before(A::eShaderWrite, A::eShaderRead | A::eShaderWrite);
      cmd.pipelineBarrier(S::eComputeShader, S::eComputeShader, {}, before, {}, {});
      cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *d.pipeline->pipeline);
      cmd.bindDescriptorSets(vk::PipelineBindPoint::eCompute, *d.pipeline->layout, 0, *sets[k], {});
      if (!d.push_constants.empty()) {
        cmd.pushConstants<std::byte>(*d.pipeline->layout, vk::ShaderStageFlagBits::eCompute, 0, d.push_constants);
      }
      const std::uint64_t groups = (std::uint64_t{d.item_count} + d.pipeline->workgroup_size - 1) / d.pipeline->workgroup_size;
      const Grid grid = grid_for(groups, std::min(max_x, max_y));
      // Written once all earlier commands finished their compute work, i.e. when this one starts.
      if (query_count) cmd.writeTimestamp(S::eComputeShader, *queries, 2 * k);
      if (groups > 0) cmd.dispatch(grid.x, grid.y, 1);
      if (query_count) cmd.writeTimestamp(S::eComputeShader, *queries, 2 * k + 1);
    }
    const vk::MemoryBarrier after(A::eShaderWrite, A::eHostRead | A::eTransferRead);
    cmd.pipelineBarrier(S::eComputeShader, S::eHost | S::eTransfer, {}, after, {}, {});
  });

  for (const Dispatch& d : dispatches) timings.dispatches.push_back({d.label, 0.0, 0.0});
  if (query_count) {
    const auto [result, ticks] = queries.getResults<std::uint64_t>(
        0, query_count, query_count * sizeof(std::uint64_t), sizeof(std::uint64_t),
        vk::QueryResultFlagBits::e64 | vk::QueryResultFlagBits::eWait);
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
  }
  timings.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return timings;
}

}  // namespace sb::gpu
