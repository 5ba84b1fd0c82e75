// The CPU motion mask and the pruning by it (reconstruction/motion_mask.h) against masks worked
// out by hand: rectangles that move or change by a known amount on small images.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <iostream>

#include "reconstruction/motion_mask.h"

namespace sb {
namespace {

const cv::Rect kBar(40, 30, 20, 60);  // x, y, width, height in the previous frame
constexpr int kShift = 3;             // px to the right in the current frame

// A noisy still background and a bright bar that moves kShift px to the right. The noise of
// each frame is in [0, 6) grey levels, so the background changes by at most 5, well under the
// default threshold of 12. The bar (200) covers the noise in both frames, so the only pixels
// that change by more than the threshold are the kShift columns at either end of the bar.
std::pair<cv::Mat, cv::Mat> moving_bar_pair() {
  cv::RNG rng(11);
  cv::Mat background(120, 160, CV_8UC1), noise(120, 160, CV_8UC1);
  rng.fill(background, cv::RNG::UNIFORM, 40, 60);
  cv::Mat previous = background.clone(), current = background.clone();
  rng.fill(noise, cv::RNG::UNIFORM, 0, 6);
  previous += noise;
  rng.fill(noise, cv::RNG::UNIFORM, 0, 6);
  current += noise;
  cv::rectangle(previous, kBar, cv::Scalar(200), cv::FILLED);
  cv::rectangle(current, kBar + cv::Point(kShift, 0), cv::Scalar(200), cv::FILLED);
  return {previous, current};
}

// The mask by hand: the changed columns (kShift wide at the bar's left and right ends) widened
// by `radius` on every side.
cv::Mat expected_bar_mask(const cv::Size& size, int radius) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  const cv::Rect left(kBar.x, kBar.y, kShift, kBar.height), right(kBar.x + kBar.width, kBar.y, kShift, kBar.height);
  for (const cv::Rect& changed : {left, right}) {
    const cv::Rect grown(changed.x - radius, changed.y - radius, changed.width + 2 * radius,
                         changed.height + 2 * radius);
    mask(grown).setTo(255);
  }
  return mask;
}

MotionMaskOptions with_radius(std::uint32_t radius) {
  MotionMaskOptions options;
  options.radius = radius;
  return options;
}

// A constant frame and the same with a block changed by `delta` grey levels.
std::pair<cv::Mat, cv::Mat> changed_block_pair(const cv::Rect& block, int delta) {
  cv::Mat previous(100, 100, CV_8UC1, cv::Scalar(100)), current = previous.clone();
  current(block).setTo(cv::Scalar(100 + delta));
  return {previous, current};
}

// The moving bar is masked exactly within `radius` of the pixels that changed, for radii 0 to
// 3 (the default is 1): no pixel of the noisy background, nor of the bar's unchanged middle,
// and every pixel of the widened ends. Mask values are 255 or 0.
TEST(MotionMask, MasksTheMovingBarWithinItsRadiusAndNotTheNoise) {
  const auto [previous, current] = moving_bar_pair();
  // The background does change, by up to 5 grey levels, but nowhere by more than the threshold.
  cv::Mat background_change;
  cv::absdiff(previous, current, background_change);
  background_change(cv::Rect(kBar.x, 0, kBar.width + kShift, background_change.rows)).setTo(0);
  double largest = 0;
  cv::minMaxLoc(background_change, nullptr, &largest);
  ASSERT_EQ(largest, 5);
  for (std::uint32_t radius : {0u, 1u, 2u, 3u}) {
    const MotionMaskResult r = CpuMotionMask(with_radius(radius)).run(previous, current);
    ASSERT_TRUE(r.ok) << "radius " << radius << ": " << r.failure;
    const cv::Mat expected = expected_bar_mask(previous.size(), static_cast<int>(radius));
    EXPECT_EQ(cv::countNonZero(r.mask != expected), 0) << "radius " << radius;
    EXPECT_EQ(r.moving_pixels, static_cast<std::size_t>(cv::countNonZero(expected))) << "radius " << radius;
    EXPECT_EQ(cv::countNonZero((r.mask != 0) & (r.mask != 255)), 0) << "radius " << radius;
    std::cout << "radius " << radius << ": " << r.moving_pixels << " moving pixels, " << r.wall_ms << " ms\n";
  }
  // Pixels whose neighbourhood reaches past the image are handled: a change in the corner is
  // masked at the corner and `radius` beyond it, and nothing wraps to the far side.
  cv::Mat still(120, 160, CV_8UC1, cv::Scalar(50)), corner = still.clone();
  corner(cv::Rect(0, 0, 8, 8)).setTo(cv::Scalar(90));
  const MotionMaskResult r = CpuMotionMask(with_radius(2)).run(still, corner);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.moving_pixels, 100u);  // the 8 x 8 block grown to 10 x 10
  EXPECT_EQ(cv::countNonZero(r.mask(cv::Rect(0, 0, 10, 10))), 100);
}

