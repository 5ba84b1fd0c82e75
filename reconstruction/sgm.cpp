#include "reconstruction/sgm.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "compute_shaders/sgm.h"
#include "geometry/stats.h"

namespace sb {

cv::Mat rectify_exact(const cv::Mat& image, const cv::Mat& map_x, const cv::Mat& map_y) {
  CV_Assert(image.type() == CV_8UC1 && map_x.type() == CV_32FC1 && map_y.type() == CV_32FC1 &&
            map_x.size() == map_y.size());
  constexpr int one = 1 << SGM_WEIGHT_BITS;
  cv::Mat out(map_x.size(), CV_8UC1);
  const auto at = [&](int x, int y) -> int {
    return x >= 0 && y >= 0 && x < image.cols && y < image.rows ? image.at<std::uint8_t>(y, x) : 0;
  };
  for (int v = 0; v < out.rows; ++v)
    for (int u = 0; u < out.cols; ++u) {
      const float sx = map_x.at<float>(v, u), sy = map_y.at<float>(v, u);
      const float fx0 = std::floor(sx), fy0 = std::floor(sy);
      // sx - floor(sx) and its multiple by 32 are exact in float: the weights are the shader's.
      const int wx = static_cast<int>(std::floor((sx - fx0) * one + 0.5f));
      const int wy = static_cast<int>(std::floor((sy - fy0) * one + 0.5f));
      const int x = static_cast<int>(fx0), y = static_cast<int>(fy0);
      const int sum = (one - wx) * (one - wy) * at(x, y) + wx * (one - wy) * at(x + 1, y) +
                      (one - wx) * wy * at(x, y + 1) + wx * wy * at(x + 1, y + 1);
      out.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>((sum + (1 << (2 * SGM_WEIGHT_BITS - 1))) >> (2 * SGM_WEIGHT_BITS));
    }
  return out;
}

namespace {

// 5x5 census: each neighbour against the centre, 24 bits. The shaft is 8 to 10 px across, so a
// wider window straddles both its edges.
std::vector<std::uint32_t> census(const cv::Mat& image) {
  std::vector<std::uint32_t> out(image.total());
  const auto at = [&](int x, int y) {
    return image.at<std::uint8_t>(std::clamp(y, 0, image.rows - 1), std::clamp(x, 0, image.cols - 1));
  };
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      std::uint32_t bits = 0, bit = 0;
      const std::uint8_t centre = at(x, y);
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          if (dx == 0 && dy == 0) continue;
          if (at(x + dx, y + dy) > centre) bits |= 1u << bit;
          ++bit;
        }
      out[static_cast<std::size_t>(y) * image.cols + x] = bits;
    }
  return out;
}

constexpr std::int32_t kInvalid = std::numeric_limits<std::int32_t>::min();

}  // namespace

SgmGeometry SgmGeometry::of(const StereoRegion& region, cv::Size size) {
  if (!region.has_window()) throw std::invalid_argument("sgm: the region has no disparity window");
  if (region.num_disparities > static_cast<int>(SGM_MAX_DISPARITIES))
    throw std::invalid_argument("sgm: " + std::to_string(region.num_disparities) + " disparities, at most " +
                                std::to_string(SGM_MAX_DISPARITIES));
  const cv::Rect rect = region.whole_image() ? cv::Rect({0, 0}, size) : region.rect & cv::Rect({0, 0}, size);
  SgmGeometry g;
  g.width = size.width;
  g.height = size.height;
  g.x0 = rect.x;
  g.y0 = rect.y;
  g.rw = rect.width;
  g.rh = rect.height;
  g.dmin = region.min_disparity;
  g.disparities = region.num_disparities;
  const int lo = std::max(0, g.x0 - (g.dmin + g.disparities - 1)), hi = std::min(g.width, g.x0 + g.rw - g.dmin);
  g.right_x0 = lo;
  g.right_w = std::max(0, hi - lo);
  return g;
}

SgmPathLines SgmPathLines::of(std::uint32_t path, int rw, int rh) {
  const int p = static_cast<int>(path);
  return {sgm_path_dx(p), sgm_path_dy(p), rw, rh, sgm_path_line_count(p, rw, rh), p};
}

std::pair<int, int> SgmPathLines::start(int line) const {
  return {sgm_line_start_x(path, rw, rh, line), sgm_line_start_y(path, rh, line)};
}

void check_sgm_options(const SgmOptions& o) {
  if (o.paths != 4 && o.paths != 8) throw std::invalid_argument("sgm: " + std::to_string(o.paths) + " paths, 4 or 8 wanted");
  // A path's cost is at most SGM_CENSUS_BITS + P2 over its minimum; the sums of all paths stay
  // within the 16 bits a sum has on the GPU.
  if (o.paths * (SGM_CENSUS_BITS + o.p2) >= 65536u) throw std::invalid_argument("sgm: P2 too large for 16-bit sums");
}

