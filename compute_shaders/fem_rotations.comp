#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation per tet: its rotation from the current positions (refresh_rotation in
// fem_common.glsl), before the preconditioner is built for a round.
#include "grid.glsl"
#include "fem_common.glsl"

void main() {
  const uint t = sb_global_index();
  if (t >= pc.tet_count) return;
  const ivec4 v = tet_vertices[t];
  refresh_rotation(t, tet_gradient_of(t, x[v.x].xyz, x[v.y].xyz, x[v.z].xyz, x[v.w].xyz), pc.reset_rotations != 0);
}
