// Parity of the GPU SGM (reconstruction/sgm_gpu.cpp) with its CPU reference: on the Middlebury
// pairs (and both against the truth beside OpenCV SGBM), and on a synthetic frame of the rig,
// rectification and cloud included.
#include <gtest/gtest.h>

#include <unistd.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "capture/shot.h"
#include "middlebury.h"
#include "pipeline/parity.h"
#include "reconstruction/device_cloud.h"
#include "reconstruction/motion_mask.h"
#include "reconstruction/sgm.h"
#include "runtime/context.h"
#include "runtime_gpu_test.h"
#include "synth/synthesize.h"

namespace sb {
namespace {

namespace fs = std::filesystem;
using SgmGpu = gpu::testing::GpuTest;
using testing::MiddleburyPair;

void expect_parity(const DisparityComparison& p) {
  std::cout << "sgm parity: " << p.differing << " of " << p.compared
            << " pixels differ in integer disparity or validity; largest difference " << p.largest_px << " px\n";
  EXPECT_GT(p.compared, 0u);
  EXPECT_TRUE(parity::kStereoDisparity.within(0, p.share()));
  EXPECT_TRUE(parity::kStereoDisparityOff.within(0, p.largest_px)) << p.largest_px;
}

// A rig whose rectification is the identity: the Middlebury pairs are rectified already.
StereoCalibration identity_calibration(cv::Size size) {
  StereoCalibration c;
  c.image_width = size.width;
  c.image_height = size.height;
  c.K0 << 1000, 0, size.width / 2.0, 0, 1000, size.height / 2.0, 0, 0, 1;
  c.K1 = c.K0;
  c.T = Vec3(-0.1, 0, 0);
  return c;
}

StereoRectification identity_rectification(const StereoCalibration& c) {
  StereoRectification r;
  const cv::Size size(c.image_width, c.image_height);
  r.map0x.create(size, CV_32FC1);
  r.map0y.create(size, CV_32FC1);
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      r.map0x.at<float>(v, u) = static_cast<float>(u);
      r.map0y.at<float>(v, u) = static_cast<float>(v);
    }
  r.map1x = r.map0x.clone();
  r.map1y = r.map0y.clone();
  const double f = c.K0(0, 0), cx = c.K0(0, 2), cy = c.K0(1, 2), b = -c.T.x();
  r.R0 = cv::Mat::eye(3, 3, CV_64F);
  r.P0 = (cv::Mat_<double>(3, 4) << f, 0, cx, 0, 0, f, cy, 0, 0, 0, 1, 0);
  r.P1 = (cv::Mat_<double>(3, 4) << f, 0, cx, -f * b, 0, f, cy, 0, 0, 0, 1, 0);
  r.Q = (cv::Mat_<double>(4, 4) << 1, 0, 0, -cx, 0, 1, 0, -cy, 0, 0, 0, f, 0, 0, 1 / b, 0);
  r.focal_px = f;
  r.baseline_m = b;
  return r;
}

// The Middlebury pairs' depth: no clip, their window of disparities over `rect` (empty: all).
StereoOptions unclipped() {
  StereoOptions options;
  options.clip_to_depth_range = false;
  return options;
}
StereoRegion middlebury_window(cv::Rect rect = {}) {
  StereoRegion region;
  region.rect = rect;
  region.min_disparity = 0;
  region.num_disparities = MiddleburyPair::kDisparities;
  return region;
}

// Parity on both pairs, and the GPU's bad-pixel rate within 2 points of OpenCV SGBM's.
TEST_F(SgmGpu, MiddleburyMatchesTheCpuReferenceAndTheTruth) {
  for (const char* scene : {"cones", "teddy"}) {
    const auto pair = testing::load_middlebury(scene);
    if (!pair) return;
    const StereoCalibration calibration = identity_calibration(pair->left.size());
    const StereoRectification rectification = identity_rectification(calibration);
    const StereoRegion region = middlebury_window();
    GpuSgmStereo gpu_sgm(context(), rectification, calibration, unclipped(), {}, /*read_back_disparity=*/true);
    const StereoResult g = gpu_sgm.run(pair->left, pair->right, region);
    ASSERT_TRUE(g.ok) << g.failure;
    const cv::Mat cpu = sgm_disparity(pair->left, pair->right, region);
    expect_parity(compare_disparities(cpu, g.disparity));
    SgbmOptions sgbm;
    sgbm.num_disparities = MiddleburyPair::kDisparities;
    const testing::BadPixels opencv =
        testing::bad_pixels(*pair, compute_disparity(pair->left, pair->right, sgbm), "OpenCV SGBM");
    const testing::BadPixels ours = testing::bad_pixels(*pair, g.disparity, "GPU SGM");
    EXPECT_LE(ours.bad_rate, opencv.bad_rate + 0.02) << scene;
    std::cout << scene << ": gpu sgm " << g.wall_ms << " ms wall, " << g.gpu_ms.value_or(-1) << " ms on the device\n";
  }
}

// Both path counts (SgmOptions::paths), on a region of cones off the image's edges so that the
// diagonals enter at both of its sides.
TEST_F(SgmGpu, FourAndEightPathsMatchTheCpuReference) {
  const auto pair = testing::load_middlebury("cones");
  if (!pair) return;
  const StereoCalibration calibration = identity_calibration(pair->left.size());
  const StereoRectification rectification = identity_rectification(calibration);
  const StereoRegion region = middlebury_window(cv::Rect(120, 60, 200, 150));
  std::vector<cv::Mat> references;
  for (const std::uint32_t paths : {4u, 8u}) {
    SgmOptions sgm;
    sgm.paths = paths;
    GpuSgmStereo gpu_sgm(context(), rectification, calibration, unclipped(), sgm, /*read_back_disparity=*/true);
    const StereoResult g = gpu_sgm.run(pair->left, pair->right, region);
    ASSERT_TRUE(g.ok) << g.failure;
    references.push_back(sgm_disparity(pair->left, pair->right, region, sgm));
    expect_parity(compare_disparities(references.back(), g.disparity));
  }
  // The diagonals change the result: the test is not of one path count twice.
  const DisparityComparison four_eight = compare_disparities(references[0], references[1]);
  EXPECT_GT(four_eight.differing, four_eight.compared / 100) << four_eight.differing << " of " << four_eight.compared;
}

// The first `frames` frames of a synthetic shot of the rig.
struct SyntheticFrames {
  StereoCalibration calibration;
  std::vector<StereoPair> pairs;
};
SyntheticFrames synthetic_frames(const std::string& name, int frames) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  synth::SynthOptions o;
  o.frames = frames;
  o.samples_per_pixel = 1;
  synth::synthesize_shot(o, dir);
  const Shot shot = open_shot(dir);
  SyntheticFrames out{shot.calibration, {}};
  for (int f = 0; f < frames; ++f) out.pairs.push_back(read_stereo_pair(shot, f));
  fs::remove_all(dir);
  return out;
}