cv::Mat sgm_disparity(const cv::Mat& left_rectified, const cv::Mat& right_rectified, const StereoRegion& region,
                      const SgmOptions& o) {
  CV_Assert(left_rectified.type() == CV_8UC1 && right_rectified.type() == CV_8UC1 &&
            left_rectified.size() == right_rectified.size());
  const SgmGeometry g = SgmGeometry::of(region, left_rectified.size());
  cv::Mat out(left_rectified.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  if (g.rw <= 0 || g.rh <= 0) return out;
  const std::vector<std::uint32_t> census_left = census(left_rectified), census_right = census(right_rectified);
  const int D = g.disparities;
  const auto cost = [&](int x, int y, int k) -> std::uint32_t {
    const int xr = x - (g.dmin + k);
    if (xr < 0 || xr >= g.width) return SGM_CENSUS_BITS;
    const std::size_t row = static_cast<std::size_t>(y) * g.width;
    return static_cast<std::uint32_t>(std::popcount(census_left[row + x] ^ census_right[row + xr]));
  };
  check_sgm_options(o);
  std::vector<std::uint32_t> sums(static_cast<std::size_t>(g.rw) * g.rh * D, 0);
  const auto sum_at = [&](int x, int y, int k) -> std::uint32_t& {
    return sums[(static_cast<std::size_t>(y - g.y0) * g.rw + (x - g.x0)) * D + k];
  };
  constexpr std::uint32_t kFar = std::numeric_limits<std::uint32_t>::max() / 2;
  std::vector<std::uint32_t> previous(D), current(D);
  for (std::uint32_t path = 0; path < o.paths; ++path) {
    const SgmPathLines lines = SgmPathLines::of(path, g.rw, g.rh);
    for (int line = 0; line < lines.count; ++line) {
      std::uint32_t previous_min = 0;
      auto [lx, ly] = lines.start(line);
      for (int step = 0; lx >= 0 && ly >= 0 && lx < g.rw && ly < g.rh; ++step, lx += lines.dx, ly += lines.dy) {
        const int x = g.x0 + lx, y = g.y0 + ly;
        std::uint32_t minimum = kFar;
        for (int k = 0; k < D; ++k) {
          std::uint32_t l = cost(x, y, k);
          if (step > 0) {
            const std::uint32_t below = k > 0 ? previous[k - 1] + o.p1 : kFar;
            const std::uint32_t above = k + 1 < D ? previous[k + 1] + o.p1 : kFar;
            l += std::min({previous[k], below, above, previous_min + o.p2}) - previous_min;
          }
          current[k] = l;
          minimum = std::min(minimum, l);
          sum_at(x, y, k) += l;
        }
        previous_min = minimum;
        std::swap(previous, current);
      }
    }
  }

  // Winner-take-all, left image: index, subpixel disparity.
  std::vector<std::int32_t> left_best(static_cast<std::size_t>(g.rw) * g.rh, kInvalid);
  std::vector<float> subpixel(left_best.size(), 0.0f);
  for (int y = g.y0; y < g.y0 + g.rh; ++y)
    for (int x = g.x0; x < g.x0 + g.rw; ++x) {
      int best = 0;
      for (int k = 1; k < D; ++k)
        if (sum_at(x, y, k) < sum_at(x, y, best)) best = k;
      const std::uint32_t best_sum = sum_at(x, y, best);
      std::uint32_t second = kFar;
      for (int k = 0; k < D; ++k)
        if (std::abs(k - best) > 1) second = std::min(second, sum_at(x, y, k));
      const int xr = x - (g.dmin + best);
      if (best == 0 || best == D - 1 || xr < 0 || xr >= g.width) continue;
      if (second != kFar && std::uint64_t{second} * (100 - o.uniqueness_percent) < std::uint64_t{best_sum} * 100) continue;
      const std::size_t i = static_cast<std::size_t>(y - g.y0) * g.rw + (x - g.x0);
      left_best[i] = best;
      const auto a = static_cast<std::int32_t>(sum_at(x, y, best - 1)), b = static_cast<std::int32_t>(best_sum),
                 c = static_cast<std::int32_t>(sum_at(x, y, best + 1));
      const std::int32_t denominator = 2 * (a + c - 2 * b);
      const float offset = denominator > 0 ? static_cast<float>(a - c) / static_cast<float>(denominator) : 0.0f;
      subpixel[i] = static_cast<float>(g.dmin + best) + offset;
    }
  // Right image: the best index of each right column among the left pixels that match it.
  std::vector<std::int32_t> right_best(static_cast<std::size_t>(g.right_w) * g.rh, kInvalid);
  for (int y = g.y0; y < g.y0 + g.rh; ++y)
    for (int xr = g.right_x0; xr < g.right_x0 + g.right_w; ++xr) {
      std::int32_t best = kInvalid;
      std::uint32_t best_sum = 0;
      for (int k = 0; k < D; ++k) {
        const int x = xr + g.dmin + k;
        if (x < g.x0 || x >= g.x0 + g.rw) continue;
        if (best == kInvalid || sum_at(x, y, k) < best_sum) {
          best = k;
          best_sum = sum_at(x, y, k);
        }
      }
      right_best[static_cast<std::size_t>(y - g.y0) * g.right_w + (xr - g.right_x0)] = best;
    }
  // Left-right check, then the median of the checked neighbours.
  const auto checked = [&](int x, int y) {
    const std::int32_t k = left_best[static_cast<std::size_t>(y - g.y0) * g.rw + (x - g.x0)];
    if (k == kInvalid) return false;
    const int xr = x - (g.dmin + k);
    if (xr < g.right_x0 || xr >= g.right_x0 + g.right_w) return false;
    const std::int32_t kr = right_best[static_cast<std::size_t>(y - g.y0) * g.right_w + (xr - g.right_x0)];
    return kr != kInvalid && static_cast<std::uint32_t>(std::abs(k - kr)) <= o.lr_max_diff;
  };
  for (int y = g.y0; y < g.y0 + g.rh; ++y)
    for (int x = g.x0; x < g.x0 + g.rw; ++x) {
      if (!checked(x, y)) continue;
      std::array<float, 9> values{};
      int n = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (!o.median && (dx != 0 || dy != 0)) continue;
          if (xx < g.x0 || yy < g.y0 || xx >= g.x0 + g.rw || yy >= g.y0 + g.rh || !checked(xx, yy)) continue;
          values[static_cast<std::size_t>(n++)] = subpixel[static_cast<std::size_t>(yy - g.y0) * g.rw + (xx - g.x0)];
        }
      std::sort(values.begin(), values.begin() + n);
      out.at<float>(y, x) = values[static_cast<std::size_t>((n - 1) / 2)];
    }
  return out;
}

