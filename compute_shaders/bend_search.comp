#version 450
#extension GL_GOOGLE_include_directive : require
// See bend_search.h: the shaft vertices prepared once a frame, then each round's pairs (or the
// score) of every candidate, summed per workgroup in a fixed order.
#include "grid.glsl"
#include "bend_cells.glsl"

layout(std430, binding = BEND_BINDING_CLOUD) readonly buffer Cloud { dvec4 cloud[]; };
layout(std430, binding = BEND_BINDING_PARAMETERS) readonly buffer Parameters { double parameters[]; };
layout(std430, binding = BEND_BINDING_STARTS) readonly buffer Starts { uint starts[]; };
layout(std430, binding = BEND_BINDING_POINTS) readonly buffer Points { uint bucket_points[]; };
layout(std430, binding = BEND_BINDING_SHAPE) readonly buffer Shape { dvec4 shape[]; };
layout(std430, binding = BEND_BINDING_TRIANGLES) readonly buffer Triangles { uvec4 triangles[]; };
layout(std430, binding = BEND_BINDING_RING_OFFSETS) readonly buffer RingOffsets { uint ring_offsets[]; };
layout(std430, binding = BEND_BINDING_RING_TRIANGLES) readonly buffer RingTriangles { uint ring_triangles[]; };
layout(std430, binding = BEND_BINDING_STRAIGHT) readonly buffer Straight { dvec4 straight[]; };
layout(std430, binding = BEND_BINDING_SHAFT) readonly buffer Shaft { uint shaft[]; };
layout(std430, binding = BEND_BINDING_POSE) readonly buffer Pose { double pose[]; };
layout(std430, binding = BEND_BINDING_PREPARED) buffer Prepared { dvec4 prepared[]; };
layout(std430, binding = BEND_BINDING_FITS) readonly buffer Fits { double fits[]; };
layout(std430, binding = BEND_BINDING_PARTIALS) writeonly buffer Partials { double partials[]; };

#define WORKGROUP_SUMS_TERMS BEND_TERMS
#define WORKGROUP_SUMS_LANES BEND_WORKGROUP
#include "workgroup_sums.glsl"

void prepare(uint j) {
  double icp_pose[POSE_DOUBLES], straight_pose[POSE_DOUBLES];
  for (uint k = 0u; k < POSE_DOUBLES; ++k) {
    icp_pose[k] = pose[pc.pose_offset + k];
    straight_pose[k] = parameters[BEND_PARAMETER_STRAIGHT_POSE + k];
  }
  const uint v = shaft[j];
  const dvec3 x = shape[v].xyz;
  dvec3 normal = dvec3(0.0lf);
  for (uint r = ring_offsets[v]; r < ring_offsets[v + 1u]; ++r) {
    const uvec4 t = triangles[ring_triangles[r]];
    const dvec3 a = shape[t.x].xyz;
    normal += cross(shape[t.y].xyz - a, shape[t.z].xyz - a);
  }
  const dvec3 posed = apply_pose(icp_pose, x);
  // The normal turned by ICP's rotation only (t = 0).
  dvec3 turned;
  for (uint r = 0u; r < 3u; ++r)
    turned[r] = icp_pose[3u * r] * normal.x + icp_pose[3u * r + 1u] * normal.y + icp_pose[3u * r + 2u] * normal.z;
  const bool facing = dot(turned, posed) < 0.0lf;
  prepared[2u * j] = dvec4(posed, facing ? 1.0lf : 0.0lf);
  prepared[2u * j + 1u] = dvec4(apply_pose(icp_pose, apply_pose(straight_pose, straight[v].xyz)), 0.0lf);
}

// The nearest usable cloud point within `reach` of p (ties to the lower index); -1 if none.
int nearest_within(dvec3 p, double reach, out double best_d2) {
  const double width = parameters[BEND_PARAMETER_CELL];
  // The cells the reach's box overlaps: at most 3 a side (reach <= width), 2 once reach <= width / 2.
  const ivec3 low = bend_cell(p - dvec3(reach), width), high = bend_cell(p + dvec3(reach), width);
  int best = -1;
  best_d2 = reach * reach;
  for (int x = low.x; x <= high.x; ++x)
    for (int y = low.y; y <= high.y; ++y)
      for (int z = low.z; z <= high.z; ++z) {
        const uint bucket = bend_bucket(ivec3(x, y, z));
        for (uint s = starts[bucket]; s < starts[bucket + 1u]; ++s) {
          const uint index = bucket_points[s];
          const dvec3 d = cloud[index].xyz - p;
          const double d2 = d.x * d.x + d.y * d.y + d.z * d.z;
          if (d2 < best_d2 || (d2 == best_d2 && (best < 0 || int(index) < best))) {
            best = int(index);
            best_d2 = d2;
          }
        }
      }
  return best;
}

void main() {
  if (pc.mode == BEND_MODE_PREPARE) {
    const uint j = sb_global_index();
    if (j < pc.shaft_count) prepare(j);
    return;
  }
  const uint group = sb_workgroup_index();
  const uint candidate = group / pc.groups_per_candidate;
  if (candidate >= pc.candidate_count) return;  // the whole workgroup: past the grid's end
  const uint j = (group % pc.groups_per_candidate) * BEND_WORKGROUP + gl_LocalInvocationID.x;
  for (uint term = 0u; term < BEND_TERMS; ++term) put_term(term, 0.0lf);
  if (j < pc.shaft_count && prepared[2u * j].w == 1.0lf) {
    const uint fit = candidate * BEND_FIT_DOUBLES;
    const double scale = fits[fit + BEND_FIT_SCALE];
    const dvec3 shaped = prepared[2u * j].xyz, unbent = prepared[2u * j + 1u].xyz;
    double moved[POSE_DOUBLES];
    for (uint k = 0u; k < POSE_DOUBLES; ++k) moved[k] = fits[fit + BEND_FIT_POSE + k];
    const dvec3 p = apply_pose(moved, unbent + scale * (shaped - unbent));
    const double reach = parameters[BEND_PARAMETER_REACHES + pc.round];
    double d2;
    const int q = nearest_within(p, reach, d2);
    if (pc.mode == BEND_MODE_SCORE) {
      put_term(BEND_TERM_FACING, 1.0lf);
      if (q >= 0) {
        put_term(BEND_TERM_COVERED, 1.0lf);
        put_term(BEND_TERM_SCORE, 1.0lf - d2 / (reach * reach));
      }
    } else if (q >= 0) {
      const dvec3 centre = dvec3(parameters[BEND_PARAMETER_CENTRE], parameters[BEND_PARAMETER_CENTRE + 1u],
                                 parameters[BEND_PARAMETER_CENTRE + 2u]);
      const dvec3 from = p - centre, to = cloud[q].xyz - centre;
      put_term(0u, 1.0lf);
      for (uint k = 0u; k < 3u; ++k) {
        put_term(BEND_TERM_FROM + k, from[k]);
        put_term(BEND_TERM_TO + k, to[k]);
        for (uint c = 0u; c < 3u; ++c) put_term(BEND_TERM_CROSS + 3u * k + c, to[k] * from[c]);
      }
    }
  }
  sum_lanes();
  const uint lane = gl_LocalInvocationID.x;
  if (lane < BEND_TERMS) partials[group * BEND_TERMS + lane] = lane_total(lane);
}