// A frame of the synthetic rig: rectification, matching and the cloud against the CPU stage.
TEST_F(SgmGpu, SyntheticFrameMatchesTheCpuStage) {
  const SyntheticFrames shot = synthetic_frames("sgm_gpu_shot", 1);
  const StereoPair& pair = shot.pairs[0];
  const StereoRectification rectification = make_rectification(shot.calibration);
  CpuSgmStereo cpu_sgm(rectification, shot.calibration);
  GpuSgmStereo gpu_sgm(context(), rectification, shot.calibration, {}, {}, /*read_back_disparity=*/true);
  // The stick's part of the image and depth band, as the pipeline's region would give.
  StereoRegion region;
  region.rect = cv::Rect(150, 100, 400, 400);
  region.min_disparity = -40;
  region.num_disparities = 96;
  const StereoResult c = cpu_sgm.run(pair.left, pair.right, region);
  const StereoResult g = gpu_sgm.run(pair.left, pair.right, region);
  ASSERT_TRUE(c.ok) << c.failure;
  ASSERT_TRUE(g.ok) << g.failure;
  expect_parity(compare_disparities(c.disparity, g.disparity));
  // The cloud: the GPU's points are its disparities reprojected (in float, against double).
  const StereoResult again = reproject_disparity(rectification, shot.calibration, g.disparity);
  ASSERT_EQ(again.cloud.size(), g.cloud.size());
  double largest_mm = 0;
  std::size_t other_pixel = 0;
  for (std::size_t i = 0; i < g.cloud.size(); ++i) {
    largest_mm = std::max(largest_mm, 1000 * (g.cloud.points[i] - again.cloud.points[i]).norm());
    if (!(g.cloud.pixels[i] == again.cloud.pixels[i])) ++other_pixel;
  }
  std::cout << "sgm cloud: " << g.cloud.size() << " points (cpu " << c.cloud.size() << "), largest difference "
            << largest_mm << " mm, " << other_pixel << " on another pixel; cpu " << c.wall_ms << " ms, gpu "
            << g.wall_ms << " ms wall, " << g.gpu_ms.value_or(-1) << " ms on the device\n";
  EXPECT_TRUE(parity::kStereoPoints.within(0, largest_mm));
  EXPECT_TRUE(parity::kStereoPixels.within(0, static_cast<double>(other_pixel) / static_cast<double>(g.cloud.size())));
  EXPECT_GT(g.cloud.size(), 1000u);
}

