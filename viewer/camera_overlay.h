// The mesh drawn over a camera image: its vertices projected through the shot's calibration
// (cv::projectPoints, with distortion), on the CPU. Vulkan-free, so tests check the same pixels.
#pragma once

#include <opencv2/core/mat.hpp>

#include <vector>

#include "capture/stereo_calibration.h"
#include "geometry/types.h"
#include "viewer/scene.h"

namespace sb::viewer {

// Pixel coordinates of camera-0-frame points in camera `camera` (0: K0, D0; 1: R, T, K1, D1).
// Points behind the camera come back as NaN.
std::vector<cv::Point2d> project_to_camera(const std::vector<Vec3>& points, const StereoCalibration& calibration,
                                           int camera);

struct OverlayOptions {
  double opacity = 0.45;  // of the filled triangles over the image
};

// `image` (mono8 or BGR) as BGR with the triangles of `mesh` filled over it in the colours of
// `colours` (a make_draw_mesh of the same mesh: deflection or strain), blended at `opacity`.
cv::Mat overlay_mesh(const cv::Mat& image, const DrawMesh& colours, const StereoCalibration& calibration, int camera,
                     const OverlayOptions& options = {});

}  // namespace sb::viewer
