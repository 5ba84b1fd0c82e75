#include <chrono>
#include <limits>
#include <stdexcept>

#include "compute_shaders/reduce_sum.h"
#include "embedded_shaders.h"
#include "reconstruction/fixed_order_sum.h"
#include "runtime/batch.h"

namespace sb {

GpuFixedOrderSum::GpuFixedOrderSum(gpu::Context& context, FixedOrderSumOptions options)
    : context_(context),
      pipeline_(context, {shaders::reduce_sum(), 2, sizeof(ReduceSumPush), checked_workgroup_size(options)}) {}

FixedOrderSumResult GpuFixedOrderSum::run(std::span<const float> values) {
  const auto start = std::chrono::steady_clock::now();
  FixedOrderSumResult result;
  if (values.empty()) return result;
  if (values.size() > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument("fixed-order sum: more than 2^32 - 1 values");
  }
  const std::size_t wg = pipeline_.workgroup_size();
  const std::size_t first_partials = (values.size() + wg - 1) / wg;
  gpu::Buffer& input = gpu::ensure_capacity(context_, input_, values.size_bytes());
  gpu::Buffer* partials[2] = {&gpu::ensure_capacity(context_, partials_[0], first_partials * sizeof(float)),
                              &gpu::ensure_capacity(context_, partials_[1], (first_partials + wg - 1) / wg * sizeof(float))};
  input.upload(values);

  gpu::Batch batch(context_);
  gpu::Buffer* source = &input;
  gpu::Buffer* target = nullptr;
  auto count = static_cast<std::uint32_t>(values.size());
  do {
    target = partials[result.passes % 2];
    batch.dispatch_1d(pipeline_, {*source, *target}, ReduceSumPush{count}, count,
                      "reduce_sum pass " + std::to_string(result.passes));
    count = static_cast<std::uint32_t>((count + wg - 1) / wg);
    source = target;
    ++result.passes;
  } while (count > 1);
  const gpu::BatchTimings timings = batch.submit();

  result.sum = target->download<float>(1)[0];
  if (timings.gpu_timestamps) result.gpu_ms = timings.total_gpu_ms();
  result.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sb
