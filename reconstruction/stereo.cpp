#include "reconstruction/stereo.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "geometry/stats.h"

namespace sb {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

cv::Mat to_mono(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

cv::Mat compute_disparity(const cv::Mat& left_rectified, const cv::Mat& right_rectified, const SgbmOptions& o) {
  // SGBM matches columns [max(0, min + num), cols + min(0, min)); with fewer than half a block
  // of them, OpenCV 4.6 reads and writes outside its buffers (it crashed on a wide baseline's
  // first frame): nothing can be matched there, so nothing is.
  const int matchable = left_rectified.cols + std::min(0, o.min_disparity) - std::max(0, o.min_disparity + o.num_disparities);
  if (matchable <= o.block_size / 2)
    return cv::Mat(left_rectified.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const int area = o.block_size * o.block_size;
  cv::Ptr<cv::StereoSGBM> sgbm =
      cv::StereoSGBM::create(o.min_disparity, o.num_disparities, o.block_size, o.p1_factor * area, o.p2_factor * area,
                             o.disp12_max_diff, o.pre_filter_cap, o.uniqueness_ratio, o.speckle_window_size,
                             o.speckle_range, cv::StereoSGBM::MODE_SGBM_3WAY);
  cv::Mat fixed;
  sgbm->compute(to_mono(left_rectified), to_mono(right_rectified), fixed);
  cv::Mat disparity;
  fixed.convertTo(disparity, CV_32F, 1.0 / 16.0);
  // SGBM marks invalid pixels with (min_disparity - 1) * 16.
  const float invalid = static_cast<float>(o.min_disparity - 1);
  disparity.setTo(std::numeric_limits<float>::quiet_NaN(), disparity <= invalid + 0.5f);
  return disparity;
}

StereoRectification make_rectification(const StereoCalibration& c) {
  StereoRectification r;
  cv::Mat K0, K1, R, T;
  cv::eigen2cv(c.K0, K0);
  cv::eigen2cv(c.K1, K1);
  cv::eigen2cv(c.R, R);
  cv::eigen2cv(Eigen::Matrix<double, 3, 1>(c.T), T);
  const cv::Size size(c.image_width, c.image_height);
  cv::Mat R1;
  // No CALIB_ZERO_DISPARITY: each rectified view keeps its own principal point, so converging
  // cameras keep the stick near zero disparity and SGBM's invalid left border stays narrow.
  cv::stereoRectify(K0, c.D0, K1, c.D1, size, R, T, r.R0, R1, r.P0, r.P1, r.Q, 0, -1, size);
  if (std::abs(r.P1.at<double>(1, 3)) > std::abs(r.P1.at<double>(0, 3))) {
    throw std::invalid_argument("stereo: the cameras are stacked vertically; only horizontal rigs are supported");
  }
  r.focal_px = r.P0.at<double>(0, 0);
  r.baseline_m = -r.P1.at<double>(0, 3) / r.P1.at<double>(0, 0);
  cv::initUndistortRectifyMap(K0, c.D0, r.R0, r.P0, size, CV_32FC1, r.map0x, r.map0y);
  cv::initUndistortRectifyMap(K1, c.D1, R1, r.P1, size, CV_32FC1, r.map1x, r.map1y);
  return r;
}

void disparity_window(const StereoRectification& r, const StereoOptions& o, int& min_disparity, int& num_disparities) {
  // x_left - x_right = f B / Z + (cx0 - cx1) in the rectified pair.
  const double shift = r.P0.at<double>(0, 2) - r.P1.at<double>(0, 2);
  const double near_d = r.focal_px * std::abs(r.baseline_m) / o.min_depth_m + shift;
  const double far_d = r.focal_px * std::abs(r.baseline_m) / o.max_depth_m + shift;
  const double lo = std::min(near_d, far_d), hi = std::max(near_d, far_d);
  min_disparity = static_cast<int>(std::floor(lo));
  num_disparities = std::max(16, static_cast<int>(std::ceil((hi - min_disparity + 1) / 16.0)) * 16);
}

StereoResult reproject_disparity(const StereoRectification& r, const StereoCalibration& c, const cv::Mat& disparity,
                                 const StereoOptions& o) {
  const auto start = Clock::now();
  StereoResult result;
  result.disparity = disparity;
  if (disparity.empty() || disparity.type() != CV_32F) {
    result.failure = "no disparity map (empty or not CV_32F)";
    return result;
  }
  Eigen::Matrix3d R0;
  cv::cv2eigen(r.R0, R0);
  Eigen::Matrix4d Q;
  cv::cv2eigen(r.Q, Q);
  const Eigen::Matrix3d rect_to_cam0 = R0.transpose();
  // Only the valid disparities, each once: a full-size reprojection and a projection of every
  // point back through camera 0 would be most of stereo's time. Counted first, so that the
  // cloud (100k points and more) is allocated once instead of grown.
  std::size_t finite = 0;
  for (int v = 0; v < disparity.rows; ++v) {
    const float* d = disparity.ptr<float>(v);
    for (int u = 0; u < disparity.cols; ++u) finite += std::isfinite(d[u]);
  }
  result.cloud.points.reserve(finite);
  result.cloud.pixels.reserve(finite);
  for (int v = 0; v < disparity.rows; ++v) {
    const float* d = disparity.ptr<float>(v);
    for (int u = 0; u < disparity.cols; ++u) {
      if (!std::isfinite(d[u])) {
        ++result.dropped_non_finite;
        continue;
      }
      ++result.valid_disparities;
      const Eigen::Vector4d x = Q * Eigen::Vector4d(u, v, d[u], 1.0);
      const Vec3 rectified = x.head<3>() / x.w();
      if (!rectified.allFinite() || rectified.z() <= 0) {
        ++result.dropped_non_finite;
        continue;
      }
      const Vec3 cam0 = rect_to_cam0 * rectified;
      if (o.clip_to_depth_range && (cam0.z() < o.min_depth_m || cam0.z() > o.max_depth_m)) {
        ++result.dropped_out_of_range;
        continue;
      }
      result.cloud.points.push_back(cam0);
      // The left-image pixel: the one the rectification sampled this pixel from, rounded.
      const int su = static_cast<int>(std::floor(r.map0x.at<float>(v, u) + 0.5f));
      const int sv = static_cast<int>(std::floor(r.map0y.at<float>(v, u) + 0.5f));
      result.cloud.pixels.push_back({std::clamp(su, 0, c.image_width - 1), std::clamp(sv, 0, c.image_height - 1)});
    }
  }
  result.ok = !result.cloud.points.empty();
  if (!result.ok) result.failure = "stereo: no valid disparity in the depth range";
  result.reproject_ms = ms_since(start);
  result.wall_ms = result.reproject_ms;
  return result;
}

cv::Point2d rectified_left_pixel(const StereoRectification& r, const Vec3& point) {
  const cv::Matx33d R0(r.R0);
  const cv::Matx34d P0(r.P0);
  const cv::Vec3d x = R0 * cv::Vec3d(point.x(), point.y(), point.z());
  const cv::Vec3d h = P0 * cv::Vec4d(x[0], x[1], x[2], 1.0);
  return {h[0] / h[2], h[1] / h[2]};
}

StereoRegion stereo_region(const StereoRectification& r, const StereoOptions& stereo, const cv::Mat& motion_mask,
                           const std::vector<Vec3>& last_shape, const StereoRegionOptions& o) {
  const cv::Rect image(0, 0, r.map0x.cols, r.map0x.rows);
  // The bounding rectangle of a dilation by a square is the bounding rectangle grown by its
  // half-width: no image is dilated.
  const auto grown = [](const cv::Rect& box, int by) {
    return cv::Rect(box.x - by, box.y - by, box.width + 2 * by, box.height + 2 * by);
  };
  cv::Rect covered;
  if (!motion_mask.empty()) {
    cv::Mat rectified;
    cv::remap(motion_mask, rectified, r.map0x, r.map0y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
    const int n = o.noise_px;
    cv::erode(rectified, rectified, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * n + 1, 2 * n + 1)));
    const cv::Rect moving = cv::boundingRect(rectified);
    // The erosion took noise_px off each side of what it kept.
    if (!moving.empty()) covered = grown(moving, n + o.dilation_px);
  }
  StereoRegion region;
  if (!last_shape.empty()) {
    const cv::Matx33d R0(r.R0);
    double nearest = std::numeric_limits<double>::infinity(), farthest = -nearest;
    double u0 = nearest, v0 = nearest, u1 = farthest, v1 = farthest;
    for (const Vec3& p : last_shape) {
      const double depth = (R0 * cv::Vec3d(p.x(), p.y(), p.z()))[2];
      nearest = std::min(nearest, depth);
      farthest = std::max(farthest, depth);
      if (depth <= 0) continue;
      const cv::Point2d q = rectified_left_pixel(r, p);
      u0 = std::min(u0, q.x), v0 = std::min(v0, q.y), u1 = std::max(u1, q.x), v1 = std::max(v1, q.y);
    }
    if (u0 <= u1) {
      // Clamped to just outside the image first: a vertex near the camera plane projects anywhere.
      const auto at = [](double x, int size) {
        return static_cast<int>(std::floor(std::clamp(x, -1.0, static_cast<double>(size))));
      };
      covered |= grown(cv::Rect(cv::Point(at(u0, image.width), at(v0, image.height)),
                                cv::Point(at(u1, image.width) + 1, at(v1, image.height) + 1)),
                       o.dilation_px);
    }
    StereoOptions band = stereo;
    band.min_depth_m = std::max(stereo.min_depth_m, nearest - o.depth_margin_m);
    band.max_depth_m = std::min(stereo.max_depth_m, farthest + o.depth_margin_m);
    // A shape outside the depth range leaves the full window.
    if (o.depth_band && band.min_depth_m < band.max_depth_m)
      disparity_window(r, band, region.min_disparity, region.num_disparities);
  }
  region.rect = covered & image;
  return region;
}

std::string stereo_input_problem(const StereoCalibration& c, const cv::Mat& left, const cv::Mat& right) {
  if (left.empty() || right.empty() || left.cols != c.image_width || left.rows != c.image_height ||
      right.size() != left.size())
    return "stereo: images missing or not at the calibration's size";
  const bool blank[2] = {is_blank(left), is_blank(right)};
  if (blank[0] || blank[1]) {
    const char* which = blank[0] && blank[1] ? "both images are" : blank[0] ? "camera 0's image is" : "camera 1's image is";
    return std::string("stereo: ") + which + " blank (every pixel the same): a capped lens, no light or a dead camera?";
  }
  if (cv::norm(left, right, cv::NORM_INF) == 0)
    return "stereo: the left and right images are identical (one camera's frame twice?)";
  return {};
}

StereoResult compute_stereo_cloud(const StereoRectification& r, const StereoCalibration& c, const cv::Mat& left,
                                  const cv::Mat& right, const StereoOptions& o, const StereoRegion& region) {
  const auto start = Clock::now();
  if (std::string problem = stereo_input_problem(c, left, right); !problem.empty()) {
    StereoResult failed;
    failed.failure = std::move(problem);
    return failed;
  }
  SgbmOptions sgbm = o.sgbm;
  if (region.has_window()) {
    sgbm.min_disparity = region.min_disparity;
    sgbm.num_disparities = (region.num_disparities + 15) / 16 * 16;  // SGBM takes multiples of 16
  } else {
    disparity_window(r, o, sgbm.min_disparity, sgbm.num_disparities);
  }
  const cv::Rect image(0, 0, left.cols, left.rows);
  const cv::Rect rect = region.whole_image() ? image : region.rect & image;
  if (rect.empty()) {
    StereoResult failed;
    failed.failure = "stereo: the region to match lies outside the image";
    return failed;
  }
  // SGBM leaves a crop's first (min + num) columns unmatched, and its last -min where min < 0:
  // the right image's match of a pixel lies that far to its left (or right).
  const int m = o.region_margin_px;
  const int left_reach = std::max(0, sgbm.min_disparity + sgbm.num_disparities);
  const int right_reach = std::max(0, -sgbm.min_disparity);
  const cv::Rect reach(cv::Point(rect.x - left_reach - m, rect.y - m),
                       cv::Point(rect.br().x + right_reach + m, rect.br().y + m));
  const cv::Rect crop = reach & image;
  // Remapping through the maps' crop rectifies the crop alone: each entry names its own pixel's source.
  cv::Mat left_rect, right_rect;
  cv::remap(to_mono(left), left_rect, r.map0x(crop), r.map0y(crop), cv::INTER_LINEAR);
  cv::remap(to_mono(right), right_rect, r.map1x(crop), r.map1y(crop), cv::INTER_LINEAR);
  // Where the reach runs past the image's side (a wide window: a long baseline, a near depth
  // bound), both crops are widened with their edge columns repeated, so that the pixels next to
  // the side are matched too instead of falling in SGBM's unmatched border; a match into the
  // repeated columns is flat there and fails the left-right check.
  const int pad_left = crop.x - reach.x, pad_right = reach.br().x - crop.br().x;
  if (pad_left > 0 || pad_right > 0) {
    cv::copyMakeBorder(left_rect, left_rect, 0, 0, pad_left, pad_right, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(right_rect, right_rect, 0, 0, pad_left, pad_right, cv::BORDER_REPLICATE);
  }
  const double rectify_ms = ms_since(start);
  const auto sgbm_start = Clock::now();
  const cv::Mat matched = compute_disparity(left_rect, right_rect, sgbm);
  // The matched pair starts at the reach's column and the crop's row; the region's part goes back.
  cv::Mat disparity(image.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  matched(rect - cv::Point(reach.x, crop.y)).copyTo(disparity(rect));
  const double match_ms = ms_since(sgbm_start);
  StereoResult result = reproject_disparity(r, c, disparity, o);
  result.rect = rect;
  result.min_disparity = sgbm.min_disparity;
  result.num_disparities = sgbm.num_disparities;
  result.rectify_ms = rectify_ms;
  result.match_ms = match_ms;
  result.wall_ms = ms_since(start);
  return result;
}

namespace {

// ORB features of the pair, rectified as cameras 0 and 1, matched (cross-checked) along the
// rows: how many lie on one row, and their disparities signed as f B / Z.
std::vector<double> row_disparities(const StereoRectification& r, const cv::Mat& left, const cv::Mat& right) {
  cv::Mat left_rect, right_rect;
  cv::remap(to_mono(left), left_rect, r.map0x, r.map0y, cv::INTER_LINEAR);
  cv::remap(to_mono(right), right_rect, r.map1x, r.map1y, cv::INTER_LINEAR);
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(2000);
  std::vector<cv::KeyPoint> kl, kr;
  cv::Mat dl, dr;
  orb->detectAndCompute(left_rect, cv::noArray(), kl, dl);
  orb->detectAndCompute(right_rect, cv::noArray(), kr, dr);
  std::vector<double> disparities;
  if (dl.empty() || dr.empty()) return disparities;
  std::vector<cv::DMatch> matches;
  cv::BFMatcher(cv::NORM_HAMMING, true).match(dl, dr, matches);
  const double shift = r.P0.at<double>(0, 2) - r.P1.at<double>(0, 2);
  const double sign = r.baseline_m >= 0 ? 1.0 : -1.0;
  for (const cv::DMatch& m : matches) {
    const cv::Point2f& a = kl[static_cast<std::size_t>(m.queryIdx)].pt;
    const cv::Point2f& b = kr[static_cast<std::size_t>(m.trainIdx)].pt;
    if (std::abs(a.y - b.y) <= 1.5f) disparities.push_back(sign * (a.x - b.x - shift));
  }
  return disparities;
}

}  // namespace

bool is_blank(const cv::Mat& image) {
  if (image.empty()) return false;
  double lo = 0, hi = 0;
  cv::minMaxLoc(image.reshape(1), &lo, &hi);
  return lo == hi;
}

StereoOrderCheck check_stereo_order(const StereoRectification& r, const cv::Mat& left, const cv::Mat& right) {
  StereoOrderCheck check;
  if (left.empty() || right.empty() || left.size() != right.size() || is_blank(left) || is_blank(right)) return check;
  if (cv::norm(left, right, cv::NORM_INF) == 0) {
    check.decided = true;
    check.problem = "the left and right images are identical (one camera's frames twice?)";
    return check;
  }
  // The calibration's rectification lines up the rows of the pair in its own order only:
  // swapped, few features match along a row (on a synthetic slap shot 22 against 123).
  const std::vector<double> given = row_disparities(r, left, right), other = row_disparities(r, right, left);
  check.matches = given.size();
  // Fewer, and a few chance matches on a row could decide: no verdict.
  constexpr std::size_t kMinMatches = 30;
  if (std::max(given.size(), other.size()) < kMinMatches) return check;
  check.decided = true;
  if (!given.empty()) check.median_disparity_px = median(given);
  const bool other_lines_up = other.size() >= kMinMatches && other.size() > 2 * given.size() && median(other) > 0;
  // Points in front of the rig have f B / Z > 0; a pixel of slack for features at infinity.
  const bool behind = given.size() >= kMinMatches && check.median_disparity_px < -1.0;
  if (other_lines_up || behind) {
    check.problem = "camera 0 and camera 1 look swapped: the calibration lines up " + std::to_string(other.size()) +
                    " features along the rows with the images exchanged against " + std::to_string(given.size()) +
                    " as given (median disparity " + std::to_string(check.median_disparity_px) +
                    " px, positive in front of the rig)";
  }
  return check;
}

StereoResult SgbmStereo::run(const cv::Mat& left, const cv::Mat& right, const StereoRegion& region) {
  return compute_stereo_cloud(rectification_, calibration_, left, right, options_, region);
}

}  // namespace sb
