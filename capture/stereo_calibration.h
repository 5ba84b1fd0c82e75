// The calibration of a two-camera rig, stored as OpenCV FileStorage YAML.
#pragma once

#include "geometry/types.h"

#include <filesystem>
#include <vector>

namespace sb {

// Pinhole intrinsics K and OpenCV distortion D (k1 k2 p1 p2 [k3 ...]) per camera; a point x0 in
// camera 0's frame is R x0 + T in camera 1's frame, in meters.
struct StereoCalibration {
  int image_width = 0;
  int image_height = 0;
  Eigen::Matrix3d K0 = Eigen::Matrix3d::Identity();
  std::vector<double> D0;
  Eigen::Matrix3d K1 = Eigen::Matrix3d::Identity();
  std::vector<double> D1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vec3 T = Vec3::Zero();

  double baseline_m() const { return T.norm(); }
};

StereoCalibration read_stereo_calibration(const std::filesystem::path& path);
// Focal length of the size of the image, principal point at the centre, no distortion, 0.1 m
// baseline: a valid calibration for a shot that has none (capture says so), useless for
// reconstruction.
StereoCalibration placeholder_calibration(int width, int height);
void write_stereo_calibration(const std::filesystem::path& path, const StereoCalibration& calibration);

}  // namespace sb
