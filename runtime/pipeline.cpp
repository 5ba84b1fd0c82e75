#include "runtime/vulkan_impl.h"

namespace sb::gpu {

ComputePipeline::ComputePipeline(Context& context, const PipelineDesc& desc) : impl_(std::make_unique<Impl>()) {
  const Context::Impl& ctx = context.impl();
  const DeviceInfo& info = ctx.info;
  if (desc.workgroup_size == 0 || desc.workgroup_size > info.max_workgroup_size[0] ||
      desc.workgroup_size > info.max_workgroup_invocations) {
    throw std::invalid_argument("workgroup size " + std::to_string(desc.workgroup_size) + " is outside 1.." +
                                std::to_string(std::min(info.max_workgroup_size[0], info.max_workgroup_invocations)) +
                                " on " + info.name);
  }
  if (desc.push_constant_bytes > info.max_push_constant_bytes || desc.push_constant_bytes % 4 != 0) {
    throw std::invalid_argument("push constants must be a multiple of 4 bytes and at most " +
                                std::to_string(info.max_push_constant_bytes));
  }
  impl_->workgroup_size = desc.workgroup_size;
  impl_->buffer_count = desc.buffer_count;
  impl_->push_constant_bytes = desc.push_constant_bytes;

  std::vector<vk::DescriptorSetLayoutBinding> bindings;
  for (std::uint32_t b = 0; b < desc.buffer_count; ++b) {
    bindings.emplace_back(b, vk::DescriptorType::eStorageBuffer, 1, vk::ShaderStageFlagBits::eCompute);
  }
  impl_->set_layout = vk::raii::DescriptorSetLayout(ctx.device, vk::DescriptorSetLayoutCreateInfo({}, bindings));
  const vk::PushConstantRange push_range(vk::ShaderStageFlagBits::eCompute, 0, desc.push_constant_bytes);
  vk::PipelineLayoutCreateInfo layout_info({}, *impl_->set_layout);
  if (desc.push_constant_bytes > 0) layout_info.setPushConstantRanges(push_range);
  impl_->layout = vk::raii::PipelineLayout(ctx.device, layout_info);

  const vk::raii::ShaderModule module(ctx.device, vk::ShaderModuleCreateInfo({}, desc.spirv));
  const vk::SpecializationMapEntry workgroup_entry(0, 0, sizeof(std::uint32_t));
  const vk::SpecializationInfo specialization(1, &workgroup_entry, sizeof(std::uint32_t), &desc.workgroup_size);
  const vk::PipelineShaderStageCreateInfo stage({}, vk::ShaderStageFlagBits::eCompute, *module, "main", &specialization);
  impl_->pipeline = vk::raii::Pipeline(ctx.device, nullptr, vk::ComputePipelineCreateInfo({}, stage, *impl_->layout));
}

ComputePipeline::~ComputePipeline() = default;
ComputePipeline::ComputePipeline(ComputePipeline&&) noexcept = default;
ComputePipeline& ComputePipeline::operator=(ComputePipeline&&) noexcept = default;

std::uint32_t ComputePipeline::workgroup_size() const { return impl_->workgroup_size; }
std::uint32_t ComputePipeline::buffer_count() const { return impl_->buffer_count; }
std::uint32_t ComputePipeline::push_constant_bytes() const { return impl_->push_constant_bytes; }

}  // namespace sb::gpu
