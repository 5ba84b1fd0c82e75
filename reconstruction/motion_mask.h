// Motion mask: pixels that stay static between consecutive left images are masked out, and
// cloud points on them pruned. CPU reference and GPU shader (compute_shaders/motion_mask.comp)
// compute the same integer function, so their masks are equal bit for bit.
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <optional>
#include <string>

#include "geometry/types.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

struct MotionMaskOptions {
  // Moving: the largest |current - previous| in the (2 radius + 1)^2 neighbourhood exceeds
  // `threshold` grey levels. With sensor noise sigma 2 the difference has sigma 2.8; 12 is
  // over 4 sigma.
  std::uint32_t threshold = 12;
  std::uint32_t radius = 1;
  // Fewer moving pixels than this and the frame fails ("all pixels static").
  std::size_t min_moving_pixels = 50;
  // More of the image than this moving and the frame fails too: the light or the exposure
  // changed, or a camera moved; the moving cloud would be the whole view, and the searches
  // downstream slow on it (a blank neighbouring frame took 46 s).
  double max_moving_fraction = 0.6;
};

struct MotionMaskResult {
  bool ok = false;
  std::string failure;
  cv::Mat mask;  // CV_8U, 255 = moving, 0 = static
  std::size_t moving_pixels = 0;
  double wall_ms = 0.0;
  std::optional<double> gpu_ms;
};

class MotionMaskStage {
 public:
  virtual ~MotionMaskStage() = default;
  // previous, current: mono8 images of the same size.
  virtual MotionMaskResult run(const cv::Mat& previous, const cv::Mat& current) = 0;
};

class CpuMotionMask final : public MotionMaskStage {
 public:
  explicit CpuMotionMask(MotionMaskOptions options = {}) : options_(options) {}
  MotionMaskResult run(const cv::Mat& previous, const cv::Mat& current) override;

 private:
  MotionMaskOptions options_;
};

class GpuMotionMask final : public MotionMaskStage {
 public:
  explicit GpuMotionMask(gpu::Context& context, MotionMaskOptions options = {}, std::uint32_t workgroup_size = 64);
  MotionMaskResult run(const cv::Mat& previous, const cv::Mat& current) override;
  // The last run's mask on the device, for the GPU stages that follow: uint words, byte k of
  // word w the mask of pixel 4w + k.
  gpu::Buffer& device_mask();

 private:
  MotionMaskOptions options_;
  gpu::Context& context_;
  gpu::ComputePipeline pipeline_, bits_pipeline_;
  std::optional<gpu::Buffer> previous_, current_, mask_, bits_;
};

struct PruneResult {
  PointCloud cloud;          // the points kept, with their normals and pixels
  std::vector<std::uint32_t> kept;  // indices into the input
  std::size_t removed = 0;
  double wall_ms = 0.0;
};

// Keeps the points whose pixel is moving (mask != 0). The cloud must have pixels.
PruneResult prune_by_mask(const PointCloud& cloud, const cv::Mat& mask);

}  // namespace sb
