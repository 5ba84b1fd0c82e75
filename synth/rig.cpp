#include "synth/rig.h"

#include "geometry/files.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace sb::synth {

namespace fs = std::filesystem;

namespace {

// OpenCV camera axes (x right, y down, z forward) for a camera at `eye` looking at `aim`.
PinholeCamera look_at(const RigParams& p, const Vec3& eye, const Vec3& aim) {
  const Vec3 forward = (aim - eye).normalized();
  const Vec3 right = forward.cross(Vec3::UnitZ()).normalized();
  const Vec3 down = forward.cross(right);
  PinholeCamera c;
  c.width = p.width;
  c.height = p.height;
  c.K << p.focal_px, 0, 0.5 * p.width, 0, p.focal_px, 0.5 * p.height, 0, 0, 1;
  c.world_to_camera.rotation.row(0) = right.transpose();
  c.world_to_camera.rotation.row(1) = down.transpose();
  c.world_to_camera.rotation.row(2) = forward.transpose();
  c.world_to_camera.translation = -(c.world_to_camera.rotation * eye);
  return c;
}

}  // namespace

nlohmann::json to_json(const RigParams& r) {
  return {{"distance_m", r.distance_m}, {"baseline_m", r.baseline_m}, {"height_m", r.height_m},
          {"azimuth_deg", r.azimuth_deg}, {"focal_px", r.focal_px},   {"width", r.width},
          {"height", r.height},         {"fps", r.fps}};
}

RigParams rig_params_from_json(const nlohmann::json& j) {
  RigParams r;
  if (!j.is_object()) throw std::invalid_argument("rig: expected a JSON object");
  for (const auto& [key, value] : j.items()) {
    if (!value.is_number()) throw std::invalid_argument("rig: '" + key + "' must be a number");
    const double v = value.get<double>();
    if (key == "distance_m") r.distance_m = v;
    else if (key == "baseline_m") r.baseline_m = v;
    else if (key == "height_m") r.height_m = v;
    else if (key == "azimuth_deg") r.azimuth_deg = v;
    else if (key == "focal_px") r.focal_px = v;
    else if (key == "width") r.width = value.get<int>();
    else if (key == "height") r.height = value.get<int>();
    else if (key == "fps") r.fps = v;
    else throw std::invalid_argument("rig: unknown key '" + key + "'");
  }
  // Images up to 8192 px a side (a high-speed camera's are under 2048): beyond, a frame pair
  // would not fit in memory.
  if (!(r.distance_m > 0.5) || !(r.baseline_m > 0.01) || !(r.focal_px > 10) || r.width < 16 ||
      r.height < 16 || r.width > 8192 || r.height > 8192 || !(r.fps > 0)) {
    throw std::invalid_argument(
        "rig: distance > 0.5 m, baseline > 0.01 m, focal > 10 px, images of 16 to 8192 px a side and fps > 0 needed");
  }
  return r;
}

RigParams read_rig_params(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open the rig file");
  try {
    return rig_params_from_json(nlohmann::json::parse(in));
  } catch (const std::exception& e) {
    throw FileError(path, e.what());
  }
}

StereoRig make_stereo_rig(const RigParams& p, const Vec3& aim) {
  const double az = p.azimuth_deg * M_PI / 180;
  const Vec3 toward_rig(std::cos(az), -std::sin(az), 0);
  Vec3 mid = aim + p.distance_m * toward_rig;
  mid.z() = p.height_m;
  const Vec3 right = (-toward_rig).cross(Vec3::UnitZ()).normalized();
  StereoRig rig;
  rig.camera0 = look_at(p, mid - 0.5 * p.baseline_m * right, aim);
  rig.camera1 = look_at(p, mid + 0.5 * p.baseline_m * right, aim);
  const RigidPose cam0_to_cam1 = rig.camera1.world_to_camera * rig.camera0.world_to_camera.inverse();
  StereoCalibration& c = rig.calibration;
  c.image_width = p.width;
  c.image_height = p.height;
  c.K0 = rig.camera0.K;
  c.K1 = rig.camera1.K;
  c.D0 = {0, 0, 0, 0, 0};
  c.D1 = {0, 0, 0, 0, 0};
  c.R = cam0_to_cam1.rotation;
  c.T = cam0_to_cam1.translation;
  return rig;
}

}  // namespace sb::synth
