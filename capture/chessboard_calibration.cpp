#include "capture/chessboard_calibration.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <glob.h>

#include <cmath>

namespace sb {

namespace fs = std::filesystem;

std::vector<fs::path> glob_files(const std::string& pattern) {
  glob_t g{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<fs::path> files;
  if (rc == 0) {
    for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
  }
  ::globfree(&g);
  if (files.empty()) throw CalibrationError("no file matches '" + pattern + "'");
  return files;  // glob() sorts
}

namespace {

struct Detection {
  cv::Size size;
  bool found = false;
  std::vector<cv::Point2f> corners;
};

Detection detect(const fs::path& path, const ChessboardOptions& o) {
  const cv::Mat grey = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (grey.empty()) throw CalibrationError(path.string() + ": not a readable image");
  Detection d;
  d.size = grey.size();
  const cv::Size board(o.inner_cols, o.inner_rows);
  d.found = cv::findChessboardCorners(grey, board, d.corners,
                                      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (d.found) {
    const cv::Size half(o.subpixel_half_window, o.subpixel_half_window);
    cv::cornerSubPix(grey, d.corners, half, cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
  }
  return d;
}

}  // namespace

ChessboardCalibrationResult calibrate_chessboard(const std::vector<fs::path>& left,
                                                 const std::vector<fs::path>& right,
                                                 const ChessboardOptions& o) {
  if (left.size() != right.size()) {
    throw CalibrationError(std::to_string(left.size()) + " left images but " + std::to_string(right.size()) +
                           " right images: they must pair one to one (sorted by name)");
  }
  if (left.empty()) throw CalibrationError("no calibration images");
  if (o.inner_cols < 2 || o.inner_rows < 2 || !(o.square_m > 0)) {
    throw CalibrationError("the board needs at least 2x2 inner corners and a positive square size");
  }
  // Detection dominates the run time and every image is independent: spread it over the cores.
  const int n = static_cast<int>(left.size());
  std::vector<Detection> det(static_cast<std::size_t>(2 * n));
  std::vector<std::string> read_errors(det.size());
  cv::parallel_for_(cv::Range(0, 2 * n), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      const auto k = static_cast<std::size_t>(i);
      try {
        det[k] = detect(i < n ? left[k] : right[k - static_cast<std::size_t>(n)], o);
      } catch (const CalibrationError& e) {
        read_errors[k] = e.what();
      }
    }
  });
  for (const std::string& e : read_errors) {
    if (!e.empty()) throw CalibrationError(e);
  }

  ChessboardCalibrationResult result;
  const cv::Size image_size = det[0].size;
  std::vector<cv::Point3f> board;
  for (int r = 0; r < o.inner_rows; ++r) {
    for (int c = 0; c < o.inner_cols; ++c) {
      board.emplace_back(static_cast<float>(c * o.square_m), static_cast<float>(r * o.square_m), 0.f);
    }
  }
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points[2];
  std::vector<std::size_t> used_index;
  for (int i = 0; i < n; ++i) {
    const Detection& dl = det[static_cast<std::size_t>(i)];
    const Detection& dr = det[static_cast<std::size_t>(n + i)];
    CalibrationPair pair;
    pair.left = left[static_cast<std::size_t>(i)];
    pair.right = right[static_cast<std::size_t>(i)];
    for (const auto& [d, path] : {std::pair{&dl, &pair.left}, std::pair{&dr, &pair.right}}) {
      if (d->size != image_size) {
        throw CalibrationError(path->string() + ": image is " + std::to_string(d->size.width) + "x" +
                               std::to_string(d->size.height) + ", the first is " +
                               std::to_string(image_size.width) + "x" + std::to_string(image_size.height));
      }
    }
    if (!dl.found || !dr.found) {
      pair.rejected_because = !dl.found && !dr.found ? "board not found in either image"
                              : !dl.found            ? "board not found in the left image"
                                                     : "board not found in the right image";
    } else {
      pair.used = true;
      object_points.push_back(board);
      image_points[0].push_back(dl.corners);
      image_points[1].push_back(dr.corners);
      used_index.push_back(result.pairs.size());
    }
    result.pairs.push_back(std::move(pair));
  }
  result.pairs_used = static_cast<int>(used_index.size());
  // Three views is the least calibrateCamera accepts for a full pinhole + distortion model.
  if (result.pairs_used < 3) {
    throw CalibrationError("the " + std::to_string(o.inner_cols) + "x" + std::to_string(o.inner_rows) +
                           " board was found in both images of only " + std::to_string(result.pairs_used) +
                           " of " + std::to_string(n) + " pairs; at least 3 are needed (check --board)");
  }

  cv::Mat K[2], D[2];
  for (int cam = 0; cam < 2; ++cam) {
    std::vector<cv::Mat> rvecs, tvecs;
    result.mono_rms_px[cam] = cv::calibrateCamera(object_points, image_points[cam], image_size, K[cam], D[cam],
                                                  rvecs, tvecs);
  }
  // Intrinsics fixed: each camera's own views pin them better than the joint problem does.
  cv::Mat R, T, E, F, per_view;
  result.stereo_rms_px = cv::stereoCalibrate(object_points, image_points[0], image_points[1], K[0], D[0], K[1],
                                             D[1], image_size, R, T, E, F, per_view, cv::CALIB_FIX_INTRINSIC);
  for (std::size_t v = 0; v < used_index.size(); ++v) {
    const double e0 = per_view.at<double>(static_cast<int>(v), 0);
    const double e1 = per_view.at<double>(static_cast<int>(v), 1);
    result.pairs[used_index[v]].rms_px = std::sqrt(0.5 * (e0 * e0 + e1 * e1));
  }
  if (result.stereo_rms_px > o.warn_stereo_rms_px) {
    char line[160];
    std::snprintf(line, sizeof(line), "stereo RMS %.3f px exceeds %.2f px: check the board size, focus and sync",
                  result.stereo_rms_px, o.warn_stereo_rms_px);
    result.warnings.emplace_back(line);
  }

  StereoCalibration& c = result.calibration;
  c.image_width = image_size.width;
  c.image_height = image_size.height;
  cv::cv2eigen(K[0], c.K0);
  cv::cv2eigen(K[1], c.K1);
  cv::cv2eigen(R, c.R);
  c.D0.assign(D[0].begin<double>(), D[0].end<double>());
  c.D1.assign(D[1].begin<double>(), D[1].end<double>());
  c.T = Vec3(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  return result;
}

}  // namespace sb