// The threshold is strict: a change of exactly `threshold` grey levels is static, one more is
// moving, brighter or darker. Checked at the default threshold (12) and at another, radius 0
// so that the moving count is the block's 100 pixels exactly.
TEST(MotionMask, ThresholdIsStrict) {
  const cv::Rect block(30, 40, 10, 10);
  for (std::uint32_t threshold : {12u, 30u}) {
    MotionMaskOptions options = with_radius(0);
    options.threshold = threshold;
    CpuMotionMask stage(options);
    const int t = static_cast<int>(threshold);
    for (int sign : {1, -1}) {
      const auto [prev_at, cur_at] = changed_block_pair(block, sign * t);
      const MotionMaskResult at = stage.run(prev_at, cur_at);
      EXPECT_FALSE(at.ok) << "threshold " << threshold << ", change " << sign * t;
      EXPECT_EQ(at.moving_pixels, 0u) << "threshold " << threshold << ", change " << sign * t;
      const auto [prev_over, cur_over] = changed_block_pair(block, sign * (t + 1));
      const MotionMaskResult over = stage.run(prev_over, cur_over);
      EXPECT_TRUE(over.ok) << over.failure;
      EXPECT_EQ(over.moving_pixels, 100u) << "threshold " << threshold << ", change " << sign * (t + 1);
      EXPECT_EQ(cv::countNonZero(over.mask(block)), 100);
    }
  }
}

// Changes at the image's corners are widened by the radius inward and cut off at the sides.
TEST(MotionMask, ChangesAtTheSidesAreWidenedInwardOnly) {
  cv::Mat previous(100, 120, CV_8UC1, cv::Scalar(100)), current = previous.clone();
  current(cv::Rect(0, 0, 8, 8)).setTo(cv::Scalar(150));
  current(cv::Rect(112, 92, 8, 8)).setTo(cv::Scalar(50));
  const MotionMaskResult r = CpuMotionMask(with_radius(2)).run(previous, current);
  ASSERT_TRUE(r.ok) << r.failure;
  cv::Mat expected = cv::Mat::zeros(previous.size(), CV_8UC1);
  expected(cv::Rect(0, 0, 10, 10)).setTo(255);
  expected(cv::Rect(110, 90, 10, 10)).setTo(255);
  EXPECT_EQ(cv::countNonZero(r.mask != expected), 0);
  EXPECT_EQ(r.moving_pixels, 200u);
}

// Too few moving pixels fails as "static": identical frames, and a change one pixel short of
// min_moving_pixels (50); at 50 the frame passes.
TEST(MotionMask, StaticFramesFail) {
  const auto [previous, current] = moving_bar_pair();
  const MotionMaskResult still = CpuMotionMask().run(previous, previous);
  EXPECT_FALSE(still.ok);
  EXPECT_EQ(still.moving_pixels, 0u);
  EXPECT_NE(still.failure.find("static"), std::string::npos) << still.failure;
  CpuMotionMask stage(with_radius(0));
  const auto [prev49, cur49] = changed_block_pair(cv::Rect(10, 10, 7, 7), 40);
  const MotionMaskResult few = stage.run(prev49, cur49);
  EXPECT_FALSE(few.ok);
  EXPECT_EQ(few.moving_pixels, 49u);
  EXPECT_NE(few.failure.find("static"), std::string::npos) << few.failure;
  const auto [prev50, cur50] = changed_block_pair(cv::Rect(10, 10, 5, 10), 40);
  const MotionMaskResult enough = stage.run(prev50, cur50);
  EXPECT_TRUE(enough.ok) << enough.failure;
  EXPECT_EQ(enough.moving_pixels, 50u);
  std::cout << "static: " << still.failure << " | " << few.failure << "\n";
}

