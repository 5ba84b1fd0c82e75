#version 450
#extension GL_GOOGLE_include_directive : require
// ONE workgroup: the vertex workgroups' partial sums, in index order, then a fixed tree; then the
// scalar part of the PCG iteration, on the device, so that a whole solve is one submission.
// - FEM_STAGE_PRECONDITION (after a residual): the stop tests (done below), then
//   beta = max(0, (r.z - r_old.z) / r_last.z) (Polak-Ribiere+) for the next direction.
// - FEM_STAGE_CURVATURE: alpha = r.p / p.K p (a Newton step along p with K(R)), capped so that
//   no vertex moves more than pc.max_step (K(R) barely sees a linearised rotation, so a coarse
//   direction that rotates an aggregate would get a huge step that stretches it: from rest this
//   diverged); the step test's count; one iteration more.
// Stop tests, in order: a non-finite residual (diverged), |r|^2 < pc.stop_residual_sq,
// pc.stall_iterations consecutive steps under pc.stop_step, pc.max_iterations done, r.z <= 0.
#include "grid.glsl"
#include "fem_common.glsl"

void main() {
  if (solve_done()) return;
  const uint i = gl_LocalInvocationID.x;
  vec4 local = vec4(0.0);
  for (uint k = i; k < pc.partial_count; k += gl_WorkGroupSize.x) {
    local = vec4(local.xyz + partials[k].xyz, max(local.w, partials[k].w));
  }
  const vec4 total = workgroup_reduce(local);
  if (i != 0) return;
  const uint iterations = state[FEM_STATE_ITERATIONS];
  if (pc.stage == FEM_STAGE_CURVATURE) {
    float alpha = total.y / total.x;
    if (pc.max_step > 0.0) alpha = min(alpha, pc.max_step / total.w);
    const bool small = abs(alpha) * total.w < pc.stop_step;
    state[FEM_STATE_SMALL_STEPS] = small ? state[FEM_STATE_SMALL_STEPS] + 1 : 0;
    state[FEM_STATE_ALPHA] = floatBitsToUint(alpha);
    state[FEM_STATE_ITERATIONS] = iterations + 1;
    return;
  }
  const float rz = total.x, rr = total.y, rz_last = state_float(FEM_STATE_RZ);
  if (iterations == 0) state[FEM_STATE_INITIAL_RR] = floatBitsToUint(rr);
  uint done = FEM_DONE_NOT;
  if (isnan(rr) || isinf(rr) || isnan(rz) || isinf(rz))
    done = FEM_DONE_DIVERGED;
  else if (rr < pc.stop_residual_sq)
    done = FEM_DONE_RESIDUAL;
  else if (pc.stop_step > 0.0 && pc.stall_iterations > 0 && state[FEM_STATE_SMALL_STEPS] >= pc.stall_iterations)
    done = FEM_DONE_STALLED;
  else if (iterations >= pc.max_iterations)
    done = FEM_DONE_LIMIT;
  else if (!(rz > 0.0))
    done = FEM_DONE_DIVERGED;
  state[FEM_STATE_BETA] = floatBitsToUint(rz_last > 0.0 ? max(0.0, (rz - total.z) / rz_last) : 0.0);
  state[FEM_STATE_RZ] = floatBitsToUint(rz);
  state[FEM_STATE_RR] = floatBitsToUint(rr);
  state[FEM_STATE_DONE] = done;
}
