// Buffers, the solve's state and the per-tet algebra shared by the fem_*.comp kernels (layout in
// fem.h). Each kernel is one step of a PCG iteration over many workgroups; the batch's barrier
// between dispatches is what makes one step's writes visible to the next.
#ifndef SB_FEM_COMMON_GLSL
#define SB_FEM_COMMON_GLSL
#include "fem.h"

struct TetRotation {
  vec4 quaternion;  // (x, y, z, w), the Mueller et al. iteration's warm start
  vec4 columns[3];  // R
};
struct VertexConstraint {
  vec4 w[3];  // W = sum weight * (I or a a^T), columns
  vec4 rhs;   // W (t - x_ref) + f
};

layout(std430, binding = FEM_BINDING_TET_VERTICES) readonly buffer TetVertices { ivec4 tet_vertices[]; };
layout(std430, binding = FEM_BINDING_TET_REST) readonly buffer TetRest { vec4 tet_rest[]; };
layout(std430, binding = FEM_BINDING_TET_ROTATION) buffer TetRotations { TetRotation tet_rotation[]; };
layout(std430, binding = FEM_BINDING_CORNER_FORCE) buffer CornerForces { vec4 corner_force[]; };
layout(std430, binding = FEM_BINDING_VERTEX_OFFSETS) readonly buffer VertexOffsets { uint vertex_offsets[]; };
layout(std430, binding = FEM_BINDING_VERTEX_CORNERS) readonly buffer VertexCorners { uint vertex_corners[]; };
layout(std430, binding = FEM_BINDING_CONSTRAINT) readonly buffer Constraints { VertexConstraint constraint[]; };
layout(std430, binding = FEM_BINDING_PRECONDITIONER) buffer Preconditioner { vec4 preconditioner[]; };
layout(std430, binding = FEM_BINDING_X_REF) readonly buffer Reference { vec4 x_ref[]; };
layout(std430, binding = FEM_BINDING_U) buffer Correction { vec4 u[]; };
layout(std430, binding = FEM_BINDING_R) buffer Residual { vec4 r[]; };
layout(std430, binding = FEM_BINDING_P) buffer Direction { vec4 p[]; };
layout(std430, binding = FEM_BINDING_STATE) buffer State { uint state[]; };
layout(std430, binding = FEM_BINDING_Z) buffer Preconditioned { vec4 z[]; };
layout(std430, binding = FEM_BINDING_COARSE_MAP) readonly buffer CoarseMap { uint coarse_map[]; };
layout(std430, binding = FEM_BINDING_COARSE_BASIS) readonly buffer CoarseBasis { vec4 coarse_basis[]; };
layout(std430, binding = FEM_BINDING_COARSE_INVERSE) readonly buffer CoarseInverse { vec4 coarse_inverse[]; };
layout(std430, binding = FEM_BINDING_COARSE_VECTOR) buffer CoarseVector { vec4 coarse_vector[]; };
layout(std430, binding = FEM_BINDING_PARTIALS) buffer Partials { vec4 partials[]; };
layout(std430, binding = FEM_BINDING_COARSE_ROTATION) readonly buffer CoarseRotation { vec4 coarse_rotation[]; };

mat3 aggregate_rotation(uint a) {
  return mat3(coarse_rotation[3 * a].xyz, coarse_rotation[3 * a + 1].xyz, coarse_rotation[3 * a + 2].xyz);
}

bool solve_done() { return state[FEM_STATE_DONE] != FEM_DONE_NOT; }
float state_float(uint word) { return uintBitsToFloat(state[word]); }

// Fixed-order tree reduction over the workgroup (halving strides): xyz summed, w maximised; the
// result is in shared_sums[0] for every invocation. Bitwise reproducible for a workgroup size.
shared vec4 shared_sums[gl_WorkGroupSize.x];
vec4 workgroup_reduce(vec4 value) {
  const uint i = gl_LocalInvocationID.x;
  shared_sums[i] = value;
  barrier();
  for (uint stride = gl_WorkGroupSize.x / 2; stride > 0; stride /= 2) {
    if (i < stride) {
      shared_sums[i] = vec4(shared_sums[i].xyz + shared_sums[i + stride].xyz, max(shared_sums[i].w, shared_sums[i + stride].w));
    }
    barrier();
  }
  return shared_sums[0];
}

// The corner forces of a tet (4 vec4 at 4 t) and each vertex's sum of its corners, in the CSR
// list's fixed order (no atomics).
vec3 gathered(uint v) {
  vec3 sum = vec3(0.0);
  for (uint k = vertex_offsets[v]; k < vertex_offsets[v + 1]; ++k) sum += corner_force[vertex_corners[k]].xyz;
  return sum;
}

mat3 tet_gradients(uint t) {  // columns g1, g2, g3
  return mat3(tet_rest[3 * t].xyz, tet_rest[3 * t + 1].xyz, tet_rest[3 * t + 2].xyz);
}

