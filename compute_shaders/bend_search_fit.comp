#version 450
#extension GL_GOOGLE_include_directive : require
// See bend_search.h: a workgroup per candidate sums its workgroups' sums (strided over the
// lanes, then a tree: a fixed order), then moves its pose by the pairs' rigid fit, or stores
// its score.
#include "grid.glsl"
#include "bend_search.h"

layout(std430, binding = 0) readonly buffer Parameters { double parameters[]; };
layout(std430, binding = 1) readonly buffer Partials { double partials[]; };
layout(std430, binding = 2) buffer Fits { double fits[]; };
layout(std430, binding = 3) readonly buffer Pose { double pose[]; };  // ICP's, at pc.pose_offset

#define WORKGROUP_SUMS_TERMS BEND_TERMS
#define WORKGROUP_SUMS_LANES BEND_WORKGROUP
#include "workgroup_sums.glsl"
#include "polar.glsl"
#include "turn.glsl"

void main() {
  const uint candidate = sb_workgroup_index();
  if (candidate >= pc.candidate_count) return;  // the whole workgroup
  const uint lane = gl_LocalInvocationID.x;
  for (uint term = 0u; term < BEND_TERMS; ++term) {
    double sum = 0.0lf;
    for (uint g = lane; g < pc.groups_per_candidate; g += BEND_WORKGROUP)
      sum += partials[(candidate * pc.groups_per_candidate + g) * BEND_TERMS + term];
    put_term(term, sum);
  }
  sum_lanes();
  if (lane != 0u) return;
  const uint fit = candidate * BEND_FIT_DOUBLES;
  if (pc.mode == BEND_MODE_SCORE) {
    fits[fit + BEND_FIT_COVERED] = lane_total(BEND_TERM_COVERED);
    fits[fit + BEND_FIT_SCORE] = lane_total(BEND_TERM_SCORE);
    fits[fit + BEND_FIT_FACING] = lane_total(BEND_TERM_FACING);
    return;
  }
  const double n = lane_total(0u);
  if (n < 3.0lf) return;  // fit_rigid's identity
  dvec3 mean_from, mean_to;
  for (uint k = 0u; k < 3u; ++k) {
    mean_from[k] = lane_total(BEND_TERM_FROM + k) / n;
    mean_to[k] = lane_total(BEND_TERM_TO + k) / n;
  }
  dmat3 covariance;  // sum (to - mean_to)(from - mean_from)^T; GLSL's [column][row]
  for (uint r = 0u; r < 3u; ++r)
    for (uint c = 0u; c < 3u; ++c) covariance[c][r] = lane_total(BEND_TERM_CROSS + 3u * r + c) - n * mean_to[r] * mean_from[c];
  dmat3 rotation;
  if (!polar_rotation(covariance, rotation)) {
    fits[fit + BEND_FIT_UNSOLVED] += 1.0lf;
    return;
  }
  // The pose so far, then this round's move after it.
  dmat3 before;
  dvec3 before_t;
  for (uint r = 0u; r < 3u; ++r) {
    for (uint c = 0u; c < 3u; ++c) before[c][r] = fits[fit + BEND_FIT_POSE + 3u * r + c];
    before_t[r] = fits[fit + BEND_FIT_POSE + 9u + r];
  }
  // Only the fit's turn of the shaft, not its roll about it (CloudCoverage::fit's no_roll_about).
  // (the straight pose's shaft direction, turned by ICP's rotation, then by the pose so far)
  dvec3 shaft;
  for (uint r = 0u; r < 3u; ++r) {
    shaft[r] = 0.0lf;
    for (uint c = 0u; c < 3u; ++c) shaft[r] += pose[pc.pose_offset + 3u * r + c] * parameters[BEND_PARAMETER_SHAFT_DIRECTION + c];
  }
  shaft = before * shaft;
  if (!turn_between(shaft, rotation * shaft, rotation)) {
    fits[fit + BEND_FIT_UNSOLVED] += 1.0lf;
    return;
  }
  const dvec3 centre = dvec3(parameters[BEND_PARAMETER_CENTRE], parameters[BEND_PARAMETER_CENTRE + 1u],
                             parameters[BEND_PARAMETER_CENTRE + 2u]);
  const dvec3 translation = (centre + mean_to) - rotation * (centre + mean_from);
  const dmat3 after = rotation * before;
  const dvec3 after_t = rotation * before_t + translation;
  for (uint r = 0u; r < 3u; ++r) {
    for (uint c = 0u; c < 3u; ++c) fits[fit + BEND_FIT_POSE + 3u * r + c] = after[c][r];
    fits[fit + BEND_FIT_POSE + 9u + r] = after_t[r];
  }
}
