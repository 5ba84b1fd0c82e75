#version 450
#extension GL_GOOGLE_include_directive : require
// One round of the bend solve: up to pc.max_iterations of block-Jacobi preconditioned nonlinear
// CG or of Chebyshev-accelerated block Jacobi on the corotated energy, ending once |r|^2 is
// below pc.stop_residual_sq or (PCG) after pc.stall_iterations steps under pc.stop_step.
// r = b - K(R(x)) x is the exact negative gradient of that energy (with polar R), so both are
// descent methods on one energy; the rotations are refreshed in the residual pass every
// pc.rotation_refresh_every iterations, the preconditioner stays the round's. Every iteration computes the true residual from x (no recurrence): in float, a
// recurrence drifts away from b - K x, and a changed R would make it wrong anyway. x is
// x_ref + u (fem.h): the iterations move u only.
//
// Dispatched as ONE persistent workgroup that loops with barriers: the mesh is small (thousands
// of vertices), and a dispatch per iteration would cost more than the iteration. Invocation i
// owns tets i, i + WG, ... and vertices i, i + WG, ...
//
// K p, matrix-free: per tet, with F = sum_b p_b g_b^T and G = F R^T (the gradient in the rotated
// frame), the corner forces are V P R g_a with the linear stress P = mu (G + G^T) + lambda tr(G) I;
// for the residual G - I replaces G, which also subtracts R K_e X. Each vertex then gathers its
// corners through the CSR list in a fixed order (no atomics) and adds W p. Dot products: each
// invocation sums its own vertices in index order, then a shared-memory tree: bitwise
// reproducible for a given workgroup size.
//
// PCG's preconditioner is block Jacobi D^-1 (inverse 3x3 vertex blocks), plus, when
// pc.coarse_aggregates != 0, the additive coarse level Z C^-1 Z^T (fem.h): the rigid motions of
// vertex aggregates, which carry the soft modes (a blade swinging about the hosel) that block
// Jacobi alone needs thousands of iterations for.
// CG: alpha = r.p / p.K p (a Newton step along p with K(R)), capped so no vertex moves more than
// pc.max_step (K(R) barely sees a linearised rotation, so a coarse direction that rotates an
// aggregate would otherwise get a huge step that stretches it: from rest this diverged);
// beta = max(0, z.(r - r_last) / (r_last.z_last)) (Polak-Ribiere+), carried across rounds with
// pc.continue_direction.
// Chebyshev (the semi-iterative form of Wang and Yang 2016): x' = omega (x + gamma D^-1 r -
// x_last) + x_last, gamma = 1 / center, rho = half_width / center, omega_1 = 1,
// omega_2 = 2 / (2 - rho^2), omega_k+1 = 4 / (4 - rho^2 omega_k).
//
// lavapipe ends every loop of an invocation once 65,535 iterations were counted over ALL its
// loops (LP_MAX_TGSI_LOOP_ITERATIONS, shared by every loop of a shader): the host keeps rounds
// short enough (GpuCorotationalSolver::max_round_iterations).
#include "grid.glsl"
#include "fem_common.glsl"

shared vec4 partial[gl_WorkGroupSize.x];

// Buffer writes of every invocation visible to all of them.
void sync_buffers() {
  memoryBarrierBuffer();
  barrier();
}

