#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation per vertex: the inverse of its 3x3 diagonal block of K = sum R K_e R^T + W,
// W_v + sum over its tet corners a of V (mu |g_a|^2 I + (mu + lambda) r_a r_a^T), r_a = R g_a,
// summed in the fixed corner order. Run at the start of a solve and every
// GpuSolveOptions::preconditioner_every iterations, from the rotations of the moment.
#include "grid.glsl"
#include "fem_common.glsl"

void main() {
  const uint v = sb_global_index();
  if (v >= pc.vertex_count || solve_done()) return;
  mat3 block = constraint_matrix(v);
  for (uint k = vertex_offsets[v]; k < vertex_offsets[v + 1]; ++k) {
    const uint t = vertex_corners[k] / 4, a = vertex_corners[k] % 4;
    const mat3 g = tet_gradients(t);
    const vec3 ga = a == 0 ? -(g[0] + g[1] + g[2]) : g[a - 1];
    const vec3 ra = tet_rotation_matrix(t) * ga;
    const float volume = tet_rest[3 * t].w;
    block += volume * (pc.mu * dot(ga, ga) * mat3(1.0) + (pc.mu + pc.lambda) * outerProduct(ra, ra));
  }
  const mat3 inverse_block = inverse(block);
  for (int c = 0; c < 3; ++c) preconditioner[3 * v + c] = vec4(inverse_block[c], 0.0);
}
