// The synthetic camera rig: two global-shutter cameras placed like a portable rig at the rink,
// both aimed at the stick, and the calibration that describes them exactly.
#pragma once

#include "capture/stereo_calibration.h"
#include "synth/ray_renderer.h"

#include <nlohmann/json_fwd.hpp>

#include <filesystem>

namespace sb::synth {

struct RigParams {
  double distance_m = 2.7;    // rig midpoint to the aim point, horizontally (about 3.2 m from the player)
  double baseline_m = 0.7;
  double height_m = 0.9;      // cameras above the ice
  double azimuth_deg = 50;    // viewing direction from the shot direction, in the ice plane
  double focal_px = 1000;
  int width = 672;
  int height = 608;
  double fps = 275;
};

nlohmann::json to_json(const RigParams& rig);
// Missing keys keep their defaults; unknown keys are an error (a typo must not pass).
RigParams rig_params_from_json(const nlohmann::json& json);
RigParams read_rig_params(const std::filesystem::path& path);

struct StereoRig {
  PinholeCamera camera0;  // world_to_camera poses in the rink's world frame
  PinholeCamera camera1;
  StereoCalibration calibration;  // camera 0's frame to camera 1's
};

// Both cameras look at `aim` (world; ice is z = 0, the shot travels along +x).
StereoRig make_stereo_rig(const RigParams& params, const Vec3& aim);

}  // namespace sb::synth
