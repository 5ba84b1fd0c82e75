#version 450
#extension GL_GOOGLE_include_directive : require
// See medial_axis.h: the curve RANSAC's input from the kept slices, by one invocation
// (sb::keep_slices and sb::make_curve_problem are the reference; at most a few tens of slices).
#include "grid.glsl"
#include "medial_axis.h"

layout(std430, binding = MEDIAL_BINDING_PARAMETERS) readonly buffer Parameters { double parameters[]; };
layout(std430, binding = MEDIAL_BINDING_SLICES) readonly buffer Slices { dvec4 slices[]; };
layout(std430, binding = MEDIAL_BINDING_CURVE_POINTS) writeonly buffer CurvePoints { vec4 curve_points[]; };
layout(std430, binding = MEDIAL_BINDING_CURVE_COUNT) writeonly buffer CurveCount { uint curve_count; };

bool kept(uint k) {
  return slices[2u * k].w >= parameters[MEDIAL_MIN_SLICE_POINTS] &&
         slices[2u * k + 1u].x <= parameters[MEDIAL_MAX_SLICE_SPREAD];
}

double centre_of(uint k) {
  precise const double s = parameters[MEDIAL_S0] + (double(k) + 0.5lf) * parameters[MEDIAL_SLICE_LENGTH];
  return s;
}

void main() {
  if (sb_global_index() != 0u) return;
  uint n = 0u;
  double low = 0.0lf, high = 0.0lf;
  precise dvec3 sum = dvec3(0.0lf);
  for (uint k = 0u; k < pc.slice_count; ++k) {
    if (!kept(k)) continue;
    const double s = centre_of(k);
    if (n == 0u) low = s;
    high = s;
    sum = sum + slices[2u * k].xyz;
    ++n;
  }
  precise const double centre = 0.5lf * (low + high);
  precise const double half_length = max(0.5lf * (high - low), parameters[MEDIAL_CURVE_HALF_LENGTH_MIN]);
  precise const dvec3 origin = sum / double(max(n, 1u));
  uint j = 0u;
  for (uint k = 0u; k < pc.slice_count; ++k) {
    if (!kept(k)) continue;
    precise const double u = (centre_of(k) - centre) / half_length;
    precise const dvec3 x = slices[2u * k].xyz - origin;
    curve_points[j++] = vec4(float(u), vec3(x));
  }
  curve_count = n;
}
