// The motion of a synthetic shot: how the shaft bends over time, from an analytic beam model
// that shares nothing with the FEM bend step, plus the stick's rigid swing.
//
// The shaft is a beam held at the top hand and at the blade (on the ice) and pushed by the
// bottom hand: three-point bending. Its slope field, scaled so that the angle between marker
// frames A and C follows the preset's curve over time, is taken as the tangent angle of an
// inextensible centre line; cross-sections stay perpendicular to it and the blade is rigid.
#pragma once

#include "stick_template/labels.h"

#include <string>
#include <vector>

namespace sb::synth {

// Times are seconds relative to the peak of the bend.
// How the shaft bends. three_point: supported at the top hand and at the blade on the ice, pushed
// at the bottom hand (the curvature peaks there, both ends straight); cantilever: clamped at the
// top hand, loaded at the blade (the curvature largest at the top hand, falling to none at the
// blade), a bend the pipeline was not tuned on.
enum class BendModel { three_point, cantilever };
// "three-point" or "cantilever"; throws std::invalid_argument naming both otherwise.
BendModel bend_model_from_string(const std::string& name);
const char* to_string(BendModel model);

struct ShotPreset {
  std::string name;
  BendModel bend_model = BendModel::three_point;
  double peak_bend_ac_deg = 26.5;  // largest angle between marker frames A and C
  double peak_at = 0.45;           // where the peak falls, as a share of the shot's frames
  double rise_s = 0.058;           // blade on the ice to the peak of the bend
  double release_s = 0.015;        // peak to straight, after the puck leaves
  double back_bend = 0.15;         // largest back-bend after release, as a share of the peak
  double top_hand = 0.08;          // hand positions as shares of the shaft length from the butt
  double bottom_hand = 0.45;
  double swing_deg = 30;           // rigid swing of the stick through the shot, in all
  double swing_time_s = 0.08;      // how quickly the swing passes the puck
};

// "slapshot" or "wristshot"; throws std::invalid_argument naming the presets otherwise.
ShotPreset shot_preset(const std::string& name);

// The A-C angle the shaft bends to at time t from the peak (radians, signed): a sin^2 rise,
// then a damped oscillation whose first trough is the back-bend.
double bend_angle_ac_at(const ShotPreset& preset, double t);
// The rigid swing angle at time t from the peak (radians); zero at the peak, saturating.
double swing_angle_at(const ShotPreset& preset, double t);

// Bends the template's vertices (in its own frame) so that the tangent angle difference
// between marker frames A and C equals `angle_ac_rad`; bending turns the shaft toward
// -plane_normal below the bottom hand's support line (the blade lags the hands).
std::vector<Vec3> bend_stick(const std::vector<Vec3>& rest, const TemplateLabels& labels,
                             const ShotPreset& preset, double angle_ac_rad);

// Position and frame of the bent centre line at axial position s (from the butt), for props that
// follow the stick (the gloves).
struct ShaftFrame {
  Vec3 point;
  Eigen::Matrix3d rotation;  // columns: tangent, blade_direction, bent plane normal
};
ShaftFrame bent_shaft_frame(const TemplateLabels& labels, const ShotPreset& preset,
                            double angle_ac_rad, double s);

}  // namespace sb::synth
