#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation per tet: its rotation from the warm start, iterated from the warm start's rigid
// rotation (refresh_rotation in fem_common.glsl), before the solve's first preconditioner.
#include "grid.glsl"
#include "fem_common.glsl"

void main() {
  const uint t = sb_global_index();
  if (t >= pc.tet_count) return;
  refresh_rotation(t, position_gradient(t), pc.reset_rotations != 0);
}
