// Sum of a float array in a fixed order: the reference pattern for deterministic GPU reductions.
//
// The order: cut the input into blocks of `workgroup_size` (a power of two) elements, the last
// padded with zeros; sum each block as a binary tree, s[i] += s[i + stride] for stride =
// workgroup_size/2, ..., 1; the block sums are the next pass's input, until one value is left
// (at least one pass). Both implementations add in exactly this order in float, so their sums
// are bitwise equal and repeat bitwise from run to run (no atomics, no scheduling dependence).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

struct FixedOrderSumOptions {
  std::uint32_t workgroup_size = 256;  // block size of the tree; a power of two
};

// options.workgroup_size, or std::invalid_argument when it is not a power of two.
std::uint32_t checked_workgroup_size(const FixedOrderSumOptions& options);

struct FixedOrderSumResult {
  float sum = 0.0f;
  std::uint32_t passes = 0;       // tree depth is passes * log2(workgroup_size)
  double wall_ms = 0.0;           // the whole call, transfers included
  std::optional<double> gpu_ms;   // dispatches only, from timestamps (GPU path with timestamps)
};

class FixedOrderSumStage {
 public:
  virtual ~FixedOrderSumStage() = default;
  virtual FixedOrderSumResult run(std::span<const float> values) = 0;
};

class CpuFixedOrderSum final : public FixedOrderSumStage {
 public:
  explicit CpuFixedOrderSum(FixedOrderSumOptions options = {});
  FixedOrderSumResult run(std::span<const float> values) override;

 private:
  FixedOrderSumOptions options_;
};

// Builds its pipeline once and reuses its buffers across calls; all passes go in one submit.
class GpuFixedOrderSum final : public FixedOrderSumStage {
 public:
  explicit GpuFixedOrderSum(gpu::Context& context, FixedOrderSumOptions options = {});
  FixedOrderSumResult run(std::span<const float> values) override;

 private:
  gpu::Context& context_;
  gpu::ComputePipeline pipeline_;
  std::optional<gpu::Buffer> input_;
  std::optional<gpu::Buffer> partials_[2];  // ping-pong between passes
};

}  // namespace sb
