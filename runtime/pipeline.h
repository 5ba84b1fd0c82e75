// Compute pipelines from SPIR-V embedded in the binary (see compute_shaders/).
#pragma once

#include <cstdint>
#include <memory>
#include <span>

namespace sb::gpu {

class Context;

struct PipelineDesc {
  std::span<const std::uint32_t> spirv;
  std::uint32_t buffer_count = 0;         // storage buffers at bindings 0 .. buffer_count-1
  std::uint32_t push_constant_bytes = 0;  // sizeof the shader's push-constant block
  std::uint32_t workgroup_size = 64;      // specialization constant 0 (compute_shaders/grid.glsl)
};

class ComputePipeline {
 public:
  // Throws std::invalid_argument when the workgroup size exceeds the device limits.
  ComputePipeline(Context& context, const PipelineDesc& desc);
  ~ComputePipeline();
  ComputePipeline(ComputePipeline&&) noexcept;
  ComputePipeline& operator=(ComputePipeline&&) noexcept;

  std::uint32_t workgroup_size() const;
  std::uint32_t buffer_count() const;
  std::uint32_t push_constant_bytes() const;

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace sb::gpu
