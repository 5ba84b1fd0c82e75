#version 450
#extension GL_GOOGLE_include_directive : require
// See bend_search.h: the chosen candidate's shape, vertex by vertex, as GpuBendSearch::result
// makes it on the host: the candidate that scores highest above the shape as it is (on a tie
// the shape as it is), its bend scaled about the straight template and moved by its fit.
#include "grid.glsl"
#include "bend_cells.glsl"

layout(std430, binding = BEND_SHAPE_BINDING_SHAPE) readonly buffer Shape { dvec4 shape[]; };
layout(std430, binding = BEND_SHAPE_BINDING_STRAIGHT) readonly buffer Straight { dvec4 straight[]; };
layout(std430, binding = BEND_SHAPE_BINDING_PARAMETERS) readonly buffer Parameters { double parameters[]; };
layout(std430, binding = BEND_SHAPE_BINDING_POSE) readonly buffer Pose { double pose[]; };
layout(std430, binding = BEND_SHAPE_BINDING_FITS) readonly buffer Fits { double fits[]; };
layout(std430, binding = BEND_SHAPE_BINDING_CHOSEN) writeonly buffer Chosen { dvec4 chosen[]; };

void main() {
  const uint v = sb_global_index();
  if (v >= pc.vertex_count) return;
  double icp_pose[POSE_DOUBLES];
  for (uint k = 0u; k < POSE_DOUBLES; ++k) icp_pose[k] = pose[pc.pose_offset + k];
  const dvec3 posed = apply_pose(icp_pose, shape[v].xyz);
  uint best = 0u;
  double best_score = pc.candidate_count > 0u ? fits[BEND_FIT_SCORE] : 0.0lf;
  for (uint k = 1u; k < pc.candidate_count; ++k) {
    const double score = fits[k * BEND_FIT_DOUBLES + BEND_FIT_SCORE];
    if (fits[k * BEND_FIT_DOUBLES + BEND_FIT_SCALE] == 1.0lf || score <= best_score) continue;
    best = k;
    best_score = score;
  }
  if (best == 0u) {
    chosen[v] = dvec4(posed, 0.0lf);
    return;
  }
  double straight_pose[POSE_DOUBLES], moved[POSE_DOUBLES];
  for (uint k = 0u; k < POSE_DOUBLES; ++k) {
    straight_pose[k] = parameters[BEND_PARAMETER_STRAIGHT_POSE + k];
    moved[k] = fits[best * BEND_FIT_DOUBLES + BEND_FIT_POSE + k];
  }
  const double scale = fits[best * BEND_FIT_DOUBLES + BEND_FIT_SCALE];
  const dvec3 unbent = apply_pose(icp_pose, apply_pose(straight_pose, straight[v].xyz));
  chosen[v] = dvec4(apply_pose(moved, unbent + scale * (posed - unbent)), 0.0lf);
}
