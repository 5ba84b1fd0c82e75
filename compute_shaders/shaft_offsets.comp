#version 450
#extension GL_GOOGLE_include_directive : require
// See shaft_offsets.h.
#include "grid.glsl"
#include "shaft_offsets.h"

layout(std430, binding = SHAFT_BINDING_POSITIONS) readonly buffer Positions { dvec4 positions[]; };
layout(std430, binding = SHAFT_BINDING_REST) readonly buffer Rest { dvec4 rest[]; };
layout(std430, binding = SHAFT_BINDING_TETS) readonly buffer Tets { ivec4 tets[]; };
layout(std430, binding = SHAFT_BINDING_TET_INVERSE) readonly buffer TetInverse { dvec4 tet_inverse[]; };
layout(std430, binding = SHAFT_BINDING_VERTEX_TETS) readonly buffer VertexTets { uint vertex_tets[]; };
layout(std430, binding = SHAFT_BINDING_FRAME) readonly buffer Frame { dvec4 frame[]; };
layout(std430, binding = SHAFT_BINDING_PARAMETERS) buffer Parameters { double parameters[]; };
layout(std430, binding = SHAFT_BINDING_OFFSETS) buffer Offsets { dvec4 offsets[]; };
layout(std430, binding = SHAFT_BINDING_LINE) readonly buffer Line { uint line[]; };
layout(std430, binding = SHAFT_BINDING_LINE_OFFSETS) writeonly buffer LineOffsets { dvec4 line_offsets[]; };
layout(std430, binding = SHAFT_BINDING_STATUS) buffer Status { uint status[]; };
layout(std430, binding = SHAFT_BINDING_ROLL) readonly buffer Roll { uint roll[]; };

#define WORKGROUP_SUMS_TERMS 9
#define WORKGROUP_SUMS_LANES SHAFT_WORKGROUP
#include "workgroup_sums.glsl"
#include "polar.glsl"
#include "turn.glsl"

// fit_rigid of the roll vertices (rest onto positions): its rotation, into the parameters.
void rigid_fit() {
  const uint lane = gl_LocalInvocationID.x;
  const uint n = pc.roll_count;
  for (uint k = 0u; k < 3u; ++k) {
    double from = 0.0lf, to = 0.0lf;
    for (uint j = lane; j < n; j += SHAFT_WORKGROUP) {
      from += rest[roll[j]][k];
      to += positions[roll[j]][k];
    }
    put_term(k, from);
    put_term(3u + k, to);
  }
  for (uint k = 6u; k < 9u; ++k) put_term(k, 0.0lf);
  sum_lanes();
  dvec3 mean_from, mean_to;
  for (uint k = 0u; k < 3u; ++k) {
    mean_from[k] = lane_total(k) / double(n);
    mean_to[k] = lane_total(3u + k) / double(n);
  }
  barrier();  // every lane has read the means before the sums are reused
  for (uint r = 0u; r < 3u; ++r)
    for (uint c = 0u; c < 3u; ++c) {
      double sum = 0.0lf;
      for (uint j = lane; j < n; j += SHAFT_WORKGROUP)
        sum += (positions[roll[j]][r] - mean_to[r]) * (rest[roll[j]][c] - mean_from[c]);
      put_term(3u * r + c, sum);
    }
  sum_lanes();
  if (lane != 0u) return;
  dmat3 covariance;  // GLSL's [column][row]
  for (uint r = 0u; r < 3u; ++r)
    for (uint c = 0u; c < 3u; ++c) covariance[c][r] = lane_total(3u * r + c);
  dmat3 rotation;
  if (!polar_rotation(covariance, rotation)) atomicAdd(status[0], 1u);
  for (uint r = 0u; r < 3u; ++r)
    for (uint c = 0u; c < 3u; ++c) parameters[SHAFT_PARAMETER_RIGID + 3u * r + c] = rotation[c][r];
}

void vertex_offset(uint v) {
  dmat3 sum = dmat3(0.0lf);
  for (uint k = vertex_tets[v]; k < vertex_tets[v + 1u]; ++k) {
    const uint t = vertex_tets[pc.surface_count + 1u + k];
    const ivec4 tet = tets[t];
    const dvec3 x0 = positions[tet.x].xyz;
    const dmat3 ds = dmat3(positions[tet.y].xyz - x0, positions[tet.z].xyz - x0, positions[tet.w].xyz - x0);
    const dmat3 inverse = dmat3(tet_inverse[3u * t].xyz, tet_inverse[3u * t + 1u].xyz, tet_inverse[3u * t + 2u].xyz);
    sum += tet_inverse[3u * t].w * (ds * inverse);
  }
  dmat3 local;
  uint failed = polar_rotation(sum, local) ? 0u : 1u;
  dmat3 rigid;
  for (uint r = 0u; r < 3u; ++r)
    for (uint c = 0u; c < 3u; ++c) rigid[c][r] = parameters[SHAFT_PARAMETER_RIGID + 3u * r + c];
  dvec3 axis = dvec3(parameters[SHAFT_PARAMETER_AXIS], parameters[SHAFT_PARAMETER_AXIS + 1u],
                     parameters[SHAFT_PARAMETER_AXIS + 2u]);
  axis /= length(axis);
  dmat3 turn;
  if (!turn_between(rigid * axis, local * axis, turn)) failed = 1u;
  if (failed != 0u) atomicAdd(status[0], 1u);
  const dvec3 offset = (turn * rigid) * frame[v].xyz;
  offsets[v] = dvec4(offset, frame[v].w);
}

void main() {
  if (pc.mode == SHAFT_MODE_RIGID) {
    if (sb_workgroup_index() == 0u) rigid_fit();
    return;
  }
  const uint v = sb_global_index();
  if (pc.mode == SHAFT_MODE_OFFSETS && v < pc.surface_count) vertex_offset(v);
  if (pc.mode == SHAFT_MODE_LINE && v < pc.line_count) line_offsets[v] = dvec4(offsets[line[v]].xyz, 0.0lf);
}