// Corner forces of the positions x_ref + u (elastic force, rest shape subtracted; rotations refreshed
// first when asked) or of the direction p.
void tet_pass(bool positions, bool refresh) {
  for (uint t = gl_LocalInvocationID.x; t < pc.tet_count; t += gl_WorkGroupSize.x) {
    const ivec4 v = tet_vertices[t];
    const mat3 f = positions ? position_gradient(t)
                             : tet_gradient_of(t, p[v.x].xyz, p[v.y].xyz, p[v.z].xyz, p[v.w].xyz);
    const mat3 rot = refresh ? refresh_rotation(t, f, false) : tet_rotation_matrix(t);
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
  sync_buffers();
}

vec3 gathered(uint v) {
  vec3 sum = vec3(0.0);
  for (uint k = vertex_offsets[v]; k < vertex_offsets[v + 1]; ++k) sum += corner_force[vertex_corners[k]].xyz;
  return sum;
}

// Fixed-order tree reduction over the workgroup (halving strides, as icp_reduce.glsl): xyz summed, w
// maximised; every invocation gets the result.
vec4 workgroup_reduce(vec4 value) {
  const uint i = gl_LocalInvocationID.x;
  partial[i] = value;
  barrier();
  for (uint stride = gl_WorkGroupSize.x / 2; stride > 0; stride /= 2) {
    if (i < stride) {
      partial[i] = vec4(partial[i].xyz + partial[i + stride].xyz, max(partial[i].w, partial[i + stride].w));
    }
    barrier();
  }
  const vec4 total = partial[0];
  barrier();  // everyone has read it before the next reduction overwrites it
  return total;
}

// The coarse level for the residual held in z: coarse_vector[2m ..] = C^-1 Z^T r. Z^T r per
// aggregate (force and torque about its centre) by one invocation over its members in fixed
// order, then the dense product row block by row block: no atomics, reproducible.
void coarse_solve() {
  const uint i = gl_LocalInvocationID.x, m = pc.coarse_aggregates, blocks = 2 * m;
  for (uint a = i; a < m; a += gl_WorkGroupSize.x) {
    vec3 force = vec3(0.0), torque = vec3(0.0);
    for (uint k = coarse_map[a]; k < coarse_map[a + 1]; ++k) {
      const uint v = coarse_map[m + 1 + k];
      force += z[v].xyz;
      torque += cross(coarse_basis[v].xyz, z[v].xyz);
    }
    coarse_vector[2 * a] = vec4(force, 0.0);
    coarse_vector[2 * a + 1] = vec4(torque, 0.0);
  }
  sync_buffers();
  for (uint row = i; row < blocks; row += gl_WorkGroupSize.x) {
    vec4 y = vec4(0.0);
    for (uint col = 0; col < blocks; ++col) {
      const uint at = 4 * (row * blocks + col);
      y += mat4(coarse_inverse[at], coarse_inverse[at + 1], coarse_inverse[at + 2], coarse_inverse[at + 3]) *
           coarse_vector[col];
    }
    coarse_vector[blocks + row] = y;
  }
  sync_buffers();
}

// The coarse correction at vertex v: translation + rotation x (position - centre) of its aggregate.
vec3 coarse_correction(uint v) {
  const uint m = pc.coarse_aggregates, a = coarse_map[m + 1 + pc.vertex_count + v];
  return coarse_vector[2 * m + 2 * a].xyz + cross(coarse_vector[2 * m + 2 * a + 1].xyz, coarse_basis[v].xyz);
}

// r = b - K(R) x into the r buffer and z = M^-1 r into z; returns (r.z, r.r, r_last.z).
vec3 residual_pass(bool refresh) {
  tet_pass(true, refresh);
  const bool coarse = pc.coarse_aggregates != 0;
  vec3 local = vec3(0.0);
  for (uint v = gl_LocalInvocationID.x; v < pc.vertex_count; v += gl_WorkGroupSize.x) {
    const vec3 rv = constraint[v].rhs.xyz - constraint_matrix(v) * u[v].xyz - gathered(v);
    if (coarse) {
      z[v] = vec4(rv, 0.0);  // parked: r_last is still needed below
      continue;
    }
    const vec3 zv = preconditioner_matrix(v) * rv;
    local += vec3(dot(rv, zv), dot(rv, rv), dot(r[v].xyz, zv));
    r[v] = vec4(rv, 0.0);
    z[v] = vec4(zv, 0.0);
  }
  if (coarse) {
    sync_buffers();
    coarse_solve();
    for (uint v = gl_LocalInvocationID.x; v < pc.vertex_count; v += gl_WorkGroupSize.x) {
      const vec3 rv = z[v].xyz;
      const vec3 zv = preconditioner_matrix(v) * rv + coarse_correction(v);
      local += vec3(dot(rv, zv), dot(rv, rv), dot(r[v].xyz, zv));
      r[v] = vec4(rv, 0.0);
      z[v] = vec4(zv, 0.0);
    }
  }
  return workgroup_reduce(vec4(local, 0.0)).xyz;
}

void main() {
  const uint first = gl_LocalInvocationID.x, stride = gl_WorkGroupSize.x, n = pc.vertex_count;
  const uint stats_at = FEM_STATS_PER_ROUND * (pc.round + 1);
  // Read before the first barrier; written last.
  const float carried_rz = stats[FEM_STAT_CARRIED_RZ];
  const float carried_small_steps = stats[FEM_STAT_CARRIED_SMALL_STEPS];
  float rz_last = pc.continue_direction != 0 ? carried_rz : 0.0;
  uint small_steps = pc.continue_direction != 0 ? uint(carried_small_steps) : 0u;
  const bool step_test = pc.method == FEM_METHOD_PCG && pc.stop_step > 0.0 && pc.stall_iterations > 0;
  const float rho = pc.chebyshev_half_width / pc.chebyshev_center;
  float omega = 1.0;

  vec3 sums = residual_pass(false);  // the round's rotations come from fem_rotations
  float rz = sums.x, rr = sums.y;
  if (first == 0) stats[stats_at + FEM_STAT_INITIAL_RESIDUAL_SQ] = rr;
  uint done = 0;
  while (done < pc.max_iterations && rr >= pc.stop_residual_sq && rz > 0.0 &&
         !(step_test && small_steps >= pc.stall_iterations)) {
    if (pc.method == FEM_METHOD_PCG) {
      const float beta = rz_last > 0.0 ? max(0.0, (rz - sums.z) / rz_last) : 0.0;
      for (uint v = first; v < n; v += stride) p[v].xyz = z[v].xyz + beta * p[v].xyz;
      sync_buffers();
      tet_pass(false, false);
      vec3 local = vec3(0.0);
      float longest = 0.0;
      for (uint v = first; v < n; v += stride) {
        const vec3 qv = constraint_matrix(v) * p[v].xyz + gathered(v);
        local.xy += vec2(dot(p[v].xyz, qv), dot(r[v].xyz, p[v].xyz));
        longest = max(longest, length(p[v].xyz));
      }
      const vec4 curvature = workgroup_reduce(vec4(local, longest));
      float alpha = curvature.y / curvature.x;
      if (pc.max_step > 0.0) alpha = min(alpha, pc.max_step / curvature.w);
      for (uint v = first; v < n; v += stride) u[v].xyz += alpha * p[v].xyz;
      small_steps = abs(alpha) * curvature.w < pc.stop_step ? small_steps + 1 : 0;
      if (pc.history_offset != 0 && first == 0) {
        stats[pc.history_offset + 2 * done] = alpha;
        if (done > 0) stats[pc.history_offset + 2 * done - 1] = beta;
      }
    } else {
      omega = done == 0 ? 1.0 : (done == 1 ? 2.0 / (2.0 - rho * rho) : 4.0 / (4.0 - rho * rho * omega));
      for (uint v = first; v < n; v += stride) {
        const vec3 last = done == 0 ? u[v].xyz : p[v].xyz;
        p[v].xyz = u[v].xyz;
        u[v].xyz = omega * (u[v].xyz + preconditioner_matrix(v) * r[v].xyz / pc.chebyshev_center - last) + last;
      }
    }
    sync_buffers();
    ++done;
    rz_last = rz;
    sums = residual_pass(pc.rotation_refresh_every != 0 && done % pc.rotation_refresh_every == 0);
    rz = sums.x;
    rr = sums.y;
  }
  if (first == 0) {
    stats[FEM_STAT_CARRIED_RZ] = rz;
    stats[FEM_STAT_CARRIED_SMALL_STEPS] = float(small_steps);
    stats[stats_at + FEM_STAT_FINAL_RESIDUAL_SQ] = rr;
    stats[stats_at + FEM_STAT_ITERATIONS] = float(done);
    stats[stats_at + FEM_STAT_STALLED] = step_test && small_steps >= pc.stall_iterations ? 1.0 : 0.0;
  }
}
