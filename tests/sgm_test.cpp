// The SGM CPU reference (reconstruction/sgm.h) against the truth: the Middlebury 2003 pairs,
// beside OpenCV SGBM in the same test, and a texture shifted by a known disparity.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>

#include "middlebury.h"
#include "reconstruction/sgm.h"

namespace sb {
namespace {

using testing::bad_pixels;
using testing::load_middlebury;
using testing::MiddleburyPair;

StereoRegion full_window() {
  StereoRegion region;
  region.min_disparity = 0;
  region.num_disparities = MiddleburyPair::kDisparities;
  return region;
}

// The bound: SGM's bad-pixel rate within 2 percentage points of SGBM's, same pixels.
TEST(Sgm, MiddleburyWithinTwoPointsOfSgbm) {
  for (const char* scene : {"cones", "teddy"}) {
    const auto pair = load_middlebury(scene);
    if (!pair) return;
    SgbmOptions sgbm;
    sgbm.num_disparities = MiddleburyPair::kDisparities;
    const testing::BadPixels opencv = bad_pixels(*pair, compute_disparity(pair->left, pair->right, sgbm), "OpenCV SGBM");
    const testing::BadPixels ours = bad_pixels(*pair, sgm_disparity(pair->left, pair->right, full_window()), "SGM");
    EXPECT_LE(ours.bad_rate, opencv.bad_rate + 0.02) << scene;
    // Not by invalidating: at most 10 points more of the pixels left without a disparity.
    EXPECT_LE(ours.invalid_rate, opencv.invalid_rate + 0.10) << scene;
    EXPECT_GT(ours.evaluated, 100000u);
  }
}

// A random texture and the same texture 17 px to the left: 17 wherever it can be seen.
TEST(Sgm, ShiftedTextureGivesItsDisparity) {
  cv::Mat texture(120, 200, CV_8UC1);
  cv::RNG(3).fill(texture, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(texture, texture, {3, 3}, 0.8);
  const cv::Mat left = texture(cv::Rect(20, 0, 160, 120)).clone(), right = texture(cv::Rect(37, 0, 160, 120)).clone();
  StereoRegion region;
  region.min_disparity = -8;
  region.num_disparities = 48;
  // left(x) = texture(x + 20) = right(x - 17): a disparity of 17; columns under 17 have no match.
  const cv::Mat d = sgm_disparity(left, right, region);
  int valid = 0, exact = 0;
  for (int v = 5; v < 115; ++v)
    for (int u = 22; u < 155; ++u) {
      if (!std::isfinite(d.at<float>(v, u))) continue;
      ++valid;
      if (std::abs(d.at<float>(v, u) - 17.0f) < 0.25f) ++exact;
    }
  EXPECT_GT(valid, 110 * 133 * 95 / 100);
  EXPECT_EQ(exact, valid);
}

// A region is matched only inside its rectangle; the rest is NaN.
TEST(Sgm, RegionLeavesTheRestWithoutDisparity) {
  const auto pair = load_middlebury("cones");
  if (!pair) return;
  StereoRegion region = full_window();
  region.rect = cv::Rect(200, 100, 120, 80);
  const cv::Mat d = sgm_disparity(pair->left, pair->right, region);
  cv::Mat outside = d.clone();
  outside(region.rect).setTo(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(cv::countNonZero(outside == outside), 0);  // NaN != NaN: no finite value outside
  EXPECT_GT(cv::countNonZero(d(region.rect) == d(region.rect)), region.rect.area() * 7 / 10);
  EXPECT_THROW(sgm_disparity(pair->left, pair->right, StereoRegion{}), std::invalid_argument);
}

// The exact rectification is OpenCV's bilinear remap up to its rounding.
// Each path's lines cover the region once: every pixel on exactly one line, each line starting
// where its predecessor would lie outside (so no path restarts inside the region).
TEST(Sgm, PathLinesCoverTheRegionOnce) {
  for (const auto& [rw, rh] : {std::pair{7, 4}, std::pair{3, 9}, std::pair{1, 5}, std::pair{6, 1}}) {
    for (std::uint32_t path = 0; path < 8; ++path) {
      const SgmPathLines lines = SgmPathLines::of(path, rw, rh);
      std::vector<int> visits(static_cast<std::size_t>(rw * rh), 0);
      for (int line = 0; line < lines.count; ++line) {
        auto [x, y] = lines.start(line);
        EXPECT_FALSE(x - lines.dx >= 0 && x - lines.dx < rw && y - lines.dy >= 0 && y - lines.dy < rh)
            << "path " << path << " line " << line << " starts inside the region";
        for (; x >= 0 && y >= 0 && x < rw && y < rh; x += lines.dx, y += lines.dy) ++visits[static_cast<std::size_t>(y * rw + x)];
      }
      for (std::size_t i = 0; i < visits.size(); ++i)
        EXPECT_EQ(visits[i], 1) << rw << "x" << rh << " path " << path << " pixel " << i;
    }
  }
  SgmOptions six;
  six.paths = 6;
  EXPECT_THROW(check_sgm_options(six), std::invalid_argument);
  SgmOptions overflowing;
  overflowing.p2 = 65536 / 8;
  EXPECT_THROW(check_sgm_options(overflowing), std::invalid_argument);
  EXPECT_NO_THROW(check_sgm_options({}));
}

TEST(Sgm, ExactRectificationIsBilinear) {
  const auto pair = load_middlebury("teddy");
  if (!pair) return;
  cv::Mat map_x(pair->left.size(), CV_32FC1), map_y(pair->left.size(), CV_32FC1);
  for (int v = 0; v < map_x.rows; ++v)
    for (int u = 0; u < map_x.cols; ++u) {
      map_x.at<float>(v, u) = 0.97f * static_cast<float>(u) + 3.3f + 0.002f * static_cast<float>(v);
      map_y.at<float>(v, u) = 1.01f * static_cast<float>(v) - 2.7f;
    }
  cv::Mat opencv;
  cv::remap(pair->left, opencv, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  const cv::Mat ours = rectify_exact(pair->left, map_x, map_y);
  const cv::Rect inside(8, 8, ours.cols - 16, ours.rows - 16);
  EXPECT_LE(cv::norm(ours(inside), opencv(inside), cv::NORM_INF), 1.0);
}

}  // namespace
}  // namespace sb