// More than max_moving_fraction (0.6) of the image moving fails, naming the limit: 60 of 100
// rows changed passes (the limit is inclusive), 61 fail, and so does a change of exposure over
// the whole frame.
TEST(MotionMask, MostlyChangingFramesFail) {
  CpuMotionMask stage(with_radius(0));
  const auto [prev60, cur60] = changed_block_pair(cv::Rect(0, 0, 100, 60), 40);
  const MotionMaskResult at_limit = stage.run(prev60, cur60);
  EXPECT_TRUE(at_limit.ok) << at_limit.failure;
  EXPECT_EQ(at_limit.moving_pixels, 6000u);
  const auto [prev61, cur61] = changed_block_pair(cv::Rect(0, 0, 100, 61), 40);
  const MotionMaskResult over = stage.run(prev61, cur61);
  EXPECT_FALSE(over.ok);
  EXPECT_EQ(over.moving_pixels, 6100u);
  EXPECT_NE(over.failure.find("61%"), std::string::npos) << over.failure;
  EXPECT_NE(over.failure.find("more than 60%"), std::string::npos) << over.failure;
  const auto [previous, current] = moving_bar_pair();
  const cv::Mat brighter = current + cv::Scalar(30);
  const MotionMaskResult exposure = CpuMotionMask().run(previous, brighter);
  EXPECT_FALSE(exposure.ok);
  EXPECT_NE(exposure.failure.find("100%"), std::string::npos) << exposure.failure;
  std::cout << "moving fraction: " << over.failure << "\n";
}

// Images that cannot be compared fail with the reason and no mask.
TEST(MotionMask, UnusableInputsFailWithAReason) {
  const auto [previous, current] = moving_bar_pair();
  CpuMotionMask stage;
  const cv::Mat wider(previous.rows, previous.cols + 1, CV_8UC1, cv::Scalar(50));
  const MotionMaskResult size = stage.run(previous, wider);
  EXPECT_FALSE(size.ok);
  EXPECT_TRUE(size.mask.empty());
  EXPECT_NE(size.failure.find("differ in size"), std::string::npos) << size.failure;
  cv::Mat colour;
  cv::cvtColor(current, colour, cv::COLOR_GRAY2BGR);
  const MotionMaskResult mono = stage.run(previous, colour);
  EXPECT_FALSE(mono.ok);
  EXPECT_NE(mono.failure.find("mono8"), std::string::npos) << mono.failure;
  const MotionMaskResult missing = stage.run(cv::Mat(), current);
  EXPECT_FALSE(missing.ok);
  EXPECT_NE(missing.failure.find("missing"), std::string::npos) << missing.failure;
}

// Pruning by the bar's mask keeps exactly the points on moving pixels, in order, with their
// indices, normals and pixels; points whose pixel is outside the image are dropped.
TEST(MotionMask, PruneKeepsThePointsOnMovingPixels) {
  const auto [previous, current] = moving_bar_pair();
  const MotionMaskResult m = CpuMotionMask().run(previous, current);
  ASSERT_TRUE(m.ok) << m.failure;
  PointCloud cloud;
  std::vector<std::uint32_t> expected;
  const auto add = [&](int u, int v) {
    const auto i = static_cast<double>(cloud.size());
    cloud.points.push_back(Vec3(i, 2 * i, 3 * i));
    cloud.normals.push_back(Vec3(0, 0, i));
    cloud.pixels.push_back({u, v});
  };
  for (int v = 0; v < m.mask.rows; v += 2)
    for (int u = 0; u < m.mask.cols; u += 3) {
      if (m.mask.at<std::uint8_t>(v, u) != 0) expected.push_back(static_cast<std::uint32_t>(cloud.size()));
      add(u, v);
    }
  for (const Pixel& outside : {Pixel{-1, 40}, Pixel{42, -1}, Pixel{m.mask.cols, 40}, Pixel{42, m.mask.rows}})
    add(outside.u, outside.v);
  ASSERT_GT(expected.size(), 50u);  // the grid must sample the mask's moving pixels
  const PruneResult p = prune_by_mask(cloud, m.mask);
  EXPECT_EQ(p.kept, expected);
  EXPECT_EQ(p.removed, cloud.size() - expected.size());
  ASSERT_EQ(p.cloud.size(), p.kept.size());
  ASSERT_EQ(p.cloud.normals.size(), p.kept.size());
  ASSERT_EQ(p.cloud.pixels.size(), p.kept.size());
  for (std::size_t k = 0; k < p.kept.size(); ++k) {
    EXPECT_EQ(p.cloud.points[k], cloud.points[p.kept[k]]);
    EXPECT_EQ(p.cloud.normals[k], cloud.normals[p.kept[k]]);
    EXPECT_EQ(p.cloud.pixels[k], cloud.pixels[p.kept[k]]);
  }
  std::cout << "prune: kept " << p.kept.size() << " of " << cloud.size() << "\n";
  // Without normals none are made up; without pixels there is nothing to prune by.
  cloud.normals.clear();
  EXPECT_TRUE(prune_by_mask(cloud, m.mask).cloud.normals.empty());
  cloud.pixels.clear();
  EXPECT_THROW(prune_by_mask(cloud, m.mask), std::invalid_argument);
}

}  // namespace
}  // namespace sb
