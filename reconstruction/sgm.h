// Semi-global matching (Hirschmueller 2008) with a census cost, as the GPU backend's stereo:
// the CPU reference here (plain C++) and its GPU twin (sgm_gpu.cpp, compute_shaders/sgm_*.comp)
// compute the same function.
//   1. Rectification: bilinear, with the weights rounded to 1/32 pixel and integer sums, so the
//      grey levels are exact on both sides (0 outside the camera image, as cv::remap).
//   2. Census: each pixel of a 5x5 window against the centre (24 bits), replicated border; the
//      cost of a disparity is the Hamming distance, the most where the right pixel is off the
//      image.
//   3. Eight paths (left, right, down, up and the diagonals; or the first four) with penalties P1
//      and P2, summed.
//   4. Winner-take-all (ties to the smaller disparity); invalid at the window's edges (the true
//      disparity may lie outside) and where the next best outside +-1 is not `uniqueness`
//      percent worse; a parabola through the three sums for the subpixel part.
//   5. Left-right check on the integer disparities (the right image's from the same sums), then
//      a 3x3 median of the valid disparities.
// Everything up to the parabola is integer, so both sides give the same integer disparities.
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <optional>
#include <utility>

#include "reconstruction/stereo.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"

namespace sb {

class DeviceCloud;

struct SgmOptions {
  // Penalties on the Hamming cost (0 to 24). Low, for the shaft: 8 to 10 px across, its
  // disparity jumps from the background's on both sides, which a high P2 smooths away
  // (reconstruction/README.md, "Stereo", has the penalties measured).
  std::uint32_t p1 = 3;
  std::uint32_t p2 = 32;
  std::uint32_t uniqueness_percent = 10;  // as SGBM's uniquenessRatio
  std::uint32_t lr_max_diff = 1;          // as SGBM's disp12MaxDiff
  bool median = true;
  std::uint32_t paths = 8;  // 4 (left, right, down, up) or 8 (and the diagonals)
};
// Throws std::invalid_argument for a path count other than 4 or 8, or a P2 the 16-bit sums overflow on.
void check_sgm_options(const SgmOptions& options);

// The lines of one path (SGM_PATH_*) over a region rw x rh: `count` lines, each from start(line)
// in steps of (dx, dy) until it leaves the region. Every region pixel lies on exactly one. The
// geometry is compute_shaders/sgm.h's, which the shader runs too.
struct SgmPathLines {
  int dx = 0, dy = 0, rw = 0, rh = 0, count = 0, path = 0;
  static SgmPathLines of(std::uint32_t path, int rw, int rh);
  std::pair<int, int> start(int line) const;  // region coordinates
};

// Step 1 on its own: `image` mono8, maps CV_32F (StereoRectification's) of the output size.
cv::Mat rectify_exact(const cv::Mat& image, const cv::Mat& map_x, const cv::Mat& map_y);

// Where a region's matching reads and writes (compute_shaders/sgm.h's layouts): the rectangle
// [x0, x0 + rw) x [y0, y0 + rh), the window [dmin, dmin + disparities), and the right image's
// columns [right_x0, right_x0 + right_w) that the rectangle can match. Throws
// std::invalid_argument for a region without a window or with more than 256 disparities.
struct SgmGeometry {
  int width = 0, height = 0, x0 = 0, y0 = 0, rw = 0, rh = 0, dmin = 0, disparities = 0;
  int right_x0 = 0, right_w = 0;
  static SgmGeometry of(const StereoRegion& region, cv::Size image_size);
};

// Steps 2 to 5 on a rectified mono8 pair over `region`, which must have a window (at most 256
// disparities); an empty rectangle is the whole image. CV_32F at the image size, NaN outside
// the region and where a check failed.
cv::Mat sgm_disparity(const cv::Mat& left_rectified, const cv::Mat& right_rectified, const StereoRegion& region,
                      const SgmOptions& options = {});

// Two disparity maps (CV_32F, NaN where none) of the same pair, as the parity tests and
// `compare` measure them.
struct DisparityComparison {
  std::size_t compared = 0;   // pixels with a disparity on either side
  std::size_t differing = 0;  // ... without the same integer disparity on both
  double largest_px = 0;      // the largest difference where both have one
  double share() const { return compared ? static_cast<double>(differing) / static_cast<double>(compared) : 1.0; }
};
DisparityComparison compare_disparities(const cv::Mat& reference, const cv::Mat& other);

// The region as matching uses it: the rectangle clipped to the image (the whole image where
// empty) and the window of StereoOptions' depth range where the region has none.
// check_sgm_window throws std::invalid_argument where that window has more than 256.
StereoRegion resolve_region(const StereoRegion& region, const StereoRectification& rectification,
                            const StereoOptions& options, cv::Size image_size);
void check_sgm_window(const StereoRectification& rectification, const StereoOptions& options);

// The stereo stage on SGM, CPU reference: raw camera images in, the cloud out (as
// compute_stereo_cloud, with the same input checks).
class CpuSgmStereo final : public StereoStage {
 public:
  // Throws std::invalid_argument where the depth range needs more than 256 disparities.
  CpuSgmStereo(const StereoRectification& rectification, const StereoCalibration& calibration,
               StereoOptions options = {}, SgmOptions sgm = {});
  StereoResult run(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region = {}) override;
  std::string name() const override { return "sgm-cpu"; }

 private:
  const StereoRectification& rectification_;
  const StereoCalibration& calibration_;
  StereoOptions options_;
  SgmOptions sgm_;
};

// The GPU twin: one submission for rectification, matching and the cloud, and a read-back of
// the cloud (and of the disparity map where `read_back_disparity`: parity tests and compare).
// The maps and camera constants are uploaded once.
class GpuSgmStereo final : public StereoStage {
 public:
  GpuSgmStereo(gpu::Context& context, const StereoRectification& rectification, const StereoCalibration& calibration,
               StereoOptions options = {}, SgmOptions sgm = {}, bool read_back_disparity = false);
  ~GpuSgmStereo() override;
  StereoResult run(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region = {}) override;
  // The moving part of the cloud only, as prune_by_mask would keep it of run()'s, and those
  // points also left on the device in `resident` for the stages that follow there.
  // motion_mask: GpuMotionMask::device_mask() of this frame's left image. Needs shaderFloat64.
  StereoResult run_moving(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region,
                          gpu::Buffer& motion_mask, DeviceCloud& resident);
  std::string name() const override { return "sgm-gpu"; }

 private:
  StereoResult match(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region,
                     gpu::Buffer* motion_mask, DeviceCloud* resident);

  gpu::Context& context_;
  const StereoRectification& rectification_;
  const StereoCalibration& calibration_;
  StereoOptions options_;
  SgmOptions sgm_;
  bool read_back_disparity_;
  gpu::ComputePipeline image_, aggregate_, disparity_, cloud_;
  std::optional<gpu::ComputePipeline> resident_;  // made by the first run_moving
  gpu::Buffer maps_, camera_;
  std::optional<gpu::Buffer> raw_, rectified_, census_, sums_, left_best_, subpixel_, right_best_, disparity_map_,
      dense_, slots_, rows_, points_;
};

}  // namespace sb
