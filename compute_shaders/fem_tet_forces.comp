#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation per tet: its corner forces, of the positions x_ref + u (stage
// FEM_STAGE_RESIDUAL: the elastic force with the rotated rest shape subtracted, the rotation
// refreshed from x first when pc.refresh_rotations) or of the direction p (FEM_STAGE_DIRECTION:
// the product K(R) p). With F = sum_b x_b g_b^T and G = F R^T (the gradient in the rotated
// frame) the corner forces are V P R g_a with the linear stress P = mu (G + G^T) + lambda tr(G) I;
// for positions G - I replaces G, which also subtracts R K_e X. fem_vertex gathers them.
#include "grid.glsl"
#include "fem_common.glsl"

void main() {
  const uint t = sb_global_index();
  if (t >= pc.tet_count || solve_done()) return;
  const bool positions = pc.stage == FEM_STAGE_RESIDUAL;
  const ivec4 v = tet_vertices[t];
  const mat3 f = positions ? position_gradient(t) : tet_gradient_of(t, p[v.x].xyz, p[v.y].xyz, p[v.z].xyz, p[v.w].xyz);
  const mat3 rot = positions && pc.refresh_rotations != 0 ? refresh_rotation(t, f, false) : tet_rotation_matrix(t);
  mat3 g = f * transpose(rot);
  if (positions) g -= mat3(1.0);
  const mat3 stress = pc.mu * (g + transpose(g)) + pc.lambda * (g[0][0] + g[1][1] + g[2][2]) * mat3(1.0);
  const mat3 corner_map = tet_rest[3 * t].w * stress * rot;
  const mat3 grads = tet_gradients(t);
  const vec3 f1 = corner_map * grads[0], f2 = corner_map * grads[1], f3 = corner_map * grads[2];
  corner_force[4 * t] = vec4(-(f1 + f2 + f3), 0.0);
  corner_force[4 * t + 1] = vec4(f1, 0.0);
  corner_force[4 * t + 2] = vec4(f2, 0.0);
  corner_force[4 * t + 3] = vec4(f3, 0.0);
}
