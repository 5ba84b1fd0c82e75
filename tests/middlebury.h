// The Middlebury 2003 pairs (tests/data/stereo/middlebury-2003) and their bad-pixel rate: the
// share of non-occluded pixels whose disparity is more than 1 px off the truth. A pixel is
// occluded where the right view's truth, at the pixel the left truth points to, disagrees by
// more than 1 px (or is unknown): the pixel has no match to find.
#pragma once

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

namespace sb::testing {

struct MiddleburyPair {
  std::string scene;
  cv::Mat left, right;               // mono8
  cv::Mat truth_left, truth_right;   // 8-bit, disparity x4, 0 unknown
  static constexpr float kScale = 4.0f;
  static constexpr int kDisparities = 64;  // the quarter-size pairs reach about 60 px
};

inline std::optional<MiddleburyPair> load_middlebury(const std::string& scene) {
  const std::filesystem::path dir = std::filesystem::path(STICKBEND_TEST_DATA) / "stereo" / "middlebury-2003" / scene;
  MiddleburyPair p;
  p.scene = scene;
  p.left = cv::imread((dir / "im2.png").string(), cv::IMREAD_GRAYSCALE);
  p.right = cv::imread((dir / "im6.png").string(), cv::IMREAD_GRAYSCALE);
  p.truth_left = cv::imread((dir / "disp2.pgm").string(), cv::IMREAD_UNCHANGED);
  p.truth_right = cv::imread((dir / "disp6.pgm").string(), cv::IMREAD_UNCHANGED);
  if (p.left.empty() || p.right.empty() || p.truth_left.empty() || p.truth_right.empty()) {
    ADD_FAILURE() << "no Middlebury data at " << dir << " (tests/data/ of the checkout: see tests/data/README.md)";
    return std::nullopt;
  }
  return p;
}

struct BadPixels {
  double bad_rate = 0;        // > 1 px off, of the non-occluded pixels with a disparity
  double invalid_rate = 0;    // no disparity, of the non-occluded pixels
  double bad_or_invalid = 0;  // either, of the non-occluded pixels
  std::size_t evaluated = 0;  // non-occluded pixels with a known truth
};

// `disparity`: CV_32F, NaN where none.
inline BadPixels bad_pixels(const MiddleburyPair& p, const cv::Mat& disparity, const std::string& who) {
  std::size_t known = 0, valid = 0, bad = 0;
  for (int v = 0; v < disparity.rows; ++v)
    for (int u = 0; u < disparity.cols; ++u) {
      const int gt = p.truth_left.at<std::uint8_t>(v, u);
      if (gt == 0) continue;
      const float d = static_cast<float>(gt) / MiddleburyPair::kScale;
      const int ur = static_cast<int>(std::lround(static_cast<float>(u) - d));
      if (ur < 0) continue;
      const int gt_right = p.truth_right.at<std::uint8_t>(v, ur);
      if (gt_right == 0 || std::abs(static_cast<float>(gt_right) / MiddleburyPair::kScale - d) > 1.0f) continue;
      ++known;
      const float x = disparity.at<float>(v, u);
      if (!std::isfinite(x)) continue;
      ++valid;
      if (std::abs(x - d) > 1.0f) ++bad;
    }
  BadPixels b;
  b.evaluated = known;
  b.bad_rate = valid ? static_cast<double>(bad) / static_cast<double>(valid) : 1.0;
  b.invalid_rate = known ? static_cast<double>(known - valid) / static_cast<double>(known) : 1.0;
  b.bad_or_invalid = known ? static_cast<double>(bad + known - valid) / static_cast<double>(known) : 1.0;
  std::cout << p.scene << ", " << who << ": " << 100 * b.bad_rate << "% of the valid non-occluded pixels off by > 1 px, "
            << 100 * b.invalid_rate << "% invalid, " << 100 * b.bad_or_invalid << "% bad or invalid (" << known
            << " pixels)\n";
  return b;
}

}  // namespace sb::testing
