#version 450
#extension GL_GOOGLE_include_directive : require
// See icp.h: one workgroup sums icp.comp's partial sums in a fixed order, then its first lane
// solves and moves the pose (sb::CpuIcp's loop, in double).
#include "grid.glsl"
#include "icp.h"

layout(std430, binding = 0) buffer State { double state[]; };
layout(std430, binding = 1) readonly buffer Partials { double partials[]; };

#define WORKGROUP_SUMS_TERMS ICP_TERMS
#define WORKGROUP_SUMS_LANES ICP_WORKGROUP
#include "workgroup_sums.glsl"

// sin and 1 - cos by their series (GLSL has no double trigonometry): to double rounding for the
// updates ICP takes (well under 0.5 rad), within 1e-10 up to pi.
double sin_series(double x) {
  const double x2 = x * x;
  double sum = 0.0lf;
  for (int k = 21; k >= 1; k -= 2) sum = 1.0lf - x2 * sum / double((k + 1) * (k + 2));
  return x * sum;
}
double one_minus_cos_series(double x) {
  const double x2 = x * x;
  double sum = 0.0lf;
  for (int k = 22; k >= 2; k -= 2) sum = 1.0lf - x2 * sum / double((k + 1) * (k + 2));
  return 0.5lf * x2 * sum;
}

void store_pose(dmat3 R, dvec3 t) {
  for (uint r = 0u; r < 3u; ++r)
    for (uint c = 0u; c < 3u; ++c) state[ICP_STATE_POSE + 3u * r + c] = R[c][r];
  for (uint k = 0u; k < 3u; ++k) state[ICP_STATE_POSE + 9u + k] = t[k];
}

dmat3 load_rotation() {
  dmat3 R;
  for (uint r = 0u; r < 3u; ++r)
    for (uint c = 0u; c < 3u; ++c) R[c][r] = state[ICP_STATE_POSE + 3u * r + c];
  return R;
}

// Solves JtJ x = -Jtr by LDL^T; false where a pivot is not positive or x is not finite.
bool solve_update(out double x[6]) {
  double A[6][6];
  uint term = 0u;
  for (uint a = 0u; a < 6u; ++a)
    for (uint b = a; b < 6u; ++b) {
      A[a][b] = state[ICP_STATE_SUMS + term];
      A[b][a] = A[a][b];
      ++term;
    }
  double L[6][6], D[6];
  for (uint j = 0u; j < 6u; ++j) {
    double d = A[j][j];
    for (uint k = 0u; k < j; ++k) d -= L[j][k] * L[j][k] * D[k];
    if (!(d > 0.0lf)) return false;
    D[j] = d;
    L[j][j] = 1.0lf;
    for (uint i = j + 1u; i < 6u; ++i) {
      double v = A[i][j];
      for (uint k = 0u; k < j; ++k) v -= L[i][k] * L[j][k] * D[k];
      L[i][j] = v / d;
    }
  }
  double y[6];
  for (uint i = 0u; i < 6u; ++i) {
    double v = -state[ICP_STATE_SUMS + ICP_TERM_JTR + i];
    for (uint k = 0u; k < i; ++k) v -= L[i][k] * y[k];
    y[i] = v;
  }
  for (uint i = 0u; i < 6u; ++i) y[i] /= D[i];
  for (int i = 5; i >= 0; --i) {
    double v = y[i];
    for (uint k = uint(i) + 1u; k < 6u; ++k) v -= L[k][i] * x[k];
    x[i] = v;
    if (isnan(v) || isinf(v)) return false;
  }
  return true;
}

void main() {
  const uint status = uint(state[ICP_STATE_STATUS]);
  if (status >= ICP_FAILED_FEW_INLIERS || (status == ICP_CONVERGED && pc.mode == ICP_MODE_ITERATE)) return;
  const uint lane = gl_LocalInvocationID.x;
  for (uint term = 0u; term < ICP_TERMS; ++term) {
    double sum = 0.0lf;
    for (uint g = lane; g < pc.group_count; g += ICP_WORKGROUP) sum += partials[g * ICP_TERMS + term];
    put_term(term, sum);
  }
  sum_lanes();
  if (lane != 0u) return;

  if (pc.mode == ICP_MODE_CENTRE) {
    const double count = max(lane_total(3u), 1.0lf);
    for (uint k = 0u; k < 3u; ++k) state[ICP_STATE_CENTRE + k] = lane_total(k) / count;
    return;
  }
  for (uint term = 0u; term < ICP_TERMS; ++term) state[ICP_STATE_SUMS + term] = lane_total(term);
  if (pc.mode == ICP_MODE_FINAL) return;

  state[ICP_STATE_ITERATIONS] += 1.0lf;
  if (lane_total(ICP_TERM_INLIERS) < 6.0lf) {
    state[ICP_STATE_STATUS] = double(ICP_FAILED_FEW_INLIERS);
    return;
  }
  double x[6];
  if (!solve_update(x)) {
    state[ICP_STATE_STATUS] = double(ICP_FAILED_DEGENERATE);
    return;
  }
  const dvec3 omega = dvec3(x[0], x[1], x[2]), v = dvec3(x[3], x[4], x[5]);
  const double angle = length(omega);
  dmat3 dR = dmat3(1.0lf);
  if (angle > 0.0lf) {
    const dvec3 k = omega / angle;
    const double s = sin_series(angle), c1 = one_minus_cos_series(angle);
    const dmat3 K = dmat3(0.0lf, k.z, -k.y, -k.z, 0.0lf, k.x, k.y, -k.x, 0.0lf);  // columns: [k]x
    dR = dmat3(1.0lf) + s * K + c1 * (K * K);
  }
  // Template-frame update p' = dR (p - c) + c + v after camera -> template, so the pose
  // (template -> camera) becomes pose * delta^-1 with delta = (dR, c - dR c + v).
  const dvec3 centre = dvec3(state[ICP_STATE_CENTRE], state[ICP_STATE_CENTRE + 1u], state[ICP_STATE_CENTRE + 2u]);
  const dvec3 delta_t = centre - dR * centre + v;
  const dmat3 R = load_rotation();
  const dvec3 t = dvec3(state[ICP_STATE_POSE + 9u], state[ICP_STATE_POSE + 10u], state[ICP_STATE_POSE + 11u]);
  const dmat3 inverse = transpose(dR);
  store_pose(R * inverse, R * (-(inverse * delta_t)) + t);
  if (angle < state[ICP_STATE_ROTATION_TOLERANCE] && length(v) < state[ICP_STATE_TRANSLATION_TOLERANCE])
    state[ICP_STATE_STATUS] = double(ICP_CONVERGED);
}
