#version 450
#extension GL_GOOGLE_include_directive : require
// One round of the linear solve with the rotations fixed: r = b - K x from the current x, then up
// to pc.max_iterations of block-Jacobi PCG or Chebyshev, ending early once |r|^2 is below
// pc.stop_residual_sq. Dispatched as ONE persistent workgroup that loops with barriers: the
// mesh is small (thousands of vertices), and one dispatch per iteration would cost more than
// the iteration. Invocation i owns tets i, i + WG, ... and vertices i, i + WG, ...
//
// K p, matrix-free: per tet, with F = sum_b p_b g_b^T and G = F R^T (the gradient in the rotated
// frame), the corner forces are V P R g_a with the linear stress P = mu (G + G^T) + lambda tr(G) I;
// for the residual G - I replaces G, which also subtracts R K_e X. Each vertex then gathers its
// corners through the CSR list in a fixed order (no atomics) and adds W p. Dot products: each
// invocation sums its own vertices in index order, then a shared-memory tree: bitwise
// reproducible for a given workgroup size.
//
// PCG across rounds: the refresh changes K, so a round recomputes the true residual and, with
// pc.continue_direction, keeps the last direction with the Polak-Ribiere+ coefficient
// beta = max(0, z.(r - r_last) / (r_last.z_last)), as nonlinear CG would (b - K(R(x)) x is the
// exact negative gradient of the corotated energy). Restarting from p = z every round instead
// throws away the slow bending modes CG had built up and stalled at millimetres.
//
// lavapipe ends every loop of an invocation once 65,535 iterations were counted over ALL its
// loops (LP_MAX_TGSI_LOOP_ITERATIONS, shared by every loop of a shader): the host keeps rounds
// short enough (GpuCorotationalSolver::max_round_iterations).
#include "grid.glsl"
#include "fem_common.glsl"

shared vec3 partial[gl_WorkGroupSize.x];

// Buffer writes of every invocation visible to all of them.
void sync_buffers() {
  memoryBarrierBuffer();
  barrier();
}

// Corner forces of the positions x (elastic force, rest shape subtracted) or of the direction p.
void tet_pass(bool positions) {
  for (uint t = gl_LocalInvocationID.x; t < pc.tet_count; t += gl_WorkGroupSize.x) {
    const ivec4 v = tet_vertices[t];
    const mat3 f = positions ? tet_gradient_of(t, x[v.x].xyz, x[v.y].xyz, x[v.z].xyz, x[v.w].xyz)
                             : tet_gradient_of(t, p[v.x].xyz, p[v.y].xyz, p[v.z].xyz, p[v.w].xyz);
    const mat3 rot = tet_rotation_matrix(t);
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

// Fixed-order tree sum over the workgroup (the pattern of reduce_sum.comp); every invocation
// gets the total.
vec3 workgroup_sum(vec3 value) {
  const uint i = gl_LocalInvocationID.x;
  partial[i] = value;
  barrier();
  for (uint stride = gl_WorkGroupSize.x / 2; stride > 0; stride /= 2) {
    if (i < stride) partial[i] += partial[i + stride];
    barrier();
  }
  const vec3 total = partial[0];
  barrier();  // everyone has read it before the next sum overwrites it
  return total;
}

void main() {
  const uint first = gl_LocalInvocationID.x, stride = gl_WorkGroupSize.x, n = pc.vertex_count;
  const bool pcg = pc.method == FEM_METHOD_PCG;
  const uint stats_at = FEM_STATS_PER_ROUND * (pc.round + 1);
  // Chebyshev (Saad, Iterative Methods, Alg. 12.1) on D^-1 K with spectrum in center +- half_width.
  const float sigma = pc.chebyshev_center / pc.chebyshev_half_width;
  float rho = 1.0 / sigma;
  const float carried_rz = stats[FEM_STAT_CARRIED_RZ];  // read before tet_pass's barrier; written last

  tet_pass(true);
  vec3 local = vec3(0.0);
  for (uint v = first; v < n; v += stride) {
    const vec3 rv = constraint[v].rhs.xyz - constraint_matrix(v) * x[v].xyz - gathered(v);
    const vec3 zv = preconditioner_matrix(v) * rv;
    local += vec3(dot(rv, zv), dot(rv, rv), dot(r[v].xyz, zv));
    r[v] = vec4(rv, 0.0);
  }
  vec3 sums = workgroup_sum(local);
  float rz = sums.x, rr = sums.y;
  const float restart_beta =
      pcg && pc.continue_direction != 0 && carried_rz > 0.0 ? max(0.0, (rz - sums.z) / carried_rz) : 0.0;
  for (uint v = first; v < n; v += stride) {
    const vec3 zv = preconditioner_matrix(v) * r[v].xyz;
    p[v].xyz = pcg ? zv + restart_beta * p[v].xyz : zv / pc.chebyshev_center;
  }
  if (first == 0) stats[stats_at + FEM_STAT_INITIAL_RESIDUAL_SQ] = rr;

  uint done = 0;
  while (done < pc.max_iterations && rr >= pc.stop_residual_sq && rz > 0.0) {
    sync_buffers();
    tet_pass(false);
    float pq = 0.0;
    for (uint v = first; v < n; v += stride) {
      const vec3 qv = constraint_matrix(v) * p[v].xyz + gathered(v);
      q[v] = vec4(qv, 0.0);
      pq += dot(p[v].xyz, qv);
    }
    local = vec3(0.0);
    if (pcg) {
      const float alpha = rz / workgroup_sum(vec3(pq, 0.0, 0.0)).x;
      for (uint v = first; v < n; v += stride) {
        x[v].xyz += alpha * p[v].xyz;
        r[v].xyz -= alpha * q[v].xyz;
        const vec3 zv = preconditioner_matrix(v) * r[v].xyz;
        local.xy += vec2(dot(r[v].xyz, zv), dot(r[v].xyz, r[v].xyz));
      }
      sums = workgroup_sum(local);
      const float beta = sums.x / rz;
      rz = sums.x;
      rr = sums.y;
      for (uint v = first; v < n; v += stride) p[v].xyz = preconditioner_matrix(v) * r[v].xyz + beta * p[v].xyz;
      if (pc.history_offset != 0 && first == 0) {
        stats[pc.history_offset + 2 * done] = alpha;
        stats[pc.history_offset + 2 * done + 1] = beta;
      }
    } else {
      const float next_rho = 1.0 / (2.0 * sigma - rho);
      for (uint v = first; v < n; v += stride) {
        x[v].xyz += p[v].xyz;
        r[v].xyz -= q[v].xyz;
        const vec3 zv = preconditioner_matrix(v) * r[v].xyz;
        p[v].xyz = next_rho * rho * p[v].xyz + (2.0 * next_rho / pc.chebyshev_half_width) * zv;
        local.y += dot(r[v].xyz, r[v].xyz);
      }
      rho = next_rho;
      // Chebyshev needs no dot products; the stopping test takes one every 32 iterations.
      if ((done + 1) % 32 == 0 || done + 1 == pc.max_iterations) rr = workgroup_sum(local).y;
    }
    ++done;
  }
  if (first == 0) {
    stats[FEM_STAT_CARRIED_RZ] = rz;
    stats[stats_at + FEM_STAT_FINAL_RESIDUAL_SQ] = rr;
    stats[stats_at + FEM_STAT_ITERATIONS] = float(done);
  }
}
