#version 450
#extension GL_GOOGLE_include_directive : require
// SGM, step 1 and 2: rectification of both images with integer bilinear weights, and the census
// transform of the region's rows (the CPU reference is reconstruction/sgm.cpp).
#include "grid.glsl"
#include "sgm.h"

layout(std430, binding = SGM_IMAGE_BINDING_RAW) readonly buffer Raw { uint raw_words[]; };
layout(std430, binding = SGM_IMAGE_BINDING_MAPS) readonly buffer Maps { vec2 maps[]; };
layout(std430, binding = SGM_IMAGE_BINDING_RECTIFIED) buffer Rectified { uint rectified[]; };
layout(std430, binding = SGM_IMAGE_BINDING_CENSUS) writeonly buffer Census { uint census[]; };

// Grey level of camera `image` (0 left, 1 right) at (x, y); 0 off the image, as cv::remap.
int raw_pixel(uint image, int x, int y) {
  if (x < 0 || y < 0 || x >= int(pc.width) || y >= int(pc.height)) return 0;
  const uint words_per_image = (pc.width * pc.height + 3u) / 4u;
  const uint idx = uint(y) * pc.width + uint(x);
  return int((raw_words[image * words_per_image + (idx >> 2)] >> (8u * (idx & 3u))) & 0xffu);
}

void rectify(uint item) {
  const uint pixels = pc.width * pc.height;
  const uint image = item / pixels;
  const vec2 source = maps[item];
  const float fx0 = floor(source.x), fy0 = floor(source.y);
  const int one = 1 << SGM_WEIGHT_BITS;
  const int wx = int(floor((source.x - fx0) * float(one) + 0.5));
  const int wy = int(floor((source.y - fy0) * float(one) + 0.5));
  const int x = int(fx0), y = int(fy0);
  const int sum = (one - wx) * (one - wy) * raw_pixel(image, x, y) + wx * (one - wy) * raw_pixel(image, x + 1, y) +
                  (one - wx) * wy * raw_pixel(image, x, y + 1) + wx * wy * raw_pixel(image, x + 1, y + 1);
  rectified[item] = uint((sum + (1 << (2 * SGM_WEIGHT_BITS - 1))) >> (2 * SGM_WEIGHT_BITS));
}

uint rectified_at(uint base, int x, int y) {
  const int cx = clamp(x, 0, int(pc.width) - 1), cy = clamp(y, 0, int(pc.height) - 1);
  return rectified[base + uint(cy) * pc.width + uint(cx)];
}

void census_of(uint item) {
  const uint row_pixels = pc.width * pc.rh;
  const uint image = item / row_pixels;
  const uint rest = item - image * row_pixels;
  const int x = int(rest % pc.width), y = int(pc.y0 + rest / pc.width);
  const uint base = image * pc.width * pc.height;
  const uint centre = rectified_at(base, x, y);
  uint bits = 0u, bit = 0u;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) {
      if (dx == 0 && dy == 0) continue;
      if (rectified_at(base, x + dx, y + dy) > centre) bits |= 1u << bit;
      ++bit;
    }
  census[base + uint(y) * pc.width + uint(x)] = bits;
}

void main() {
  const uint item = sb_global_index();
  if (item >= pc.item_count) return;
  if (pc.mode == SGM_MODE_RECTIFY)
    rectify(item);
  else
    census_of(item);
}
