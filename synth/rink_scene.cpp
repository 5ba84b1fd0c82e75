#include "synth/rink_scene.h"

#include "synth/primitives.h"

#include <cmath>
#include <limits>

namespace sb::synth {

namespace {

// World directions of the stick's own axes: the shaft descends toward -y at the stick's lie
// (the blade lies on the ice), the blade turns up-and-out in the stick plane (x = 0), and the
// stick plane's normal is -x, so that the bend pushes the middle of the shaft along the shot.
RigidPose template_to_world(const TemplateLabels& labels, double shaft_elevation_rad) {
  const double c = std::cos(shaft_elevation_rad), s = std::sin(shaft_elevation_rad);
  Eigen::Matrix3d world;
  world.col(0) = Vec3(0, -c, -s);  // axis_direction
  world.col(1) = Vec3(0, -s, c);   // blade_direction
  world.col(2) = world.col(0).cross(world.col(1));
  Eigen::Matrix3d local;
  local.col(0) = labels.axis_direction;
  local.col(1) = labels.blade_direction;
  local.col(2) = labels.plane_normal;
  RigidPose pose;
  pose.rotation = world * local.transpose();
  return pose;
}

RigidPose rotation_about(const Vec3& pivot, const Vec3& axis, double angle) {
  RigidPose p;
  p.rotation = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  p.translation = pivot - p.rotation * pivot;
  return p;
}

}  // namespace

RinkScene::RinkScene(const StickTemplate& stick, ShotPreset preset) : stick_(stick), preset_(std::move(preset)) {
  const TemplateLabels& labels = stick_.labels;
  // Lie: the shaft rises from the ice at the angle the blade makes with it.
  const Vec3 blade_chord = labels.blade_end - (labels.butt_end + labels.shaft_length * labels.axis_direction);
  const double lie = std::acos(std::clamp(blade_chord.normalized().dot(-labels.axis_direction), -1.0, 1.0));
  rest_pose_ = template_to_world(labels, M_PI - lie);
  // Rest the lowest point of the stick on the ice, the hosel near x = y = 0.
  double lowest = std::numeric_limits<double>::max();
  for (const Vec3& v : stick_.surface.vertices) lowest = std::min(lowest, rest_pose_.apply(v).z());
  const Vec3 hosel = rest_pose_.apply(labels.butt_end + labels.shaft_length * labels.axis_direction);
  rest_pose_.translation = Vec3(-hosel.x(), -hosel.y(), -lowest + 0.001);
  swing_pivot_ = rest_pose_.apply(labels.butt_end + preset_.top_hand * labels.shaft_length * labels.axis_direction);

  ice_ = make_panel(Vec3(0, 0, 0), Vec3::UnitX(), Vec3::UnitY(), 8, 8, 16);
  background_ = make_panel(Vec3(-4.0, 0.5, 2.0), Vec3::UnitY(), Vec3::UnitZ(), 8, 2, 8);  // boards and crowd
  append(background_, make_panel(Vec3(0.0, 5.0, 2.0), Vec3::UnitZ(), Vec3::UnitX(), 2, 8, 8));
}

Vec3 RinkScene::aim_point() const {
  const TemplateLabels& l = stick_.labels;
  return rest_pose_.apply(l.butt_end + 0.55 * l.shaft_length * l.axis_direction);
}

SceneFrame RinkScene::frame_at(double t) const {
  const TemplateLabels& labels = stick_.labels;
  SceneFrame f;
  f.time_from_peak_s = t;
  f.bend_ac_rad = bend_angle_ac_at(preset_, t);
  // Swing about the horizontal line through the top hand, perpendicular to the shot: the blade
  // sweeps along +x through the puck at the peak.
  f.stick_to_world = rotation_about(swing_pivot_, Vec3::UnitY(), -swing_angle_at(preset_, t)) * rest_pose_;

  f.stick.triangles = stick_.surface.triangles;
  f.stick.vertices = bend_stick(stick_.surface.vertices, labels, preset_, f.bend_ac_rad);
  for (Vec3& v : f.stick.vertices) v = f.stick_to_world.apply(v);

  // Gloves grip the bent shaft at both hands; arms reach from them to the shoulders.
  const double hands[2] = {preset_.top_hand * labels.shaft_length, preset_.bottom_hand * labels.shaft_length};
  const RigidPose body = rotation_about(Vec3(-0.45, 1.0, 0), Vec3::UnitZ(), -swing_angle_at(preset_, t) / 3);
  const Vec3 shoulders[2] = {body.apply(Vec3(-0.45, 0.95, 1.45)), body.apply(Vec3(-0.40, 0.55, 1.40))};
  for (int h = 0; h < 2; ++h) {
    const ShaftFrame frame = bent_shaft_frame(labels, preset_, f.bend_ac_rad, hands[h]);
    RigidPose glove;
    glove.rotation = f.stick_to_world.rotation * frame.rotation;
    glove.translation = f.stick_to_world.apply(frame.point);
    append(f.player, make_box(Vec3(0.11, 0.075, 0.09), glove));
    append(f.player, make_cylinder(glove.translation, shoulders[h], 0.045, 12));
  }
  RigidPose torso;
  torso.rotation = body.rotation;
  torso.translation = body.apply(Vec3(-0.45, 0.8, 1.15));
  append(f.player, make_box(Vec3(0.3, 0.5, 0.7), torso));
  RigidPose head = torso;
  head.translation = body.apply(Vec3(-0.45, 0.8, 1.65));
  append(f.player, make_box(Vec3(0.2, 0.2, 0.24), head));
  for (double y : {0.65, 0.95}) append(f.player, make_cylinder(body.apply(Vec3(-0.45, y, 0.8)), body.apply(Vec3(-0.45, y, 0.0)), 0.07, 12));

  // The puck waits in front of the blade's middle and leaves at about 100 km/h after the peak.
  const double puck_speed = 28.0;
  const Vec3 blade_mid = rest_pose_.apply(0.5 * (labels.blade_end + labels.butt_end + labels.shaft_length * labels.axis_direction));
  const Vec3 puck_at(blade_mid.x() + 0.05 + (t > 0 ? puck_speed * t : 0.0), blade_mid.y(), 0.0);
  f.puck = make_cylinder(puck_at, puck_at + Vec3(0, 0, 0.0254), 0.0381, 20);
  return f;
}

std::vector<RenderMesh> RinkScene::render_meshes(const SceneFrame& f) const {
  return {
      {&f.stick, &stick_.surface.vertices, {.albedo = 0.55, .texture_contrast = 0.7, .texture_scale_m = 0.006, .texture_seed = 11}, kStick},
      {&f.player, nullptr, {.albedo = 0.45, .texture_contrast = 0.6, .texture_scale_m = 0.02, .texture_seed = 23}, kPlayer},
      {&f.puck, nullptr, {.albedo = 0.08, .texture_contrast = 0.2, .texture_scale_m = 0.01, .texture_seed = 31}, kPuck},
      {&ice_, nullptr, {.albedo = 0.8, .texture_contrast = 0.25, .texture_scale_m = 0.03, .texture_seed = 41}, kIce},
      {&background_, nullptr, {.albedo = 0.5, .texture_contrast = 0.8, .texture_scale_m = 0.05, .texture_seed = 53}, kBackground},
  };
}

}  // namespace sb::synth
