// Stereo stage: OpenCV SGBM (3-way) on the real Middlebury 2003 pairs against their ground
// truth, and the failure paths of reprojection (NaN disparities).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>

#include "reconstruction/stereo.h"

namespace sb {
namespace {

namespace fs = std::filesystem;

struct BadPixels {
  double bad_rate = 0;      // |d - gt| > 1 px among pixels with known truth and a valid disparity
  double bad_or_invalid = 0;  // ... counting invalid disparities as bad too
  double invalid_rate = 0;
};

BadPixels middlebury(const std::string& scene) {
  const fs::path dir = fs::path(STICKBEND_TEST_DATA) / "stereo" / "middlebury-2003" / scene;
  if (!fs::exists(dir)) {
    ADD_FAILURE() << "no Middlebury data at " << dir << " (tests/data/ of the checkout: see tests/data/README.md)";
    return {};
  }
  const cv::Mat left = cv::imread((dir / "im2.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread((dir / "im6.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat truth = cv::imread((dir / "disp2.pgm").string(), cv::IMREAD_UNCHANGED);
  EXPECT_FALSE(left.empty() || right.empty() || truth.empty()) << dir;
  if (left.empty() || right.empty() || truth.empty()) return {};
  SgbmOptions o;
  o.min_disparity = 0;
  o.num_disparities = 64;  // the 2003 quarter-size pairs reach about 60 px
  o.block_size = 5;
  const cv::Mat d = compute_disparity(left, right, o);
  std::size_t known = 0, valid = 0, bad = 0, invalid = 0;
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u) {
      const int gt = truth.at<std::uint8_t>(v, u);
      if (gt == 0) continue;
      ++known;
      const float x = d.at<float>(v, u);
      if (!std::isfinite(x)) {
        ++invalid;
        continue;
      }
      ++valid;
      if (std::abs(x - static_cast<float>(gt) / 4.0f) > 1.0f) ++bad;
    }
  BadPixels b;
  b.bad_rate = static_cast<double>(bad) / static_cast<double>(valid);
  b.bad_or_invalid = static_cast<double>(bad + invalid) / static_cast<double>(known);
  b.invalid_rate = static_cast<double>(invalid) / static_cast<double>(known);
  std::cout << scene << ": " << 100 * b.bad_rate << "% of valid pixels off by > 1 px, " << 100 * b.invalid_rate
            << "% invalid, " << 100 * b.bad_or_invalid << "% bad or invalid\n";
  return b;
}

// OpenCV's SGBM gets about 10% of cones wrong by more than 1 px; the bounds leave room for
// OpenCV versions, not for a broken stage (a wrong sign or scale gives > 80%).
TEST(Stereo, MiddleburyBadPixelRate) {
  const BadPixels cones = middlebury("cones");
  EXPECT_LT(cones.bad_rate, 0.09);
  EXPECT_LT(cones.bad_or_invalid, 0.27);
  const BadPixels teddy = middlebury("teddy");
  EXPECT_LT(teddy.bad_rate, 0.12);
  EXPECT_LT(teddy.bad_or_invalid, 0.30);
}

StereoCalibration toy_calibration() {
  StereoCalibration c;
  c.image_width = 64;
  c.image_height = 48;
  c.K0 << 100, 0, 32, 0, 100, 24, 0, 0, 1;
  c.K1 = c.K0;
  c.T = Vec3(-0.5, 0, 0);
  return c;
}

TEST(Stereo, NanDisparitiesAreDroppedOrFailTheFrame) {
  const StereoCalibration c = toy_calibration();
  const StereoRectification r = make_rectification(c);
  StereoOptions o;
  o.min_depth_m = 1;
  o.max_depth_m = 100;
  cv::Mat nan(48, 64, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const StereoResult all_nan = reproject_disparity(r, c, nan, o);
  EXPECT_FALSE(all_nan.ok);
  EXPECT_FALSE(all_nan.failure.empty());
  EXPECT_EQ(all_nan.dropped_non_finite, 64u * 48u);
  cv::Mat some = nan.clone();
  some(cv::Rect(10, 10, 5, 5)).setTo(10.0f);  // 10 px: Z = f B / d = 5 m
  some.at<float>(0, 0) = std::numeric_limits<float>::infinity();
  const StereoResult partial = reproject_disparity(r, c, some, o);
  ASSERT_TRUE(partial.ok) << partial.failure;
  EXPECT_EQ(partial.cloud.size(), 25u);
  EXPECT_EQ(partial.cloud.pixels.size(), 25u);
  for (const Vec3& p : partial.cloud.points) EXPECT_NEAR(p.z(), 5.0, 1e-3);
  // Missing images fail with the reason too.
  const StereoResult empty = compute_stereo_cloud(r, c, cv::Mat(), cv::Mat(), o);
  EXPECT_FALSE(empty.ok);
  EXPECT_FALSE(empty.failure.empty());
}

// A window as wide as most of the image (a long baseline, a near depth bound): SGBM leaves the
// first (min + num) columns of what it is given unmatched, so the pair is widened past the
// image's side before matching, and a pixel there whose match lies in the other image is
// matched. The toy rig's window over 1.8 to 4.5 m is 11 to 43 px on a 64 px image; a textured
// plane at 2.5 m (20 px). Before the widening no pixel left of column 43 had a disparity.
TEST(Stereo, PixelsNearTheImageSideAreMatchedUnderAWideWindow) {
  const StereoCalibration c = toy_calibration();
  const StereoRectification r = make_rectification(c);
  cv::Mat left(48, 64, CV_8U), right(48, 64, CV_8U);
  cv::RNG rng(5);
  rng.fill(left, cv::RNG::UNIFORM, 0, 256);
  rng.fill(right, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(left, left, cv::Size(3, 3), 0);
  left.colRange(20, 64).copyTo(right.colRange(0, 44));  // left x is right x - 20
  const StereoOptions o;
  int min_disparity = 0, num_disparities = 0;
  disparity_window(r, o, min_disparity, num_disparities);
  ASSERT_GT(min_disparity + num_disparities, 40);  // the unmatched border would reach column 40
  const StereoResult result = compute_stereo_cloud(r, c, left, right, o);
  ASSERT_TRUE(result.ok) << result.failure;
  int near_side = 0, right_there = 0;
  for (int v = 8; v < 40; ++v)
    for (int u = 24; u < 40; ++u) {
      ++near_side;
      const float d = result.disparity.at<float>(v, u);
      right_there += std::isfinite(d) && std::abs(d - 20.0f) < 1.0f;
    }
  std::cout << right_there << " of " << near_side << " pixels in columns 24 to 39 at the plane's disparity\n";
  EXPECT_GT(right_there, near_side * 8 / 10);

  // Given a pair narrower than the window, SGBM itself has nothing to match: no disparity (on
  // such a crop OpenCV 4.6 wrote outside its buffers and crashed).
  SgbmOptions wide;
  wide.num_disparities = 64;
  const cv::Mat none = compute_disparity(left.colRange(0, 40), right.colRange(0, 40), wide);
  EXPECT_EQ(cv::countNonZero(none == none), 0);  // NaN != NaN: no finite entry
}

// The region covers the mask's blob and the shape's projection, each dilated, not a lone noisy
// pixel's 3 x 3, and the window the shape's depth band with its margin; without a shape the
// window is the full one, and without anything to cover the image is whole.
TEST(Stereo, RegionCoversTheMaskAndTheShape) {
  const StereoCalibration c = toy_calibration();
  const StereoRectification r = make_rectification(c);
  StereoOptions o;
  o.min_depth_m = 1;
  o.max_depth_m = 100;
  cv::Mat mask(48, 64, CV_8U, cv::Scalar(0));
  const cv::Rect blob(40, 30, 8, 6);
  mask(blob).setTo(255);
  mask(cv::Rect(60, 2, 3, 3)).setTo(255);
  // A shaft 5 to 6 m away across the left half of the view.
  const std::vector<Vec3> shape = {{-0.9, -0.3, 5.0}, {-0.5, -0.2, 5.5}, {-0.2, -0.1, 6.0}};
  const StereoRegionOptions ro{.depth_band = true};
  const StereoRegion region = stereo_region(r, o, mask, shape, ro);
  ASSERT_FALSE(region.whole_image());
  // The toy rectification barely moves a pixel: the blob stays within the dilation's reach.
  const cv::Rect blob_grown(blob.x - ro.dilation_px + 1, blob.y - ro.dilation_px + 1,
                            blob.width + 2 * ro.dilation_px - 2, blob.height + 2 * ro.dilation_px - 2);
  EXPECT_EQ(region.rect & blob_grown, blob_grown & cv::Rect(0, 0, 64, 48)) << region.rect;
  for (const Vec3& x : shape) {
    const cv::Point2d q = rectified_left_pixel(r, x);
    EXPECT_TRUE(region.rect.contains(cv::Point(static_cast<int>(q.x), static_cast<int>(q.y)))) << q << region.rect;
  }
  EXPECT_LT(region.rect.area(), 64 * 48) << "the region leaves out what neither the mask nor the shape covers";
  EXPECT_FALSE(region.rect.contains(cv::Point(61, 3))) << region.rect;
  ASSERT_TRUE(region.has_window());
  EXPECT_EQ(region.num_disparities % 16, 0);
  const double shift = r.P0.at<double>(0, 2) - r.P1.at<double>(0, 2);
  for (const double z : {5.0 - ro.depth_margin_m, 6.0 + ro.depth_margin_m}) {
    const double disparity = r.focal_px * std::abs(r.baseline_m) / z + shift;
    EXPECT_GE(disparity, region.min_disparity) << z;
    EXPECT_LT(disparity, region.min_disparity + region.num_disparities) << z;
  }
  int full_min = 0, full_num = 0;
  disparity_window(r, o, full_min, full_num);
  EXPECT_LT(region.num_disparities, full_num);
  // The first frame of a track: the mask's rectangle, the full window.
  const StereoRegion first = stereo_region(r, o, mask, {}, ro);
  EXPECT_FALSE(first.has_window());
  EXPECT_TRUE(first.rect.contains(blob.tl()) && first.rect.contains(blob.br() - cv::Point(1, 1))) << first.rect;
  EXPECT_FALSE(first.rect.contains(cv::Point(61, 3))) << first.rect;
  EXPECT_TRUE(stereo_region(r, o, cv::Mat(48, 64, CV_8U, cv::Scalar(0)), {}, ro).whole_image());
}

}  // namespace
}  // namespace sb
