#version 450
#extension GL_GOOGLE_include_directive : require
// See medial_axis.h: each point's kept flag, plane and slice (sb::medial_samples and the
// second pruning's rule, sb::SurfacePrune, are the reference). Its own entries only, but for
// the slices' counts.
#include "grid.glsl"
#include "medial_axis.h"

layout(std430, binding = MEDIAL_BINDING_POINTS) readonly buffer Points { dvec4 points[]; };
layout(std430, binding = MEDIAL_BINDING_VERTICES) readonly buffer Vertices { dvec4 vertices[]; };
layout(std430, binding = MEDIAL_BINDING_TRIANGLES) readonly buffer Triangles { uvec4 triangles[]; };
layout(std430, binding = MEDIAL_BINDING_OFFSETS) readonly buffer Offsets { dvec4 offsets[]; };
layout(std430, binding = MEDIAL_BINDING_CLOSEST) readonly buffer Closest { dvec4 closest[]; };
layout(std430, binding = MEDIAL_BINDING_PARAMETERS) readonly buffer Parameters { double parameters[]; };
layout(std430, binding = MEDIAL_BINDING_SAMPLES) writeonly buffer Samples { dvec4 samples[]; };
layout(std430, binding = MEDIAL_BINDING_SLICE_OF) writeonly buffer SliceOf { uint slice_of[]; };
layout(std430, binding = MEDIAL_BINDING_COUNTS) buffer Counts { uint counts[]; };

bool finite(double x) { return !isnan(x) && !isinf(x); }
bool finite(dvec3 v) { return finite(v.x) && finite(v.y) && finite(v.z); }

// Barycentric coordinates of q in triangle abc (sb::barycentric).
dvec3 barycentric(dvec3 q, dvec3 a, dvec3 b, dvec3 c) {
  const dvec3 e0 = b - a, e1 = c - a, r = q - a;
  const double d00 = dot(e0, e0), d01 = dot(e0, e1), d11 = dot(e1, e1), d20 = dot(r, e0), d21 = dot(r, e1);
  const double det = d00 * d11 - d01 * d01;
  if (!(abs(det) > 0.0lf)) return dvec3(1.0lf, 0.0lf, 0.0lf);
  const double v = (d11 * d20 - d01 * d21) / det, w = (d00 * d21 - d01 * d20) / det;
  return dvec3(1.0lf - v - w, v, w);
}

void main() {
  const uint i = sb_global_index();
  if (i >= pc.point_count) return;
  const dvec4 on_surface = closest[2u * i], normal_triangle = closest[2u * i + 1u];
  if (!(normal_triangle.w >= 0.0lf) || !(on_surface.w <= parameters[MEDIAL_MAX_DISTANCE])) {
    slice_of[i] = MEDIAL_DROPPED;
    return;
  }
  const uvec4 t = triangles[uint(normal_triangle.w)];
  const dvec3 w = barycentric(on_surface.xyz, vertices[t.x].xyz, vertices[t.y].xyz, vertices[t.z].xyz);
  const dvec4 oa = offsets[t.x], ob = offsets[t.y], oc = offsets[t.z];
  const dvec3 offset = w.x * oa.xyz + w.y * ob.xyz + w.z * oc.xyz;
  const double s = w.x * oa.w + w.y * ob.w + w.z * oc.w;
  const dvec3 p = points[i].xyz, n = normal_triangle.xyz;
  const double depth = dot(n, offset);
  const dvec3 prior = p - offset;
  samples[3u * i] = dvec4(p, s);
  samples[3u * i + 1u] = dvec4(n, depth);
  samples[3u * i + 2u] = dvec4(prior, 0.0lf);
  const double s0 = parameters[MEDIAL_S0];
  if (!finite(s) || !finite(p) || !finite(n) || !finite(depth) || !finite(prior) || s < s0 ||
      s >= parameters[MEDIAL_S1]) {
    slice_of[i] = MEDIAL_UNSLICED;
    return;
  }
  const uint slice = min(pc.slice_count - 1u, uint((s - s0) / parameters[MEDIAL_SLICE_LENGTH]));
  slice_of[i] = slice;
  atomicAdd(counts[slice], 1u);
}
