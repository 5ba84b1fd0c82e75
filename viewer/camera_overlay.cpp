#include "viewer/camera_overlay.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace sb::viewer {

std::vector<cv::Point2d> project_to_camera(const std::vector<Vec3>& points, const StereoCalibration& calibration,
                                           int camera) {
  if (camera != 0 && camera != 1) throw std::invalid_argument("camera must be 0 or 1");
  const Eigen::Matrix3d rotation = camera == 0 ? Eigen::Matrix3d::Identity() : calibration.R;
  const Vec3 translation = camera == 0 ? Vec3::Zero() : calibration.T;
  cv::Mat K, R;
  cv::eigen2cv(camera == 0 ? calibration.K0 : calibration.K1, K);
  cv::eigen2cv(rotation, R);
  cv::Mat rvec;
  cv::Rodrigues(R, rvec);
  const cv::Mat tvec = (cv::Mat_<double>(3, 1) << translation.x(), translation.y(), translation.z());
  const std::vector<double>& D = camera == 0 ? calibration.D0 : calibration.D1;
  std::vector<cv::Point3d> object;
  object.reserve(points.size());
  for (const Vec3& p : points) object.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> out;
  if (object.empty()) return out;
  cv::projectPoints(object, rvec, tvec, K, D, out);
  // projectPoints mirrors points behind the camera into the image; mark them instead.
  for (std::size_t i = 0; i < points.size(); ++i) {
    if ((rotation * points[i] + translation).z() <= 0) {
      out[i] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    }
  }
  return out;
}

cv::Mat overlay_mesh(const cv::Mat& image, const DrawMesh& colours, const StereoCalibration& calibration, int camera,
                     const OverlayOptions& options) {
  cv::Mat bgr;
  if (image.channels() == 1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else {
    bgr = image.clone();
  }
  std::vector<Vec3> positions;
  positions.reserve(colours.vertices.size());
  for (const DrawVertex& v : colours.vertices) positions.emplace_back(v.position[0], v.position[1], v.position[2]);
  const std::vector<cv::Point2d> pixels = project_to_camera(positions, calibration, camera);
  cv::Mat fill = bgr.clone();
  cv::Mat mask = cv::Mat::zeros(bgr.size(), CV_8U);
  constexpr int kShift = 4;  // subpixel corners
  for (std::size_t t = 0; t + 2 < colours.indices.size(); t += 3) {
    std::array<cv::Point, 3> corners;
    std::array<float, 3> mean{0, 0, 0};
    bool ok = true;
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t v = colours.indices[t + c];
      if (v >= pixels.size() || !std::isfinite(pixels[v].x) || std::abs(pixels[v].x) > 1e5 || std::abs(pixels[v].y) > 1e5) {
        ok = false;
        break;
      }
      // fillConvexPoly treats integer corners as pixel centres; ours are continuous coordinates.
      corners[c] = cv::Point(static_cast<int>(std::lround((pixels[v].x - 0.5) * (1 << kShift))),
                             static_cast<int>(std::lround((pixels[v].y - 0.5) * (1 << kShift))));
      for (int k = 0; k < 3; ++k) mean[static_cast<std::size_t>(k)] += colours.vertices[v].colour[static_cast<std::size_t>(k)] / 3;
    }
    if (!ok) continue;
    const cv::Scalar colour(mean[2] * 255, mean[1] * 255, mean[0] * 255);
    cv::fillConvexPoly(fill, corners.data(), 3, colour, cv::LINE_8, kShift);
    cv::fillConvexPoly(mask, corners.data(), 3, cv::Scalar(255), cv::LINE_8, kShift);
  }
  cv::Mat blended;
  cv::addWeighted(fill, options.opacity, bgr, 1.0 - options.opacity, 0.0, blended);
  blended.copyTo(bgr, mask);
  return bgr;
}

}  // namespace sb::viewer
