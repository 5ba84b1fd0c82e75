#version 450
#extension GL_GOOGLE_include_directive : require
// The solved shape, x_ref + u in double, for a stage recorded after the solve in its submission
// (GpuCorotationalSolver::SolveFollower): the sum the host makes of what it reads back.
#include "grid.glsl"
#include "fem.h"

layout(std430, binding = FEM_POSITIONS_BINDING_X_REF) readonly buffer Reference { vec4 x_ref[]; };
layout(std430, binding = FEM_POSITIONS_BINDING_U) readonly buffer Correction { vec4 u[]; };
layout(std430, binding = FEM_POSITIONS_BINDING_SOLVED) writeonly buffer Solved { dvec4 solved[]; };

void main() {
  const uint v = sb_global_index();
  if (v >= pc.vertex_count) return;
  solved[v] = dvec4(dvec3(x_ref[v].xyz) + dvec3(u[v].xyz), 0.0);
}
