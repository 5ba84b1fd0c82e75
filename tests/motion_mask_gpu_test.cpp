// Parity of the GPU motion mask with its CPU reference (reconstruction/motion_mask.h).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <iostream>

#include "pipeline/parity.h"
#include "reconstruction/motion_mask.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using MotionMaskGpu = gpu::testing::GpuTest;

// Two frames: noisy still background, a bright bar that moves 3 px.
std::pair<cv::Mat, cv::Mat> moving_bar_pair(int width, int height) {
  cv::Mat a(height, width, CV_8UC1), b;
  cv::RNG rng(7);
  rng.fill(a, cv::RNG::UNIFORM, 40, 60);
  b = a.clone();
  cv::Mat noise(height, width, CV_8UC1);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 5);
  b += noise;  // sensor noise below the threshold
  cv::line(a, {100, 50}, {500, 400}, cv::Scalar(200), 7);
  cv::line(b, {103, 50}, {503, 400}, cv::Scalar(200), 7);
  return {a, b};
}

// Motion mask: integer arithmetic on both sides, so the masks must be identical.
TEST_F(MotionMaskGpu, MatchesCpuBitForBit) {
  const auto [a, b] = moving_bar_pair(671, 607);  // odd sizes: the last word is partial
  CpuMotionMask cpu;
  GpuMotionMask gpu_mask(context());
  const MotionMaskResult c = cpu.run(a, b), g = gpu_mask.run(a, b);
  ASSERT_TRUE(c.ok) << c.failure;
  ASSERT_TRUE(g.ok) << g.failure;
  EXPECT_TRUE(parity::kMotionMask.within(0, cv::countNonZero(c.mask != g.mask)));
  EXPECT_EQ(c.moving_pixels, g.moving_pixels);
  EXPECT_GT(c.moving_pixels, 3000u);
  std::cout << "motion mask 671x607: cpu " << c.wall_ms << " ms, gpu " << g.wall_ms << " ms wall ("
            << g.gpu_ms.value_or(-1) << " ms dispatch), moving " << g.moving_pixels << "\n";
  // All static: the frame fails with the reason.
  const MotionMaskResult still = gpu_mask.run(a, a);
  EXPECT_FALSE(still.ok);
  EXPECT_NE(still.failure.find("static"), std::string::npos) << still.failure;
}

}  // namespace
}  // namespace sb
