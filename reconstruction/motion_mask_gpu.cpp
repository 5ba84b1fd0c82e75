#include <chrono>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "compute_shaders/motion_mask.h"
#include "embedded_shaders.h"
#include "reconstruction/internal.h"
#include "reconstruction/motion_mask.h"
#include "runtime/batch.h"

namespace sb {

namespace {

std::vector<std::uint32_t> pack(const cv::Mat& image) {
  const std::size_t bytes = image.total();
  std::vector<std::uint32_t> words((bytes + 3) / 4, 0u);
  const cv::Mat continuous = image.isContinuous() ? image : image.clone();
  std::memcpy(words.data(), continuous.data, bytes);  // little-endian: byte k of a word is pixel 4w+k
  return words;
}

}  // namespace

GpuMotionMask::GpuMotionMask(gpu::Context& context, MotionMaskOptions options, std::uint32_t workgroup_size)
    : options_(options),
      context_(context),
      pipeline_(context, {shaders::motion_mask(), 4, sizeof(MotionMaskPush), workgroup_size}),
      bits_pipeline_(context, {shaders::motion_mask_bits(), 4, sizeof(MotionMaskPush), workgroup_size}) {}

MotionMaskResult GpuMotionMask::run(const cv::Mat& previous, const cv::Mat& current) {
  const auto start = std::chrono::steady_clock::now();
  MotionMaskResult result;
  result.failure = detail::check_motion_inputs(previous, current);
  if (!result.failure.empty()) return result;
  const std::vector<std::uint32_t> a = pack(previous), b = pack(current);
  const std::size_t bytes = a.size() * sizeof(std::uint32_t);
  gpu::Buffer& pb = gpu::ensure_capacity(context_, previous_, bytes);
  gpu::Buffer& cb = gpu::ensure_capacity(context_, current_, bytes);
  gpu::Buffer& mb = gpu::ensure_capacity(context_, mask_, bytes);
  const auto pixels = static_cast<std::uint32_t>(previous.total());
  const MotionMaskPush push{static_cast<std::uint32_t>(previous.cols), static_cast<std::uint32_t>(previous.rows),
                            options_.radius, options_.threshold, static_cast<std::uint32_t>(a.size()), (pixels + 31) / 32};
  std::vector<std::uint32_t> bits(push.bit_word_count);
  gpu::Buffer& bb = gpu::ensure_capacity(context_, bits_, bits.size() * sizeof(std::uint32_t));
  // A bit a pixel comes back, not the mask's byte: an eighth of the bytes.
  const gpu::BatchTimings timings =
      gpu::Batch(context_)
          .upload<std::uint32_t>(pb, a)
          .upload<std::uint32_t>(cb, b)
          .dispatch_1d(pipeline_, {pb, cb, mb, bb}, push, push.word_count, "motion_mask")
          .dispatch_1d(bits_pipeline_, {pb, cb, mb, bb}, push, push.bit_word_count, "motion_mask_bits")
          .download(bb, bits)
          .submit();
  result.mask = cv::Mat(previous.rows, previous.cols, CV_8UC1);
  std::uint8_t* out = result.mask.data;
  for (std::uint32_t p = 0; p < pixels; ++p) out[p] = ((bits[p / 32] >> (p % 32)) & 1u) != 0 ? 255 : 0;
  detail::finish_motion_result(result, options_);
  if (timings.gpu_timestamps) result.gpu_ms = timings.total_gpu_ms();
  result.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

gpu::Buffer& GpuMotionMask::device_mask() {
  if (!mask_) throw std::logic_error("GpuMotionMask: no mask before the first run");
  return *mask_;
}

}  // namespace sb