DisparityComparison compare_disparities(const cv::Mat& reference, const cv::Mat& other) {
  CV_Assert(reference.type() == CV_32FC1 && other.type() == CV_32FC1 && reference.size() == other.size());
  DisparityComparison p;
  for (int v = 0; v < reference.rows; ++v)
    for (int u = 0; u < reference.cols; ++u) {
      const float a = reference.at<float>(v, u), b = other.at<float>(v, u);
      const bool a_valid = std::isfinite(a), b_valid = std::isfinite(b);
      if (!a_valid && !b_valid) continue;
      ++p.compared;
      if (a_valid != b_valid || std::lround(a) != std::lround(b)) ++p.differing;
      if (a_valid && b_valid) p.largest_px = std::max(p.largest_px, static_cast<double>(std::abs(a - b)));
    }
  return p;
}

StereoRegion resolve_region(const StereoRegion& region, const StereoRectification& rectification,
                            const StereoOptions& options, cv::Size image_size) {
  StereoRegion resolved = region;
  const cv::Rect image({0, 0}, image_size);
  resolved.rect = region.whole_image() ? image : region.rect & image;
  if (!resolved.has_window()) disparity_window(rectification, options, resolved.min_disparity, resolved.num_disparities);
  return resolved;
}

void check_sgm_window(const StereoRectification& rectification, const StereoOptions& options) {
  int min_disparity = 0, disparities = 0;
  disparity_window(rectification, options, min_disparity, disparities);
  if (disparities > static_cast<int>(SGM_MAX_DISPARITIES))
    throw std::invalid_argument("sgm: the depth range " + std::to_string(options.min_depth_m) + " to " +
                                std::to_string(options.max_depth_m) + " m needs " + std::to_string(disparities) +
                                " disparities on this rig, SGM matches at most " + std::to_string(SGM_MAX_DISPARITIES) +
                                ": narrow the depth range, or use OpenCV SGBM (--stereo sgbm)");
}

CpuSgmStereo::CpuSgmStereo(const StereoRectification& rectification, const StereoCalibration& calibration,
                           StereoOptions options, SgmOptions sgm)
    : rectification_(rectification), calibration_(calibration), options_(options), sgm_(sgm) {
  check_sgm_window(rectification, options);
}

StereoResult CpuSgmStereo::run(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region) {
  const auto start = std::chrono::steady_clock::now();
  if (const std::string problem = stereo_input_problem(calibration_, left, right); !problem.empty()) {
    StereoResult failed;
    failed.failure = problem;
    return failed;
  }
  const cv::Mat left_rect = rectify_exact(to_mono(left), rectification_.map0x, rectification_.map0y);
  const cv::Mat right_rect = rectify_exact(to_mono(right), rectification_.map1x, rectification_.map1y);
  const double rectify_ms = ms_since(start);
  const auto match_start = std::chrono::steady_clock::now();
  const StereoRegion resolved = resolve_region(region, rectification_, options_, left_rect.size());
  const cv::Mat disparity = sgm_disparity(left_rect, right_rect, resolved, sgm_);
  const double match_ms = ms_since(match_start);
  StereoResult result = reproject_disparity(rectification_, calibration_, disparity, options_);
  result.rect = resolved.rect;
  result.min_disparity = resolved.min_disparity;
  result.num_disparities = resolved.num_disparities;
  result.rectify_ms = rectify_ms;
  result.match_ms = match_ms;
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace sb
