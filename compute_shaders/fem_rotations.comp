#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation per tet: its rotation from the current positions (refresh_rotation in
// fem_common.glsl), before the preconditioner is built for a round.
#include "grid.glsl"
#include "fem_common.glsl"

void main() {
  const uint t = sb_global_index();
  if (t >= pc.tet_count) return;
  refresh_rotation(t, position_gradient(t), pc.reset_rotations != 0);
}