mat3 tet_rotation_matrix(uint t) {
  return mat3(tet_rotation[t].columns[0].xyz, tet_rotation[t].columns[1].xyz, tet_rotation[t].columns[2].xyz);
}

// sum_a v_a g_a^T over the tet's corners, from edge differences (sum_a g_a = 0), so positions of
// metre size lose nothing to cancellation beyond their own rounding.
mat3 tet_gradient_of(uint t, vec3 v0, vec3 v1, vec3 v2, vec3 v3) {
  const mat3 g = tet_gradients(t);
  return outerProduct(v1 - v0, g[0]) + outerProduct(v2 - v0, g[1]) + outerProduct(v3 - v0, g[2]);
}

// F of the positions x_ref + u. The reference's edges are exact in float (nearby values) and u
// is small, so F resolves positions far more finely than a float x would.
mat3 position_gradient(uint t) {
  const ivec4 v = tet_vertices[t];
  const vec3 r0 = x_ref[v.x].xyz, u0 = u[v.x].xyz;
  const mat3 g = tet_gradients(t);
  return outerProduct((x_ref[v.y].xyz - r0) + (u[v.y].xyz - u0), g[0]) +
         outerProduct((x_ref[v.z].xyz - r0) + (u[v.z].xyz - u0), g[1]) +
         outerProduct((x_ref[v.w].xyz - r0) + (u[v.w].xyz - u0), g[2]);
}

mat3 constraint_matrix(uint v) {
  return mat3(constraint[v].w[0].xyz, constraint[v].w[1].xyz, constraint[v].w[2].xyz);
}

mat3 preconditioner_matrix(uint v) {
  return mat3(preconditioner[3 * v].xyz, preconditioner[3 * v + 1].xyz, preconditioner[3 * v + 2].xyz);
}

vec4 quaternion_multiply(vec4 a, vec4 b) {
  return vec4(a.w * b.xyz + b.w * a.xyz + cross(a.xyz, b.xyz), a.w * b.w - dot(a.xyz, b.xyz));
}

mat3 quaternion_matrix(vec4 q) {
  const float x = q.x, y = q.y, z = q.z, w = q.w;
  return mat3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w),
              2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w),
              2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y));
}

// The rotation of F by the iterative extraction of Mueller, Bender, Chentanez and Macklin ("A
// Robust Method to Extract the Rotational Part of Deformations", 2016) from the tet's stored
// rotation (or the mesh's rigid rotation, pc.start_rotation): rotate R by omega = sum_i r_i x
// f_i / (|sum_i r_i . f_i| + eps) (r_i, f_i the columns of R and F) until |omega| is below float
// resolution. Its fixed point maximises tr(R^T F), the polar rotation the CPU reference gets
// from the SVD, whenever det F > 0 (inverted tets differ; see fem_gpu/README.md). The step's
// angle is the ratio of the two sums' sizes, capped at pi: where R is about 120 degrees from F
// the dot sum is near 0, and |omega| itself overflowed float (a NaN rotation: a frame that a
// global alignment had turned far failed so). Stores and returns R.
mat3 refresh_rotation(uint t, mat3 f, bool from_start) {
  vec4 quat = from_start ? vec4(pc.start_rotation_x, pc.start_rotation_y, pc.start_rotation_z, pc.start_rotation_w)
                         : tet_rotation[t].quaternion;
  mat3 rot = quaternion_matrix(quat);
  for (uint k = 0; k < pc.rotation_iterations; ++k) {
    const vec3 turn = cross(rot[0], f[0]) + cross(rot[1], f[1]) + cross(rot[2], f[2]);
    const float turn_length = length(turn);  // at most 3 |F|: no overflow
    const float angle = min(turn_length / (abs(dot(rot[0], f[0]) + dot(rot[1], f[1]) + dot(rot[2], f[2])) + 1e-30),
                            3.14159265);
    if (angle < 1e-7) break;
    quat = normalize(quaternion_multiply(vec4(sin(0.5 * angle) / turn_length * turn, cos(0.5 * angle)), quat));
    rot = quaternion_matrix(quat);
  }
  tet_rotation[t].quaternion = quat;
  for (int c = 0; c < 3; ++c) tet_rotation[t].columns[c] = vec4(rot[c], 0.0);
  return rot;
}

// The coarse correction at vertex v: translation + rotation x (position - centre) of its
// aggregate, from coarse_vector's second half (fem_coarse, stage FEM_STAGE_COARSE_SOLVE), turned
// from the frame C was factored in into the aggregate's present one.
vec3 coarse_correction(uint v) {
  const uint m = pc.coarse_aggregates, a = coarse_map[m + 1 + pc.vertex_count + v];
  const mat3 q = aggregate_rotation(a);
  return q * coarse_vector[2 * m + 2 * a].xyz + cross(q * coarse_vector[2 * m + 2 * a + 1].xyz, coarse_basis[v].xyz);
}

#endif
