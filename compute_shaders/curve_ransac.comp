#version 450
#extension GL_GOOGLE_include_directive : require
// See curve_ransac.h. Each invocation scores its own hypothesis; each workgroup writes its best.
#include "grid.glsl"
#include "curve_ransac.h"

layout(std430, binding = CURVE_BINDING_POINTS) readonly buffer Points { vec4 points[]; };
layout(std430, binding = CURVE_BINDING_COUNT) readonly buffer Count { uint point_count; };
layout(std430, binding = CURVE_BINDING_SAMPLES) readonly buffer Samples { uint samples[]; };
layout(std430, binding = CURVE_BINDING_SCORES) writeonly buffer Scores { uint scores[]; };
layout(std430, binding = CURVE_BINDING_PARTIALS) writeonly buffer Partials { uvec2 partials[]; };

// The workgroup's best as one key, inliers above (CURVE_WORKGROUP - 1 - lane): the largest is
// the most inliers, ties to the lowest lane. atomicMax is order-independent, and it needs two
// barriers where a tree over 64 lanes needs seven (barriers are dear on lavapipe).
shared uint group_best;

uint score(uint h) {
  if (point_count < CURVE_SAMPLE_SIZE) return 0u;
  precise float s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
  precise vec3 t0 = vec3(0.0), t1 = vec3(0.0), t2 = vec3(0.0);
  for (uint k = 0u; k < CURVE_SAMPLE_SIZE; ++k) {
    const vec4 p = points[samples[h * CURVE_SAMPLE_SIZE + k]];
    precise const float u = p.x;
    precise const float u2 = u * u;
    s0 = s0 + 1.0;
    s1 = s1 + u;
    s2 = s2 + u2;
    s3 = s3 + u2 * u;
    s4 = s4 + u2 * u2;
    t0 = t0 + p.yzw;
    t1 = t1 + p.yzw * u;
    t2 = t2 + p.yzw * u2;
  }
  precise const float a00 = s2 * s4 - s3 * s3;
  precise const float a01 = s2 * s3 - s1 * s4;
  precise const float a02 = s1 * s3 - s2 * s2;
  precise const float a11 = s0 * s4 - s2 * s2;
  precise const float a12 = s1 * s2 - s0 * s3;
  precise const float a22 = s0 * s2 - s1 * s1;
  precise const float det = s0 * a00 + s1 * a01 + s2 * a02;
  if (!(det > pc.min_determinant)) return 0u;
  precise const vec3 ca = t0 * a00 + t1 * a01 + t2 * a02;
  precise const vec3 cb = t0 * a01 + t1 * a11 + t2 * a12;
  precise const vec3 cc = t0 * a02 + t1 * a12 + t2 * a22;
  precise const float limit = pc.tolerance_squared * (det * det);
  uint inliers = 0u;
  for (uint j = 0u; j < point_count; ++j) {
    const vec4 p = points[j];
    precise const float u = p.x;
    precise const vec3 e = p.yzw * det - (ca + cb * u + cc * (u * u));
    precise const float e2 = e.x * e.x + e.y * e.y + e.z * e.z;
    if (e2 < limit) ++inliers;
  }
  return inliers;
}

void main() {
  const uint h = sb_global_index();
  const uint lane = gl_LocalInvocationID.x;
  if (lane == 0u) group_best = 0u;
  barrier();
  if (h < pc.hypotheses) {
    const uint inliers = score(h);
    scores[h] = inliers;
    atomicMax(group_best, (inliers << CURVE_LANE_BITS) | (CURVE_WORKGROUP - 1u - lane));
  }
  barrier();
  // The grid may hold more workgroups than group_count (grid.glsl); those have no partial.
  // Lane 0 of a workgroup below group_count always scores (h < hypotheses), so its key is set.
  const uint group = sb_workgroup_index();
  if (lane == 0u && group < pc.group_count)
    partials[group] = uvec2(group_best >> CURVE_LANE_BITS,
                            group * CURVE_WORKGROUP + CURVE_WORKGROUP - 1u - (group_best & (CURVE_WORKGROUP - 1u)));
}
