#version 450
#extension GL_GOOGLE_include_directive : require
// See medial_axis.h: workgroup k fits slice k (sb::slice_medial_axis is the reference); the
// workgroup after the last packs the kept flags. Control flow is uniform in a workgroup
// (every loop bound is the workgroup's), so every lane reaches every barrier.
#include "grid.glsl"
#include "medial_axis.h"

layout(std430, binding = MEDIAL_BINDING_PARAMETERS) readonly buffer Parameters { double parameters[]; };
layout(std430, binding = MEDIAL_BINDING_SAMPLES) readonly buffer Samples { dvec4 samples[]; };
layout(std430, binding = MEDIAL_BINDING_SLICE_OF) readonly buffer SliceOf { uint slice_of[]; };
layout(std430, binding = MEDIAL_BINDING_COUNTS) readonly buffer Counts { uint counts[]; };
layout(std430, binding = MEDIAL_BINDING_MEMBERS) buffer Members { uint members[]; };
layout(std430, binding = MEDIAL_BINDING_RESIDUALS) buffer Residuals { double residuals[]; };
layout(std430, binding = MEDIAL_BINDING_SLICES) writeonly buffer Slices { dvec4 slices[]; };
layout(std430, binding = MEDIAL_BINDING_KEPT) writeonly buffer Kept { uint kept[]; };

const uint kLanes = MEDIAL_WORKGROUP;
shared uint scan[kLanes];
shared double sums[9u * kLanes];
shared dvec3 solved;
shared double ranked[2];

uint lane() { return gl_LocalInvocationID.x; }

// Slice k's points into members[base ...], in point order: each chunk's flags prefix-summed
// across the lanes (Hillis-Steele), so each member's place needs no atomic.
void gather(uint k, uint base, uint count) {
  uint written = 0u;
  for (uint chunk = 0u; chunk < pc.point_count && written < count; chunk += kLanes) {
    const uint i = chunk + lane();
    const uint flag = i < pc.point_count && slice_of[i] == k ? 1u : 0u;
    scan[lane()] = flag;
    barrier();
    for (uint step = 1u; step < kLanes; step <<= 1u) {
      const uint add = lane() >= step ? scan[lane() - step] : 0u;
      barrier();
      scan[lane()] += add;
      barrier();
    }
    if (flag == 1u) members[base + written + scan[lane()] - 1u] = i;
    written += scan[kLanes - 1u];
    barrier();
  }
  memoryBarrierBuffer();
  barrier();
}

// The least-squares point of the members' planes with the prior's pull (trimmed: only those
// whose residual is at most `cut`): the normal equations summed in a fixed order, then solved
// by Cholesky (they are positive definite: the prior adds to the diagonal).
dvec3 fit(uint base, uint count, bool trimmed, double cut) {
  const double pw = parameters[MEDIAL_PRIOR_WEIGHT];
  double a[9] = double[9](0.0lf, 0.0lf, 0.0lf, 0.0lf, 0.0lf, 0.0lf, 0.0lf, 0.0lf, 0.0lf);
  for (uint j = lane(); j < count; j += kLanes) {
    if (trimmed && !(residuals[base + j] <= cut)) continue;
    const uint i = members[base + j];
    const dvec4 point_s = samples[3u * i], normal_depth = samples[3u * i + 1u], prior = samples[3u * i + 2u];
    const dvec3 n = normal_depth.xyz;
    const double h = dot(n, point_s.xyz) - normal_depth.w;
    a[0] += n.x * n.x + pw;
    a[1] += n.x * n.y;
    a[2] += n.x * n.z;
    a[3] += n.y * n.y + pw;
    a[4] += n.y * n.z;
    a[5] += n.z * n.z + pw;
    a[6] += n.x * h + pw * prior.x;
    a[7] += n.y * h + pw * prior.y;
    a[8] += n.z * h + pw * prior.z;
  }
  for (uint q = 0u; q < 9u; ++q) sums[9u * lane() + q] = a[q];
  barrier();
  for (uint stride = kLanes / 2u; stride > 0u; stride >>= 1u) {
    if (lane() < stride)
      for (uint q = 0u; q < 9u; ++q) sums[9u * lane() + q] += sums[9u * (lane() + stride) + q];
    barrier();
  }
  if (lane() == 0u) {
    const double l00 = sqrt(sums[0]);
    const double l10 = sums[1] / l00, l20 = sums[2] / l00;
    const double l11 = sqrt(sums[3] - l10 * l10);
    const double l21 = (sums[4] - l20 * l10) / l11;
    const double l22 = sqrt(sums[5] - l20 * l20 - l21 * l21);
    const double y0 = sums[6] / l00, y1 = (sums[7] - l10 * y0) / l11, y2 = (sums[8] - l20 * y0 - l21 * y1) / l22;
    const double x2 = y2 / l22, x1 = (y1 - l21 * x2) / l11, x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    solved = dvec3(x0, x1, x2);
  }
  barrier();
  return solved;
}

void measure_residuals(uint base, uint count, dvec3 c) {
  for (uint j = lane(); j < count; j += kLanes) {
    const uint i = members[base + j];
    const dvec4 normal_depth = samples[3u * i + 1u];
    residuals[base + j] = abs(dot(normal_depth.xyz, samples[3u * i].xyz - c) - normal_depth.w);
  }
  memoryBarrierBuffer();
  barrier();
}

// The residuals' median (sb::median: the middle one, or the mean of the two middle ones), by
// rank: a value is at rank r where fewer than r+1 are below it and more than r are at most it;
// of equal values only the first writes.
double median_residual(uint base, uint count) {
  const uint high = count / 2u, low = count % 2u == 1u ? high : high - 1u;
  for (uint j = lane(); j < count; j += kLanes) {
    const double r = residuals[base + j];
    uint below = 0u, equal = 0u, equal_before = 0u;
    for (uint q = 0u; q < count; ++q) {
      const double x = residuals[base + q];
      if (x < r) ++below;
      if (x == r) {
        ++equal;
        if (q < j) ++equal_before;
      }
    }
    if (equal_before != 0u) continue;
    if (below <= low && low < below + equal) ranked[0] = r;
    if (below <= high && high < below + equal) ranked[1] = r;
  }
  barrier();
  const double m = 0.5lf * (ranked[0] + ranked[1]);
  barrier();
  return m;
}

void pack_kept() {
  for (uint w = lane(); w < pc.word_count; w += kLanes) {
    uint word = 0u;
    for (uint b = 0u; b < 32u; ++b) {
      const uint i = 32u * w + b;
      if (i < pc.point_count && slice_of[i] != MEDIAL_DROPPED) word |= 1u << b;
    }
    kept[w] = word;
  }
}

void main() {
  const uint k = sb_workgroup_index();
  if (k > pc.slice_count) return;  // the grid's spare workgroups (grid.glsl)
  if (k == pc.slice_count) {
    pack_kept();
    return;
  }
  uint base = 0u;
  for (uint q = 0u; q < k; ++q) base += counts[q];
  const uint count = counts[k];
  dvec3 c = dvec3(0.0lf);
  double spread = 0.0lf;
  if (count > 0u) {
    gather(k, base, count);
    c = fit(base, count, false, 0.0lf);
    measure_residuals(base, count, c);
    const double cut = 3.0lf * max(median_residual(base, count), 1e-4lf);
    c = fit(base, count, true, cut);
    measure_residuals(base, count, c);
    spread = median_residual(base, count);
  }
  if (lane() == 0u) {
    slices[2u * k] = dvec4(c, double(count));
    slices[2u * k + 1u] = dvec4(spread, 0.0lf, 0.0lf, 0.0lf);
  }
}
