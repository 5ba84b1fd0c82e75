#version 450
#extension GL_GOOGLE_include_directive : require
// SGM's cloud: each valid disparity reprojected into camera 0's frame, in the depth range, with
// the left camera pixel it came from (the rectification map's source, rounded); then compacted
// in row-major order, as the CPU's reprojection lists its points: each row numbers its points,
// one invocation sums the rows, and every point goes to its row's offset plus its number.
// Gated (SgmPush::gate), only the points of moving pixels are written: the cloud the motion
// mask would keep of the whole one, in the same order.
#include "grid.glsl"
#include "sgm.h"

layout(std430, binding = SGM_CLOUD_BINDING_DISPARITY) readonly buffer Disparity { float disparity[]; };
layout(std430, binding = SGM_CLOUD_BINDING_MAPS) readonly buffer Maps { vec2 maps[]; };
layout(std430, binding = SGM_CLOUD_BINDING_CAMERA) readonly buffer Camera { float camera[]; };
layout(std430, binding = SGM_CLOUD_BINDING_DENSE) buffer Dense { vec4 dense[]; };
layout(std430, binding = SGM_CLOUD_BINDING_SLOTS) buffer Slots { uint slots[]; };
layout(std430, binding = SGM_CLOUD_BINDING_ROWS) buffer Rows { uint rows[]; };
layout(std430, binding = SGM_CLOUD_BINDING_CLOUD) writeonly buffer Cloud { uvec4 cloud[]; };
layout(std430, binding = SGM_CLOUD_BINDING_MASK) readonly buffer Mask { uint mask[]; };

uvec2 source_pixel(uint lx, uint ly) {
  const vec2 source = maps[(pc.y0 + ly) * pc.width + pc.x0 + lx];
  return uvec2(clamp(int(floor(source.x + 0.5)), 0, int(pc.width) - 1),
               clamp(int(floor(source.y + 0.5)), 0, int(pc.height) - 1));
}

bool moving(uvec2 pixel) {
  const uint i = pixel.y * pc.width + pixel.x;
  return ((mask[i >> 2u] >> (8u * (i & 3u))) & 0xffu) != 0u;
}

void point_of(uint item) {
  const uint lx = item % pc.rw, ly = item / pc.rw;
  const float d = disparity[item];
  dense[item] = vec4(0.0);
  if (isnan(d)) return;
  const float u = float(pc.x0 + lx), v = float(pc.y0 + ly);
  const float w = camera[SGM_CAMERA_Q32] * d + camera[SGM_CAMERA_Q33];
  if (!(w > 0.0)) return;
  const vec3 rectified = vec3(u + camera[SGM_CAMERA_Q03], v + camera[SGM_CAMERA_Q13], camera[SGM_CAMERA_Q23]) / w;
  const uint r = SGM_CAMERA_ROTATION;
  const vec3 p = vec3(dot(vec3(camera[r], camera[r + 1u], camera[r + 2u]), rectified),
                      dot(vec3(camera[r + 3u], camera[r + 4u], camera[r + 5u]), rectified),
                      dot(vec3(camera[r + 6u], camera[r + 7u], camera[r + 8u]), rectified));
  if (any(isinf(p)) || any(isnan(p)) || !(p.z > 0.0)) return;
  if (camera[SGM_CAMERA_MAX_DEPTH] > 0.0 && (p.z < camera[SGM_CAMERA_MIN_DEPTH] || p.z > camera[SGM_CAMERA_MAX_DEPTH]))
    return;
  const bool written = pc.gate == 0u || moving(source_pixel(lx, ly));
  dense[item] = vec4(p, float(written ? SGM_POINT_WRITTEN : SGM_POINT_GATED));
}

void number_row(uint ly) {
  uint n = 0u, valid = 0u;
  for (uint lx = 0u; lx < pc.rw; ++lx) {
    const uint i = ly * pc.rw + lx;
    slots[i] = n;
    if (dense[i].w == float(SGM_POINT_WRITTEN)) ++n;
    if (dense[i].w != float(SGM_POINT_NONE)) ++valid;
  }
  rows[ly] = n;
  rows[SGM_ROWS_VALID(pc.rh) + ly] = valid;
}

void offsets() {
  uint total = 0u, valid = 0u;
  for (uint ly = 0u; ly < pc.rh; ++ly) {
    rows[pc.rh + ly] = total;
    total += rows[ly];
    valid += rows[SGM_ROWS_VALID(pc.rh) + ly];
  }
  rows[SGM_ROWS_TOTAL(pc.rh)] = total;
  rows[SGM_ROWS_VALID_TOTAL(pc.rh)] = valid;
}

void write_point(uint item) {
  const vec4 p = dense[item];
  if (p.w != float(SGM_POINT_WRITTEN)) return;
  const uint lx = item % pc.rw, ly = item / pc.rw;
  const uvec2 source = source_pixel(lx, ly);
  cloud[rows[pc.rh + ly] + slots[item]] = uvec4(floatBitsToUint(p.xyz), source.x | (source.y << 16u));
}

void main() {
  const uint item = sb_global_index();
  if (item >= pc.item_count) return;
  if (pc.mode == SGM_MODE_POINTS)
    point_of(item);
  else if (pc.mode == SGM_MODE_ROWS)
    number_row(item);
  else if (pc.mode == SGM_MODE_OFFSETS)
    offsets();
  else
    write_point(item);
}