// The gpu backend's stereo: gated by the GPU motion mask, the cloud is the one prune_by_mask
// keeps of the whole cloud, point for point, and it is left on the device as ICP reads it.
TEST_F(SgmGpu, MovingCloudIsTheMaskedCloudAndStaysOnTheDevice) {
  const SyntheticFrames shot = synthetic_frames("sgm_gpu_moving", 2);
  const StereoPair &before = shot.pairs[0], &pair = shot.pairs[1];
  const StereoRectification rectification = make_rectification(shot.calibration);
  GpuMotionMask motion(context());
  const MotionMaskResult mask = motion.run(before.left, pair.left);
  ASSERT_TRUE(mask.ok) << mask.failure;
  GpuSgmStereo gpu_sgm(context(), rectification, shot.calibration);
  StereoRegion region;
  region.rect = cv::Rect(150, 100, 400, 400);
  region.min_disparity = -40;
  region.num_disparities = 96;
  const StereoResult whole = gpu_sgm.run(pair.left, pair.right, region);
  ASSERT_TRUE(whole.ok) << whole.failure;
  const PruneResult expected = prune_by_mask(whole.cloud, mask.mask);
  ASSERT_GT(expected.cloud.size(), 1000u);
  ASSERT_LT(expected.cloud.size(), whole.cloud.size());

  DeviceCloud resident(context());
  const gpu::GpuCounters before_moving = context().counters();
  const StereoResult moving = gpu_sgm.run_moving(pair.left, pair.right, region, motion.device_mask(), resident);
  const gpu::GpuCounters cost = context().counters() - before_moving;
  ASSERT_TRUE(moving.ok) << moving.failure;
  EXPECT_EQ(moving.cloud.points, expected.cloud.points);
  EXPECT_EQ(moving.cloud.pixels, expected.cloud.pixels);
  EXPECT_EQ(moving.gated_points, whole.cloud.size() - expected.cloud.size());
  ASSERT_EQ(resident.size(), moving.cloud.size());
  const std::vector<double> on_device = resident.buffer().download<double>(4 * resident.size());
  std::size_t other = 0;
  for (std::size_t i = 0; i < resident.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (on_device[4 * i + static_cast<std::size_t>(k)] != moving.cloud.points[i][k]) ++other;
  EXPECT_EQ(other, 0u);
  // What comes back is the moving points (16 bytes each) and two counts, not the whole cloud.
  EXPECT_EQ(cost.bytes_down, 16 * moving.cloud.size() + 2 * sizeof(std::uint32_t));
  std::cout << "sgm moving cloud: " << moving.cloud.size() << " of " << whole.cloud.size() << " points, "
            << cost.bytes_down << " bytes down, " << cost.submissions << " submissions\n";
}

}  // namespace
}  // namespace sb
