// The synthetic rink: ice, boards and a crowd wall that stay still, and a player whose gloves
// grip the shaft and move with it (motion masking alone cannot remove them), a puck, and the
// bending stick. World frame: the ice is z = 0, the shot travels along +x.
#pragma once

#include "stick_template/stick_template.h"
#include "synth/ray_renderer.h"
#include "synth/stick_motion.h"

#include <vector>

namespace sb::synth {

// Labels written by the renderer, one per kind of surface.
enum SceneLabel : std::uint8_t { kNothing = 0, kStick = 1, kPlayer = 2, kPuck = 3, kIce = 4, kBackground = 5 };

struct SceneFrame {
  double time_from_peak_s = 0;
  double bend_ac_rad = 0;         // what the motion asked for
  RigidPose stick_to_world;       // the rigid part of the stick's motion
  TriangleMesh stick;             // the template's topology, bent and posed, world frame
  TriangleMesh player;            // body, arms and gloves
  TriangleMesh puck;
};

class RinkScene {
 public:
  RinkScene(const StickTemplate& stick, ShotPreset preset);

  SceneFrame frame_at(double time_from_peak_s) const;
  // The still part of the scene.
  const TriangleMesh& ice() const { return ice_; }
  const TriangleMesh& background() const { return background_; }
  // Where the cameras aim: the middle of the shaft at the peak.
  Vec3 aim_point() const;
  // The render list for one frame; points into `frame` and this scene.
  std::vector<RenderMesh> render_meshes(const SceneFrame& frame) const;

 private:
  const StickTemplate& stick_;
  ShotPreset preset_;
  RigidPose rest_pose_;  // template frame to world at the peak, before the swing
  Vec3 swing_pivot_;     // the top hand at rest, world
  TriangleMesh ice_;
  TriangleMesh background_;
};

}  // namespace sb::synth
