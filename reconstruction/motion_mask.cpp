#include "reconstruction/motion_mask.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "geometry/stats.h"
#include "reconstruction/internal.h"

namespace sb {
namespace detail {

std::string check_motion_inputs(const cv::Mat& previous, const cv::Mat& current) {
  if (previous.empty() || current.empty()) return "motion mask: an image is missing";
  if (previous.type() != CV_8UC1 || current.type() != CV_8UC1) return "motion mask: images must be mono8";
  if (previous.size() != current.size()) return "motion mask: images differ in size";
  return {};
}

void finish_motion_result(MotionMaskResult& result, const MotionMaskOptions& options) {
  result.moving_pixels = static_cast<std::size_t>(cv::countNonZero(result.mask));
  const double fraction = static_cast<double>(result.moving_pixels) / static_cast<double>(std::max<std::size_t>(result.mask.total(), 1));
  result.ok = result.moving_pixels >= options.min_moving_pixels && fraction <= options.max_moving_fraction;
  if (result.moving_pixels < options.min_moving_pixels) {
    result.failure = "motion mask: all pixels static (" + std::to_string(result.moving_pixels) + " moving, fewer than " +
                     std::to_string(options.min_moving_pixels) + ")";
  } else if (!result.ok) {
    result.failure = "motion mask: " + std::to_string(static_cast<int>(std::lround(100 * fraction))) +
                     "% of the image changed since the neighbouring frame (more than " +
                     std::to_string(static_cast<int>(std::lround(100 * options.max_moving_fraction))) +
                     "%): the light or the exposure changed, or a camera moved";
  }
}

}  // namespace detail

using detail::Clock;

MotionMaskResult CpuMotionMask::run(const cv::Mat& previous, const cv::Mat& current) {
  const auto start = Clock::now();
  MotionMaskResult result;
  result.failure = detail::check_motion_inputs(previous, current);
  if (!result.failure.empty()) return result;
  const int r = static_cast<int>(options_.radius);
  cv::Mat diff, largest;
  cv::absdiff(previous, current, diff);
  // The largest difference in each pixel's window, the window cut off at the image's sides
  // (dilate's default border never wins a maximum).
  cv::dilate(diff, largest, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1)));
  cv::compare(largest, cv::Scalar(static_cast<double>(options_.threshold)), result.mask, cv::CMP_GT);
  detail::finish_motion_result(result, options_);
  result.wall_ms = ms_since(start);
  return result;
}

PruneResult prune_by_mask(const PointCloud& cloud, const cv::Mat& mask) {
  const auto start = Clock::now();
  if (!cloud.has_pixels() && !cloud.points.empty()) throw std::invalid_argument("prune_by_mask: the cloud has no pixels");
  PruneResult result;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Pixel& p = cloud.pixels[i];
    if (p.u < 0 || p.v < 0 || p.u >= mask.cols || p.v >= mask.rows || mask.at<std::uint8_t>(p.v, p.u) == 0) continue;
    result.kept.push_back(static_cast<std::uint32_t>(i));
    result.cloud.points.push_back(cloud.points[i]);
    result.cloud.pixels.push_back(p);
    if (cloud.has_normals()) result.cloud.normals.push_back(cloud.normals[i]);
  }
  result.removed = cloud.size() - result.kept.size();
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace sb
