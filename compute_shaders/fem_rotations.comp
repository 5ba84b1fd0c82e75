#version 450
#extension GL_GOOGLE_include_directive : require
// One invocation per tet: the rotation of F = sum_a x_a g_a^T by the iterative extraction of
// Mueller, Bender, Chentanez and Macklin ("A Robust Method to Extract the Rotational Part of
// Deformations", 2016), warm-started from the tet's previous rotation: rotate R by
// omega = sum_i r_i x f_i / (|sum_i r_i . f_i| + eps) (r_i, f_i the columns of R and F) until
// |omega| is below float resolution. Its fixed point maximises tr(R^T F), the polar rotation
// the CPU reference gets from the SVD, whenever det F > 0 (inverted tets differ; see README).
#include "grid.glsl"
#include "fem_common.glsl"

vec4 quaternion_multiply(vec4 a, vec4 b) {
  return vec4(a.w * b.xyz + b.w * a.xyz + cross(a.xyz, b.xyz), a.w * b.w - dot(a.xyz, b.xyz));
}

mat3 quaternion_matrix(vec4 q) {
  const float x = q.x, y = q.y, z = q.z, w = q.w;
  return mat3(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w),
              2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w),
              2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y));
}

void main() {
  const uint t = sb_global_index();
  if (t >= pc.tet_count) return;
  const ivec4 v = tet_vertices[t];
  const mat3 f = tet_gradient_of(t, x[v.x].xyz, x[v.y].xyz, x[v.z].xyz, x[v.w].xyz);
  vec4 quat = pc.reset_rotations != 0 ? vec4(0.0, 0.0, 0.0, 1.0) : tet_rotation[t].quaternion;
  mat3 rot = quaternion_matrix(quat);
  for (uint k = 0; k < pc.rotation_iterations; ++k) {
    const vec3 omega = (cross(rot[0], f[0]) + cross(rot[1], f[1]) + cross(rot[2], f[2])) /
                       (abs(dot(rot[0], f[0]) + dot(rot[1], f[1]) + dot(rot[2], f[2])) + 1e-30);
    const float angle = length(omega);
    if (angle < 1e-7) break;  // float resolution of a rotation
    quat = normalize(quaternion_multiply(vec4(sin(0.5 * angle) / angle * omega, cos(0.5 * angle)), quat));
    rot = quaternion_matrix(quat);
  }
  tet_rotation[t].quaternion = quat;
  for (int c = 0; c < 3; ++c) tet_rotation[t].columns[c] = vec4(rot[c], 0.0);
}
