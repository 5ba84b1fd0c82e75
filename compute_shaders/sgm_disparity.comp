#version 450
#extension GL_GOOGLE_include_directive : require
// SGM, steps 4 and 5: winner-take-all of the left and the right image from the cost sums, then
// the left-right check and the 3x3 median (the CPU reference is reconstruction/sgm.cpp).
#include "grid.glsl"
#include "sgm.h"

layout(std430, binding = SGM_DISPARITY_BINDING_SUMS) readonly buffer Sums { uint sums[]; };
layout(std430, binding = SGM_DISPARITY_BINDING_LEFT_BEST) buffer LeftBest { int left_best[]; };
layout(std430, binding = SGM_DISPARITY_BINDING_SUBPIXEL) buffer Subpixel { float subpixel[]; };
layout(std430, binding = SGM_DISPARITY_BINDING_RIGHT_BEST) buffer RightBest { int right_best[]; };
layout(std430, binding = SGM_DISPARITY_BINDING_DISPARITY) writeonly buffer Disparity { float disparity[]; };

const uint kFar = 0x7fffffffu;
const int kInvalid = int(SGM_INVALID);

// The sum of region pixel (lx, ly) at disparity index k.
uint sum_at(uint lx, uint ly, uint k) {
  const uint word = sums[(ly * pc.rw + lx) * pc.pairs + (k >> 1)];
  return (word >> (16u * (k & 1u))) & 0xffffu;
}

void select_left(uint item) {
  const uint lx = item % pc.rw, ly = item / pc.rw;
  uint best = 0u, best_sum = sum_at(lx, ly, 0u);
  for (uint k = 1u; k < pc.disparities; ++k) {
    const uint s = sum_at(lx, ly, k);
    if (s < best_sum) {
      best = k;
      best_sum = s;
    }
  }
  uint second = kFar;
  for (uint k = 0u; k < pc.disparities; ++k)
    if (abs(int(k) - int(best)) > 1) second = min(second, sum_at(lx, ly, k));
  left_best[item] = kInvalid;
  subpixel[item] = 0.0;
  const int xr = int(pc.x0 + lx) - (pc.dmin + int(best));
  if (best == 0u || best == pc.disparities - 1u || xr < 0 || xr >= int(pc.width)) return;
  // Sums stay below 2^16, so the products fit in 32 bits.
  if (second != kFar && second * (100u - pc.uniqueness) < best_sum * 100u) return;
  left_best[item] = int(best);
  const int a = int(sum_at(lx, ly, best - 1u)), b = int(best_sum), c = int(sum_at(lx, ly, best + 1u));
  const int denominator = 2 * (a + c - 2 * b);
  const float offset = denominator > 0 ? float(a - c) / float(denominator) : 0.0;
  subpixel[item] = float(pc.dmin + int(best)) + offset;
}

void select_right(uint item) {
  const uint column = item % pc.right_w, ly = item / pc.right_w;
  const int xr = pc.right_x0 + int(column);
  int best = kInvalid;
  uint best_sum = 0u;
  for (uint k = 0u; k < pc.disparities; ++k) {
    const int x = xr + pc.dmin + int(k);
    if (x < int(pc.x0) || x >= int(pc.x0 + pc.rw)) continue;
    const uint s = sum_at(uint(x) - pc.x0, ly, k);
    if (best == kInvalid || s < best_sum) {
      best = int(k);
      best_sum = s;
    }
  }
  right_best[item] = best;
}

bool checked(int lx, int ly) {
  const int k = left_best[uint(ly) * pc.rw + uint(lx)];
  if (k == kInvalid) return false;
  const int column = int(pc.x0) + lx - (pc.dmin + k) - pc.right_x0;
  if (column < 0 || column >= int(pc.right_w)) return false;
  const int kr = right_best[uint(ly) * pc.right_w + uint(column)];
  return kr != kInvalid && uint(abs(k - kr)) <= pc.lr_max_diff;
}

void check_and_filter(uint item) {
  const int lx = int(item % pc.rw), ly = int(item / pc.rw);
  disparity[item] = uintBitsToFloat(0x7fc00000u);  // NaN: no disparity
  if (!checked(lx, ly)) return;
  float values[9];
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int xx = lx + dx, yy = ly + dy;
      if (pc.median == 0u && (dx != 0 || dy != 0)) continue;
      if (xx < 0 || yy < 0 || xx >= int(pc.rw) || yy >= int(pc.rh) || !checked(xx, yy)) continue;
      // Insertion in ascending order: the median is a selection, exact on both sides.
      const float v = subpixel[uint(yy) * pc.rw + uint(xx)];
      int i = n++;
      while (i > 0 && values[i - 1] > v) {
        values[i] = values[i - 1];
        --i;
      }
      values[i] = v;
    }
  disparity[item] = values[(n - 1) / 2];
}

void main() {
  const uint item = sb_global_index();
  if (item >= pc.item_count) return;
  if (pc.mode == SGM_MODE_SELECT_LEFT)
    select_left(item);
  else if (pc.mode == SGM_MODE_SELECT_RIGHT)
    select_right(item);
  else
    check_and_filter(item);
}
