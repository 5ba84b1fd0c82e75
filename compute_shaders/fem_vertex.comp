#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation per vertex, one step of a PCG iteration (pc.stage, fem.h):
// - FEM_STAGE_RESIDUAL: r_new = b - K(R) x = W (t - x_ref) + f - W u - (gathered corner forces),
//   parked in z (r still holds the last residual, which Polak-Ribiere needs);
// - FEM_STAGE_PRECONDITION: z = D^-1 r_new (+ the coarse correction), r = r_new, and the
//   workgroup's sums r.z, r.r and r_old.z into its partials entry;
// - FEM_STAGE_DIRECTION: p = z + beta p (p = z when beta is 0, so nothing left in p from an
//   earlier solve can leak in);
// - FEM_STAGE_CURVATURE: q = W p + K p (gathered), the workgroup's p.q, r.p and max |p|;
// - FEM_STAGE_UPDATE: u += alpha p.
// The true residual every iteration (no recurrence): in float a recurrence drifts from b - K x,
// and refreshed rotations would make it wrong anyway. Sums: a fixed-order tree per workgroup,
// then fem_reduce over the workgroups in index order, so the same call gives the same bits.
#include "grid.glsl"
#include "fem_common.glsl"

void main() {
  if (solve_done()) return;  // the same for every invocation: no barrier is skipped by some only
  const uint v = sb_global_index();
  const bool inside = v < pc.vertex_count;
  if (pc.stage == FEM_STAGE_RESIDUAL) {
    if (inside) z[v] = vec4(constraint[v].rhs.xyz - constraint_matrix(v) * u[v].xyz - gathered(v), 0.0);
    return;
  }
  if (pc.stage == FEM_STAGE_DIRECTION) {
    const float beta = state_float(FEM_STATE_BETA);
    if (inside) p[v] = vec4(beta > 0.0 ? z[v].xyz + beta * p[v].xyz : z[v].xyz, 0.0);
    return;
  }
  if (pc.stage == FEM_STAGE_UPDATE) {
    if (inside) u[v].xyz += state_float(FEM_STATE_ALPHA) * p[v].xyz;
    return;
  }
  vec4 local = vec4(0.0);
  if (inside && pc.stage == FEM_STAGE_PRECONDITION) {
    const vec3 rv = z[v].xyz;
    vec3 zv = preconditioner_matrix(v) * rv;
    if (pc.coarse_aggregates != 0) zv += coarse_correction(v);
    local.xyz = vec3(dot(rv, zv), dot(rv, rv), dot(r[v].xyz, zv));
    r[v] = vec4(rv, 0.0);
    z[v] = vec4(zv, 0.0);
  } else if (inside) {  // FEM_STAGE_CURVATURE
    const vec3 pv = p[v].xyz;
    const vec3 qv = constraint_matrix(v) * pv + gathered(v);
    local = vec4(dot(pv, qv), dot(r[v].xyz, pv), 0.0, length(pv));
  }
  const vec4 total = workgroup_reduce(local);
  if (gl_LocalInvocationID.x == 0) partials[sb_workgroup_index()] = total;
}
