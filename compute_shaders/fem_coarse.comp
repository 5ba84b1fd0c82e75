#version 450
#extension GL_GOOGLE_include_directive : require
// PCG's coarse level for the new residual r_new (parked in z by fem_vertex):
// - FEM_STAGE_COARSE_RESTRICT, one invocation per aggregate: Z^T r_new, its force and its torque
//   about its centre, over its members in fixed order, turned into the frame C was factored in
//   (Q_a^T), into coarse_vector[2a], [2a + 1];
// - FEM_STAGE_COARSE_SOLVE, one invocation per row block of C^-1: coarse_vector[2m + row] =
//   sum over the column blocks of C^-1 (Z^T r_new), in column order.
// No atomics: the same bits every call.
#include "grid.glsl"
#include "fem_common.glsl"

void main() {
  const uint i = sb_global_index(), m = pc.coarse_aggregates, blocks = 2 * m;
  if (solve_done()) return;
  if (pc.stage == FEM_STAGE_COARSE_RESTRICT) {
    if (i >= m) return;
    vec3 force = vec3(0.0), torque = vec3(0.0);
    for (uint k = coarse_map[i]; k < coarse_map[i + 1]; ++k) {
      const uint v = coarse_map[m + 1 + k];
      force += z[v].xyz;
      torque += cross(coarse_basis[v].xyz, z[v].xyz);
    }
    const mat3 back = transpose(aggregate_rotation(i));
    coarse_vector[2 * i] = vec4(back * force, 0.0);
    coarse_vector[2 * i + 1] = vec4(back * torque, 0.0);
    return;
  }
  if (i >= blocks) return;
  vec4 y = vec4(0.0);
  for (uint col = 0; col < blocks; ++col) {
    const uint at = 4 * (i * blocks + col);
    y += mat4(coarse_inverse[at], coarse_inverse[at + 1], coarse_inverse[at + 2], coarse_inverse[at + 3]) *
         coarse_vector[col];
  }
  coarse_vector[blocks + i] = y;
}
