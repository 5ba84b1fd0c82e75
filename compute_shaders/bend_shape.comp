#version 450
#extension GL_GOOGLE_include_directive : require
// See bend_search.h: the chosen candidate's shape, vertex by vertex, as GpuBendSearch::result
// makes it on the host: the candidate that scores highest above the shape as it is (on a tie
// the shape as it is), its bend scaled about the straight template and moved by its fit.
#include "grid.glsl"
#include "bend_search.h"

layout(std430, binding = BEND_SHAPE_BINDING_SHAPE) readonly buffer Shape { dvec4 shape[]; };
layout(std430, binding = BEND_SHAPE_BINDING_STRAIGHT) readonly buffer Straight { dvec4 straight[]; };
layout(std430, binding = BEND_SHAPE_BINDING_PARAMETERS) readonly buffer Parameters { double parameters[]; };
layout(std430, binding = BEND_SHAPE_BINDING_POSE) readonly buffer Pose { double pose[]; };
layout(std430, binding = BEND_SHAPE_BINDING_FITS) readonly buffer Fits { double fits[]; };
layout(std430, binding = BEND_SHAPE_BINDING_CHOSEN) writeonly buffer Chosen { dvec4 chosen[]; };

// The POSE_DOUBLES (R row-major, then t) at `first` of `which` (0 ICP's, 1 the straight
// template's, 2 a candidate's fit) applied to p.
dvec3 apply(uint which, uint first, dvec3 p) {
  dvec3 out_p;
  for (uint r = 0u; r < 3u; ++r) {
    double row[4];
    for (uint c = 0u; c < 4u; ++c) {
      const uint k = c < 3u ? first + 3u * r + c : first + 9u + r;
      row[c] = which == 0u ? pose[k] : which == 1u ? parameters[k] : fits[k];
    }
    out_p[r] = row[0] * p.x + row[1] * p.y + row[2] * p.z + row[3];
  }
  return out_p;
}

void main() {
  const uint v = sb_global_index();
  if (v >= pc.vertex_count) return;
  const dvec3 posed = apply(0u, pc.pose_offset, shape[v].xyz);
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
  const double scale = fits[best * BEND_FIT_DOUBLES + BEND_FIT_SCALE];
  const dvec3 unbent = apply(0u, pc.pose_offset, apply(1u, BEND_PARAMETER_STRAIGHT_POSE, straight[v].xyz));
  chosen[v] = dvec4(apply(2u, best * BEND_FIT_DOUBLES + BEND_FIT_POSE, unbent + scale * (posed - unbent)), 0.0lf);
}
